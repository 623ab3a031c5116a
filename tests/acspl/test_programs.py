"""Program files: every ``programs/bad/*.prg`` fails to compile with the code, line and column in the
``.expected`` file beside it; every ``programs/good/*.prg`` compiles, runs without error and ends with
the values its ``.expected`` file lists (``expression = value ...``, arrays row by row)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hexaband.acspl import CompileError

PROGRAMS = Path(__file__).parent / "programs"
BAD = sorted((PROGRAMS / "bad").glob("*.prg"))
GOOD = sorted((PROGRAMS / "good").glob("*.prg"))


def expected(path: Path) -> str:
    return path.with_suffix(".expected").read_text()


def test_the_program_folders_are_there():
    assert len(BAD) >= 40 and len(GOOD) >= 7
    assert all(p.with_suffix(".expected").exists() for p in BAD + GOOD)


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_program(acspl_ctl, path):
    code, line, column = expected(path).split()
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(7, path.read_text())
    e = err.value
    assert (e.code, e.buffer, e.line) == (int(code), 7, int(line)), str(e)
    if column != "-":
        assert e.column == int(column), str(e)
    assert str(e).startswith(f"?{code} buffer 7, line {line}")
    # a failed load leaves the buffer and the global names as they were
    assert acspl_ctl.programs.listing(7) == ""
    assert acspl_ctl.programs.global_symbols == {}


@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_good_program(acspl_ctl, path):
    acspl_ctl.load_program(0, path.read_text())
    acspl_ctl.start(0)
    acspl_ctl.wait_program(0, timeout=1.0)
    acspl_ctl.sleep(0.02)           # autoroutines and data collection finish their work
    status = acspl_ctl.program_status(0)
    assert status["error"] is None and not status["running"], status
    for row in expected(path).strip().splitlines():
        expression, values = row.split(" = ")
        want = np.array([float(v) for v in values.split()])
        got = np.ravel(acspl_ctl.read(expression.strip()))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=f"{path.name}: {expression}")
