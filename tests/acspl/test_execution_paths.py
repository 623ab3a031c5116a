"""One meaning, three ways to run it: every good program gives the same variables, bit for bit, with
its BLOCKs native and with them Python only, and each expected expression asked again at the
terminal reads what the program left (docs/acspl.md, "How a program runs")."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import hexaband

GOOD = sorted((Path(__file__).parent / "programs" / "good").glob("*.prg"))


def run(robot, text: str, native: bool):
    """A twin that ran ``text`` in buffer 0 to its end, its BLOCKs built natively or kept Python."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.load_program(0, text)
    blocks = ctl.programs.native_blocks(0)
    if native and blocks:
        assert ctl.programs.compile_native(0, timeout=120), "the native BLOCKs should build"
    elif not native:
        for block in blocks:
            block.python_only()
    ctl.start(0)
    ctl.wait_program(0, timeout=1.0)
    ctl.sleep(0.02)
    return ctl, blocks


def same(a, b) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_native_and_python_runs_agree_and_the_terminal_reads_the_same(acspl_robot, path):
    text = path.read_text()
    native, blocks = run(acspl_robot, text, native=True)
    python, _ = run(acspl_robot, text, native=False)
    try:
        if blocks:
            assert all(b.native for b in native.programs.native_blocks(0))
            assert not any(b.native for b in python.programs.native_blocks(0))
        g1, g2 = native.programs.globals, python.programs.globals
        assert sorted(g1) == sorted(g2)
        assert {k: (g1[k], g2[k]) for k in g1 if not same(g1[k], g2[k])} == {}
        assert native.program_status(0) == python.program_status(0)
        for row in path.with_suffix(".expected").read_text().strip().splitlines():
            expression = row.split(" = ")[0].strip()
            typed = [float(v) for v in python.terminal(f"?{expression}").split()]
            np.testing.assert_allclose(typed, np.ravel(python.read(expression)), rtol=1e-12, atol=1e-12,
                                       err_msg=expression)
    finally:
        native.close()
        python.close()
