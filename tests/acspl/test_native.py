"""Native BLOCK functions: the same values as the Python ones, bit for bit, and the Python function
wherever the native one declines (errors with their lines, budget, large integers), BLOCKs without a
native form, and the slot arrays the two share.

The first run on a machine builds the native modules (a few seconds each, in a child process);
later runs load them from the cache."""

from __future__ import annotations

import math

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import hexaband
from hexaband.acspl import errors as codes
from hexaband.sim.programs.native import HOT_CALLS
from hexaband.sim.programs.variables import Slots, Variables

# Every construct the native code has: math functions, MIN/MAX/ABS/SIGN, FLOOR/CEIL/TRUNC, INT
# arithmetic with truncation, bit operations, IF/ELSEIF/ELSE, LOOP, WHILE, standard variables and bits.
EVERYTHING = """GLOBAL REAL XV, YV, ZV, WV
GLOBAL INT IV, JV, KV, BV
LOCAL REAL TV
LOCAL INT NV
WHILE 1; BLOCK
  TV = XV * 0.5 - 1 / (ABS(XV) + 1) + APOS(0) * 0.001
  YV = SIN(XV) + COS(TV) * TAN(XV / 10) + ATAN(XV) + ATAN2(TV, XV + 0.1) + EXP(-ABS(XV)) + LOG(ABS(XV) + 1)
  YV = YV + LOG10(ABS(TV) + 2) + SQRT(ABS(XV)) + POW(ABS(XV) + 1, 0.3) + ASIN(SIN(XV)) + ACOS(COS(XV))
  YV = YV + SIGN(TV) + MIN(XV, 0) + MAX(TV, 1) + FLOOR(XV) + CEIL(TV) + TRUNC(XV * 3) + ABS(-2) + MIN(3, 2)
  IV = XV * 7
  JV = IV * 3 - 2 + IV / 4
  KV = (IV & 255) | (JV ~ 15) + ^(XV > 0) - (TV <= 0)
  BV = MST(0).#ENABLED + (XV = 0.5) + (XV <> 0.5) + FDEF(0).#SRL + TRUNC(VEL0 * 0)
  IF XV > 1; NV = 3; ELSEIF XV < -1; NV = 1; ELSE; NV = 2; END
  LOOP NV; KV = KV + 1; YV = YV + 0.25; END
  WHILE (JV > 0) & (JV < 1000); JV = JV * 2; END
  ZV = -YV + WV * WV - KV / 3
END; END
"""
INPUTS = [0.5, -0.3, 1.7, -2.2, 0.0, 3.9, -5.55, 1e-3, 12.25, -0.999]


def twin(robot, text: str, native: bool):
    """A twin running ``text`` in buffer 0, its BLOCKs native (built now) or Python only."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.load_program(0, text)
    blocks = ctl.programs.native_blocks(0)
    assert blocks, "the program should have a native BLOCK"
    if native:
        assert ctl.programs.compile_native(0, timeout=120)
    else:
        for block in blocks:
            block.python_only()
    ctl.start(0)
    return ctl


def same(a, b) -> bool:
    """Equal values of the same type (NaN equal to NaN)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def assert_same_state(native, python) -> None:
    g1, g2 = native.programs.globals, python.programs.globals
    assert sorted(g1) == sorted(g2)
    different = {k: (g1[k], g2[k]) for k in g1 if not same(g1[k], g2[k])}
    assert not different
    assert native.program_status(0) == python.program_status(0)


def test_native_block_gives_the_python_values_bit_for_bit(acspl_robot):
    native, python = twin(acspl_robot, EVERYTHING, True), twin(acspl_robot, EVERYTHING, False)
    assert all(b.native for b in native.programs.native_blocks(0))
    for x in INPUTS:
        for ctl in (native, python):
            ctl.programs.globals["XV"] = x
            ctl.programs.globals["WV"] = x / 3
            ctl.sleep(0.002)
        assert_same_state(native, python)
        assert native.program_status(0)["running"]
    assert native.programs.native_blocks(0)[0].declined == [0]          # the native code ran every time
    assert native.programs.globals["IV"] == -6 and native.programs.globals["YV"] != 0     # int(-0.999 * 7)


@pytest.fixture(scope="module")
def pair(acspl_robot):
    """A native and a Python-only twin running EVERYTHING (kept across examples)."""
    return twin(acspl_robot, EVERYTHING, True), twin(acspl_robot, EVERYTHING, False)


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(x=st.floats(allow_nan=True, allow_infinity=True), w=st.floats(-1e200, 1e200))
def test_any_input_gives_the_same_values_or_the_same_error(pair, x, w):
    """Extremes too (NaN, ±inf, huge): where Python raises, the native code declines and both stop
    with the same error at the same line; otherwise they agree bit for bit."""
    native, python = pair
    for ctl in native, python:
        if not ctl.program_status(0)["running"]:
            ctl.start(0)
        ctl.programs.globals["XV"], ctl.programs.globals["WV"] = x, w
        ctl.sleep(0.002)
    assert_same_state(native, python)


