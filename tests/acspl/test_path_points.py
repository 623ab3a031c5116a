"""PATH/t … POINT … ENDS: a streamed path of points in the twin, as a host sends it over the link."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.acspl import AcsplError, CompileError
from hexaband.errors import InputError
from hexaband.motion import quintic


def test_a_smooth_streamed_path_moves_the_platform(acspl_ctl):
    """100 points 5 ms apart (a quintic 20 mm in x, 10 mm in y) end where the last point says; the
    platform follows within 2 µm, no fault."""
    ctl = acspl_ctl
    ctl.enable()
    x0 = ctl.read("X_APOS")
    ctl.programs.immediate("PATH/t (0,1), 5")
    s = quintic(np.arange(1, 101) / 100)
    for k in range(100):
        ctl.programs.immediate(f"POINT (0,1), {x0 + 20 * s[k]}, {10 * s[k]}")
    assert not ctl.moving                       # the twin starts a path at ENDS
    ctl.programs.immediate("ENDS (0,1)")
    assert ctl.moving
    ctl.wait()
    ctl.sleep(0.5)
    assert not ctl.faults
    assert ctl.read("X_APOS") - x0 == pytest.approx(20.0, abs=1e-9) and ctl.read("Y_APOS") == pytest.approx(10.0)
    assert np.abs(ctl.state().pose_feedback[:2] * 1e3 - [x0 + 20.0, 10.0]).max() < 2e-3


def test_path_errors(acspl_ctl):
    """POINT or ENDS without PATH, other axes, a wrong number of values, a fractional interval."""
    pm = acspl_ctl.programs
    acspl_ctl.enable()
    with pytest.raises(AcsplError, match="without PATH"):
        pm.immediate("POINT (0,1), 1, 2")
    with pytest.raises(CompileError) as err:
        pm.immediate("POINT (0,1), 1")
    assert err.value.code == 2033
    with pytest.raises(AcsplError, match="whole number"):
        pm.immediate("PATH/t (0,1), 0.5")
    pm.immediate("PATH/t (0,1), 1")
    with pytest.raises(AcsplError, match="differ"):
        pm.immediate("POINT (0,2), 1, 2")
    with pytest.raises(AcsplError, match="no POINT"):
        pm.immediate("ENDS (0,1)")
    assert not acspl_ctl.moving


def test_a_path_that_jumps_is_refused_and_nothing_moves(acspl_ctl):
    acspl_ctl.enable()
    x0 = acspl_ctl.read("X_APOS")
    acspl_ctl.path_begin([0], 0.001)
    acspl_ctl.path_point([0], [x0 + 5.0])       # 5 mm in one cycle: far above VEL·CTIME
    with pytest.raises(InputError, match="moves"):
        acspl_ctl.path_end([0])
    assert not acspl_ctl.moving and acspl_ctl.read("X_APOS") == x0
