"""A CONNECT formula that fails while the robot moves is a latched fault with a coordinated stop."""

from __future__ import annotations

import math

import pytest

from hexaband.sim import ControllerError
from hexaband.control import codes as B
from hexaband.sim import engine as E


def test_failing_formula_latches_a_connect_fault_and_stops(ctl):
    """Motor 0 follows T (axis 3) until T passes 0.01 mm, where its formula takes sqrt of a negative
    number: the axis latches FAULT.CONNECT with MERR 5103, RPOS(0) holds its last value, the stop
    disables every motor, connect_errors names the formula; clear_faults() refuses while the formula
    still fails where the axes stand, and clears once the default connect is back."""
    m0 = float(ctl.axr[0, E.FPOS])
    ctl.set_connect(0, lambda apos: m0 + apos[3] if apos[3] < 0.01 else math.sqrt(apos[3] - 1.0))
    ctl.enable()
    ctl.move_axes([3], [0.05])
    ctl.wait(timeout=2.0)
    ctl.sleep(0.3)
    faults = ctl.faults
    assert [f.axis for f in faults] == [0] and faults[0].names == ["CONNECT"]
    assert faults[0].code == B.MERR_CONNECT_FORMULA
    assert abs(ctl.axr[0, E.RPOS] - m0) < 0.0101
    assert not ctl.enabled.any()
    assert "CONNECT RPOS(0)" in ctl.connect_errors[0] and "ValueError" in ctl.connect_errors[0]
    with pytest.raises(ControllerError, match="CONNECT RPOS\\(0\\) still fails"):
        ctl.clear_faults()
    assert ctl.faults
    ctl.set_connect(0, None)
    ctl.clear_faults()
    assert not ctl.faults and not ctl.connect_errors