@pytest.mark.parametrize("value, code, line", [
    ("-4", codes.MATH_DOMAIN, 4),            # SQRT of a negative number
    ("0", codes.DIVISION_BY_ZERO, 5),
    ("1e300", codes.MATH_DOMAIN, 6),         # EXP overflows
])
def test_native_block_leaves_errors_to_python_with_their_line(acspl_robot, value, code, line):
    text = ("GLOBAL REAL XV, YV, ZV, DONE\nWHILE 1; BLOCK\n  DONE = DONE + 1\n  YV = SQRT(XV)\n  ZV = 1 / XV\n"
            "  YV = EXP(XV)\nEND; END\n")
    native, python = twin(acspl_robot, text, True), twin(acspl_robot, text, False)
    for ctl in (native, python):
        ctl.programs.globals["XV"] = 0.25
        ctl.sleep(0.003)
    assert_same_state(native, python)
    for ctl in (native, python):
        ctl.write("XV", float(value))
        ctl.sleep(0.003)
        status = ctl.program_status(0)
        assert (status["error_code"], status["line"], status["running"]) == (code, line, False)
    assert_same_state(native, python)       # nothing of the failed BLOCK was stored: DONE as before
    assert native.programs.native_blocks(0)[0].declined[0] >= 1


def test_native_block_leaves_the_budget_and_large_integers_to_python(acspl_robot):
    text = ("GLOBAL INT NV, BIG, CNT\nWHILE 1; BLOCK\n  CNT = CNT + 1\n  BIG = BIG * 1000 + 1\n  LOOP NV; CNT = CNT + 1; END\n"
            "END; END\n")
    native, python = twin(acspl_robot, text, True), twin(acspl_robot, text, False)
    seen = []
    for ctl in (native, python):
        ctl.programs.globals["BIG"] = 10 ** 13
    for _ in range(8):             # BIG grows past 2⁵³ (beyond the native range), then past int64
        for ctl in (native, python):
            ctl.sleep(0.001)
        assert_same_state(native, python)
        seen.append(native.programs.globals["BIG"])
    assert any(big > 2 ** 53 for big in seen)
    assert native.program_status(0)["error_code"] == codes.MATH_DOMAIN      # not a wrapped value
    native, python = twin(acspl_robot, text, True), twin(acspl_robot, text, False)
    for ctl in (native, python):
        ctl.programs.globals["NV"] = 10 ** 6
        ctl.sleep(0.002)
        assert ctl.program_status(0)["error_code"] == codes.CYCLE_BUDGET
    assert_same_state(native, python)


@pytest.mark.parametrize("body", ["R(1) = 2", "T0 = TIME", "SET APOS(1) = APOS(1)", "VEL(0) = VEL(0)",
                                  "T0 = ROUND(2.5)", "T0 = EFAC(0)"])
def test_blocks_without_a_native_form_run_their_python_function(acspl_ctl, body):
    acspl_ctl.load_program(0, f"GLOBAL REAL R(3), T0\nGLOBAL INT CNT\nWHILE 1; BLOCK; CNT = CNT + 1; {body}; END; END")
    assert acspl_ctl.programs.native_blocks(0) == []
    acspl_ctl.start(0)
    acspl_ctl.sleep(0.01)
    assert acspl_ctl.program_status(0)["error"] is None and acspl_ctl.programs.globals["CNT"] >= 9


def test_a_hot_block_goes_native_by_itself(acspl_robot):
    ctl = twin(acspl_robot, EVERYTHING, True)           # built (or in the cache) already
    ctl.load_program(1, EVERYTHING.replace("XV * 7", "XV * 8"))
    block = ctl.programs.native_blocks(1)[0]
    ctl.start(1)
    ctl.sleep((HOT_CALLS - 10) * 1e-3)
    assert not block.native and block.calls >= HOT_CALLS - 20
    assert block.wait(timeout=120)
    ctl.sleep(0.01)
    assert block.native and ctl.program_status(1)["error"] is None


def test_variables_keep_values_in_slots_and_behave_as_a_mapping():
    slots = Slots()
    v = Variables(slots)
    v.declare("A", "REAL", ())
    v.declare("N", "INT", ())
    v.declare("M", "REAL", (2, 3))
    v["A"], v["N"] = 2.5, 7
    assert (v["A"], v["N"], type(v["N"])) == (2.5, 7, int) and v["M"].shape == (2, 3)
    assert v.real[slots.slot("A", "REAL")] == 2.5 and v.ints[slots.slot("N", "INT")] == 7
    for k in range(100):                      # the arrays grow; values stay
        v.declare(f"V{k}", "REAL", ())
    assert v["A"] == 2.5 and len(v) == 103 and "V99" in v and set(v) >= {"A", "N", "M"}
    v.declare("A", "REAL", ())                # declared again: keeps its value
    assert v["A"] == 2.5
    del v["A"]
    assert "A" not in v and v.get("A") is None
    v.declare("A", "REAL", ())                # the same slot, zero again
    assert v["A"] == 0.0 and v.real[slots.slot("A", "REAL")] == 0.0
    with pytest.raises(ValueError):
        v["N"] = 2 ** 64                      # INT slots are 64-bit


def test_without_a_cache_directory_blocks_stay_python(acspl_ctl, tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory", encoding="utf-8")
    monkeypatch.setenv("HEXABAND_CACHE_DIR", str(blocker))
    acspl_ctl.load_program(0, "GLOBAL REAL QV\nWHILE 1; BLOCK; QV = QV + 0.125 * 3; END; END")
    assert not acspl_ctl.programs.compile_native(0, timeout=5)
    acspl_ctl.start(0)
    acspl_ctl.sleep(0.01)
    assert acspl_ctl.program_status(0)["error"] is None and acspl_ctl.programs.globals["QV"] > 3
