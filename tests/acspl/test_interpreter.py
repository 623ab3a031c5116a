"""ACSPL+ programs running in the twin: timing, control flow, buffers, the paper's CONNECT listing,
runtime errors that stop one buffer only, and the terminal's queries and immediate commands."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.acspl import AcsplError, CompileError, RuntimeFault, format_value
from hexaband.acspl import errors as codes
from hexaband.robot.kernels import lengths_kernel
from hexaband.control import codes as B
from hexaband.robot.rotation import matrix_from_angles

CYCLE_MS = 1.0
# Buffer 0 of the error tests: a counter that adds 1 every cycle.
COUNTER = "GLOBAL INT COUNT\nWHILE 1; BLOCK; COUNT = COUNT + 1; END; END"


def run(ctl, text: str, seconds: float, buffer: int = 0) -> None:
    """Load and start a program, then let the twin run ``seconds``."""
    ctl.load_program(buffer, text)
    ctl.start(buffer)
    ctl.sleep(seconds)


def value(ctl, name: str) -> float:
    return float(ctl.programs.query(name))


def values(ctl, name: str) -> np.ndarray:
    return np.asarray(ctl.programs.globals[name])


# ----- timing ---------------------------------------------------------------------------------
def test_n_simple_lines_take_n_cycles(acspl_ctl):
    n = 40
    lines = ["GLOBAL INT DONE", "GLOBAL REAL T0, T1"] + ["T0 = TIME"] + ["DONE = DONE + 1"] * n + ["T1 = TIME"]
    run(acspl_ctl, "\n".join(lines), 0.010)
    assert value(acspl_ctl, "DONE") == 10 - 1          # the first cycle ran T0 = TIME
    acspl_ctl.sleep(0.050)
    assert value(acspl_ctl, "DONE") == n
    assert value(acspl_ctl, "T1") - value(acspl_ctl, "T0") == (n + 1) * CYCLE_MS
    assert not acspl_ctl.program_status(0)["running"]


def test_several_statements_on_one_line_take_one_cycle(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT V, W\nV = 1; W = 2\nV = 3", 0.001)
    assert (value(acspl_ctl, "V"), value(acspl_ctl, "W")) == (1, 2)


def test_block_of_many_lines_runs_in_one_cycle(acspl_ctl):
    body = "\n".join(f"ARR({k}) = TIME + {k}" for k in range(200))
    run(acspl_ctl, f"GLOBAL REAL ARR(200), T0\nT0 = TIME\nBLOCK\n{body}\nEND\nT0 = -1", 0.002)
    t0 = value(acspl_ctl, "T0")
    assert np.array_equal(values(acspl_ctl, "ARR"), t0 + CYCLE_MS + np.arange(200))
    acspl_ctl.sleep(0.001)
    assert value(acspl_ctl, "T0") == -1


def test_block_with_commands_runs_in_one_cycle(acspl_ctl):
    acspl_ctl.enable()
    acspl_ctl.sleep(0.02)
    acspl_ctl.load_program(1, "GLOBAL REAL T1START\nT1START = TIME")
    text = ("GLOBAL INT N\nGLOBAL REAL T0, T1\nT0 = TIME\nBLOCK\n  VEL(X) = 20\n  PTP X, 2\n  START 1\n"
            "  LOOP 3\n    N = N + 1\n  END\n  WHILE N < 10\n    N = N + 2\n  END\nEND\nT1 = TIME")
    run(acspl_ctl, text, 0.005)
    assert value(acspl_ctl, "T1") - value(acspl_ctl, "T0") == 2 * CYCLE_MS
    assert value(acspl_ctl, "N") == 11 and acspl_ctl.variable("VEL", 0) == 20
    assert value(acspl_ctl, "T1START") == value(acspl_ctl, "T0") + CYCLE_MS      # started within the block
    assert acspl_ctl.axis_moving(0)
    acspl_ctl.wait()
    assert value(acspl_ctl, "X_APOS") == pytest.approx(2.0, abs=1e-6)


def test_while_block_updates_every_cycle(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT COUNT\nGLOBAL REAL TNOW\nWHILE 1; BLOCK\nCOUNT = COUNT + 1\nTNOW = TIME\nEND; END", 0.0)
    seen = []
    for _ in range(30):
        acspl_ctl.sleep(0.001)
        seen.append((value(acspl_ctl, "COUNT"), value(acspl_ctl, "TNOW")))
    counts, times = np.array(seen).T
    assert np.array_equal(np.diff(counts), np.ones(29))
    assert np.array_equal(np.diff(times), np.full(29, CYCLE_MS))


def test_while_loop_without_block_takes_a_cycle_per_line(acspl_ctl):
    # WHILE line, body line, END line: three cycles per turn
    run(acspl_ctl, "GLOBAL INT I\nWHILE I < 1000\n  I = I + 1\nEND", 0.030)
    assert value(acspl_ctl, "I") == 10


def test_wait_waits_its_milliseconds(acspl_ctl):
    run(acspl_ctl, "GLOBAL REAL T0, T1\nT0 = TIME; WAIT 10\nT1 = TIME", 0.030)
    assert value(acspl_ctl, "T1") - value(acspl_ctl, "T0") == 10


def test_till_without_timeout_waits_for_its_condition(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT FLAG\nGLOBAL REAL T1\nTILL FLAG = 1\nT1 = TIME", 0.050)
    assert acspl_ctl.program_status(0)["running"] and value(acspl_ctl, "T1") == 0
    acspl_ctl.programs.immediate("FLAG = 1")
    t_set = round(acspl_ctl.time * 1e3, 6)
    acspl_ctl.sleep(0.005)
    assert value(acspl_ctl, "T1") == t_set      # the next line runs in the cycle the condition is seen
    assert not acspl_ctl.program_status(0)["running"]


def test_till_with_timeout(acspl_ctl):
    text = "GLOBAL INT FLAG\nGLOBAL REAL T0, T1\nT0 = TIME; TILL FLAG = 1, 20\nT1 = TIME"
    run(acspl_ctl, text, 0.050)
    assert value(acspl_ctl, "T1") - value(acspl_ctl, "T0") == 20     # timed out
    # and with the condition met before the timeout
    acspl_ctl.start(0)
    acspl_ctl.sleep(0.005)
    acspl_ctl.programs.immediate("FLAG = 1")
    acspl_ctl.sleep(0.030)
    assert 4 <= value(acspl_ctl, "T1") - value(acspl_ctl, "T0") <= 6
    # a condition true at once passes in the line's own cycle
    acspl_ctl.start(0)
    acspl_ctl.sleep(0.005)
    assert value(acspl_ctl, "T1") - value(acspl_ctl, "T0") == 1


def test_ptp_e_waits_for_the_motion_end(acspl_ctl):
    acspl_ctl.enable()
    acspl_ctl.sleep(0.02)
    text = ("GLOBAL INT DONE\nGLOBAL REAL T0, T1\nT0 = TIME\nPTP/e X, 10\nT1 = TIME; DONE = 1\n"
            "PTP/re (X, Y), -10, 5\nDONE = 2")
    run(acspl_ctl, text, 0.050)
    assert value(acspl_ctl, "DONE") == 0 and acspl_ctl.axis_moving(0)
    while value(acspl_ctl, "DONE") == 0:
        assert acspl_ctl.axis_moving(0)
        acspl_ctl.sleep(0.001)
    assert not acspl_ctl.axis_moving(0)
    assert value(acspl_ctl, "X_APOS") == pytest.approx(10.0, abs=1e-9)
    assert value(acspl_ctl, "T1") - value(acspl_ctl, "T0") > 50
    acspl_ctl.wait_program(0, timeout=5.0)
    assert value(acspl_ctl, "DONE") == 2 and acspl_ctl.program_status(0)["error"] is None
    assert (value(acspl_ctl, "X_APOS"), value(acspl_ctl, "Y_APOS")) == pytest.approx((0.0, 5.0), abs=1e-5)


def test_ptp_v_and_jog_halt(acspl_ctl):
    acspl_ctl.enable()
    acspl_ctl.sleep(0.02)
    run(acspl_ctl, "GLOBAL REAL V1, V2\nPTP/v X, 5, 10\nWAIT 100\nV1 = X_APOS\nWAIT 100\nV2 = X_APOS", 0.5)
    assert value(acspl_ctl, "V2") - value(acspl_ctl, "V1") == pytest.approx(1.01, abs=1e-6)   # 10 mm/s × 101 ms
    acspl_ctl.wait()
    run(acspl_ctl, "JOG/v Y, -20\nWAIT 100\nHALT Y\nTILL ^MST(Y).#MOVE", 1.0)
    assert not acspl_ctl.moving and acspl_ctl.program_status(0)["error"] is None
    assert -3.0 < value(acspl_ctl, "Y_APOS") < -1.0       # about 20 mm/s for 0.1 s, then the stop
    run(acspl_ctl, "JOG Y, -\nWAIT 100\nKILL Y\nTILL ^MST(Y).#MOVE", 1.0)
    assert not acspl_ctl.moving and acspl_ctl.program_status(0)["error"] is None
    assert value(acspl_ctl, "Y_APOS") < -5.0      # VEL (100 mm/s) backwards for 0.1 s


# ----- control flow ---------------------------------------------------------------------------
def test_goto_and_labels(acspl_ctl):
    text = ("GLOBAL INT CNT, SKIPPED\nTOP: CNT = CNT + 1\nIF CNT < 5; GOTO TOP; END\nGOTO DONE\nSKIPPED = 1\n"
            "DONE:\nCNT = CNT * 10")
    run(acspl_ctl, text, 0.1)
    assert value(acspl_ctl, "CNT") == 50 and value(acspl_ctl, "SKIPPED") == 0


def test_start_at_a_label(acspl_ctl):
    acspl_ctl.load_program(0, "GLOBAL INT CNT\nCNT = 1\nSECOND: CNT = CNT + 10")
    acspl_ctl.start(0, "second")
    acspl_ctl.sleep(0.01)
    assert value(acspl_ctl, "CNT") == 10


def test_call_and_ret(acspl_ctl):
    text = ("GLOBAL INT CNT, DUP\nCALL ADD\nCALL ADD\nCALL TWICE\nSTOP\n"
            "ADD: CNT = CNT + 1\nRET\nTWICE: CALL ADD; CALL ADD\nDUP = CNT\nRET")
    run(acspl_ctl, text, 0.1)
    assert (value(acspl_ctl, "CNT"), value(acspl_ctl, "DUP")) == (4, 4)
    assert acspl_ctl.program_status(0) == {"running": False, "line": 5, "error": None, "error_code": None}


def test_loop_n(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT CNT, ZZ, N\nN = 7\nLOOP N\n  CNT = CNT + 1\nEND\nLOOP 0; ZZ = 1; END\n"
                   "BLOCK; LOOP 3; ZZ = ZZ + 2; END; END", 0.1)
    assert (value(acspl_ctl, "CNT"), value(acspl_ctl, "ZZ")) == (7, 6)


NESTED_IF = """
IF V < 2
  IF V = 0; OUT(V) = 10; ELSE; OUT(V) = 11; END
ELSEIF V = 2
  OUT(V) = 20
ELSEIF V < 5
  IF V = 3
    OUT(V) = 30
  ELSEIF V = 4
    OUT(V) = 40
  END
ELSE
  OUT(V) = 50
END
"""


@pytest.mark.parametrize("in_block", [False, True], ids=["lines", "block"])
def test_nested_if_elseif_else(acspl_ctl, in_block):
    body = f"BLOCK\n{NESTED_IF}\nEND" if in_block else NESTED_IF
    run(acspl_ctl, f"GLOBAL INT V, OUT(6)\nWHILE V < 6\n{body}\nV = V + 1\nEND", 0.5)
    assert values(acspl_ctl, "OUT").tolist() == [10, 11, 20, 30, 40, 50]


def test_operators(acspl_ctl):
    cases = {"7 / 2": 3.5, "-2 * 3 + 1": -5, "2 - 3 - 4": -5, "2 * (3 + 4)": 14, "8 / 2 / 2": 2, "1 < 2": 1,
             "2 <= 1": 0, "1 = 1": 1, "1 <> 1": 0, "3 >= 3": 1, "6 & 3": 2, "6 | 3": 7, "6 ~ 3": 5, "^0": 1,
             "^5": 0, "~0": -1, "1 + 1 = 2 & 2 > 1": 1, "sqrt(16) + abs(-2)": 6, "pow(2, 10)": 1024,
             "floor(-1.5)": -2, "ceil(1.2)": 2, "min(3, -1)": -1, "max(3, -1)": 3, "atan2(1, 1) * 4": np.pi,
             "exp(log(5))": 5, "sin(PI / 2) + cos(0) + tan(0)": 2, "asin(1) + acos(1) + atan(0)": np.pi / 2,
             "0x10 + 1": 17}
    names = [f"R{k}" for k in range(len(cases))]
    lines = "\n".join(f"{n} = {expr}" for n, expr in zip(names, cases))
    run(acspl_ctl, f"GLOBAL REAL {', '.join(names)}\nBLOCK\n{lines}\nEND", 0.002)
    for n, (expr, want) in zip(names, cases.items()):
        assert value(acspl_ctl, n) == pytest.approx(want, abs=1e-12), expr


def test_int_variables_truncate_and_locals_are_per_buffer(acspl_ctl):
    acspl_ctl.load_program(0, "LOCAL INT K\nGLOBAL REAL G0\nK = 7.9\nG0 = K")
    acspl_ctl.load_program(1, "LOCAL REAL K\nGLOBAL REAL G1\nK = 7.9\nG1 = K")
    acspl_ctl.start(0)
    acspl_ctl.start(1)
    acspl_ctl.sleep(0.01)
    assert (value(acspl_ctl, "G0"), value(acspl_ctl, "G1")) == (7, 7.9)
    with pytest.raises(CompileError) as err:
        acspl_ctl.programs.query("K")       # locals are not globals
    assert err.value.code == codes.UNDEFINED_VARIABLE


def test_standard_variables_and_bits(acspl_ctl):
    acspl_ctl.enable()
    acspl_ctl.sleep(0.02)
    text = ("GLOBAL REAL R(12)\nBLOCK\nR(0) = APOS(2); R(1) = Z_APOS; R(2) = APOS(Z)\nR(3) = MST(0).#ENABLED\n"
            "R(4) = MST(3).#ENABLED; R(5) = MST(0).#MOVE; R(6) = MFLAGS(3).#DEFCON; R(7) = MFLAGS(0).#DEFCON\n"
            "R(8) = VEL(X); R(9) = FAULT(0); R(10) = RPOS(0) - FPOS(0) - PE(0); R(11) = SRLIMIT(0) > SLLIMIT(0)\n"
            "END\nVEL(X) = 55; ACC(0) = 500\nFMASK(0).#LL = 0")
    run(acspl_ctl, text, 0.005)
    r = values(acspl_ctl, "R")
    assert r[0] == r[1] == r[2] and r[0] == pytest.approx(-600.0, abs=0.1)
    assert r[3:8].tolist() == [1, 0, 0, 1, 0]
    assert r[8] == 100 and r[9] == 0 and r[11] == 1
    assert abs(r[10]) < 0.1
    assert acspl_ctl.variable("VEL", 0) == 55 and acspl_ctl.variable("ACC", 0) == 500
    assert not int(acspl_ctl.variable("FMASK", 0)) & 0x2


# ----- autoroutines ---------------------------------------------------------------------------
def test_on_fires_on_the_rising_edge_only(acspl_ctl):
    acspl_ctl.load_program(2, "GLOBAL INT FLAG, HITS\nSTOP\nON FLAG = 1\n  HITS = HITS + 1\nRET")
    acspl_ctl.sleep(0.02)
    assert value(acspl_ctl, "HITS") == 0
    for expected in (1, 2, 3):
        acspl_ctl.programs.immediate("FLAG = 1")
        acspl_ctl.sleep(0.05)               # the condition stays true: no more firing
        assert value(acspl_ctl, "HITS") == expected
        acspl_ctl.programs.immediate("FLAG = 0")
        acspl_ctl.sleep(0.01)
        assert value(acspl_ctl, "HITS") == expected
    assert not acspl_ctl.program_status(2)["running"]


def test_on_interrupts_and_resumes_the_program(acspl_ctl):
    text = ("GLOBAL INT FLAG, HITS, AFTER\nGLOBAL REAL T0, T1, TR\nT0 = TIME; WAIT 50\nT1 = TIME\nAFTER = 1\nSTOP\n"
            "ON FLAG\n  HITS = HITS + 1\n  TR = TIME\nRET")
    run(acspl_ctl, text, 0.02)
    acspl_ctl.programs.immediate("FLAG = 1")
    acspl_ctl.sleep(0.1)
    assert value(acspl_ctl, "HITS") == 1 and value(acspl_ctl, "AFTER") == 1
    assert value(acspl_ctl, "TR") > value(acspl_ctl, "T0")
    assert value(acspl_ctl, "T1") - value(acspl_ctl, "T0") == 50     # the WAIT was not cut short


def test_on_routine_may_call_a_subroutine(acspl_ctl):
    text = ("GLOBAL INT FLAG, HITS, SUBS, MAIN\nWHILE 1; BLOCK; MAIN = MAIN + 1; END; END\n"
            "BUMP: SUBS = SUBS + 1\nRET\nON FLAG\n  CALL BUMP\n  HITS = HITS + 1\nRET")
    run(acspl_ctl, text, 0.01)
    acspl_ctl.programs.immediate("FLAG = 1")
    acspl_ctl.sleep(0.02)
    main = value(acspl_ctl, "MAIN")
    assert (value(acspl_ctl, "HITS"), value(acspl_ctl, "SUBS")) == (1, 1)
    acspl_ctl.sleep(0.01)
    assert value(acspl_ctl, "MAIN") == main + 10            # back in the main loop
    assert acspl_ctl.program_status(0)["error"] is None


def test_on_fault_bit_autoroutine(acspl_ctl):
    acspl_ctl.load_program(3, "GLOBAL INT SEEN\nSTOP\nON FAULT(0).#LL\n  SEEN = SEEN + 1\nRET")
    acspl_ctl.sleep(0.01)
    acspl_ctl.enable()
    acspl_ctl.inject_fault("left_limit", band=1)
    acspl_ctl.sleep(0.05)
    assert value(acspl_ctl, "SEEN") == 1


# ----- buffers --------------------------------------------------------------------------------
def test_start_and_stop_another_buffer(acspl_ctl):
    acspl_ctl.load_program(1, "GLOBAL INT C1\nWHILE 1; BLOCK; C1 = C1 + 1; END; END")
    run(acspl_ctl, "GLOBAL INT STARTED\nSTART 1\nWAIT 20\nSTOP 1\nSTARTED = 1", 0.05)
    assert value(acspl_ctl, "STARTED") == 1
    assert not acspl_ctl.program_status(1)["running"]
    c1 = value(acspl_ctl, "C1")
    assert 19 <= c1 <= 21
    acspl_ctl.sleep(0.02)
    assert value(acspl_ctl, "C1") == c1


def test_start_of_its_own_buffer_begins_again(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT TURNS\nTURNS = TURNS + 1\nIF TURNS < 3; START 0; END", 0.05)
    assert value(acspl_ctl, "TURNS") == 3 and not acspl_ctl.program_status(0)["running"]


def test_stop_ends_the_own_program(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT CNT\nCNT = 1\nSTOP\nCNT = 2", 0.02)
    assert value(acspl_ctl, "CNT") == 1 and acspl_ctl.program_status(0)["error"] is None


def test_dc_fills_an_array_at_its_period(acspl_ctl):
    text = ("GLOBAL REAL DATA(2)(10)\nGLOBAL INT CNT\nDC DATA, 10, 5, TIME, CNT\n"
            "WHILE 1; BLOCK; CNT = CNT + 1; END; END")
    run(acspl_ctl, text, 0.1)
    data = values(acspl_ctl, "DATA")
    assert np.array_equal(np.diff(data[0]), np.full(9, 5.0))
    assert np.array_equal(np.diff(data[1]), np.full(9, 5.0))
    assert data[0, 0] == 0.0
    assert not acspl_ctl.programs.dcs         # it ended after 10 samples


def test_stopdc(acspl_ctl):
    run(acspl_ctl, "GLOBAL REAL DATA(1)(100)\nDC DATA, 100, 1, TIME + 1\nWAIT 10\nSTOPDC", 0.05)
    filled = np.count_nonzero(values(acspl_ctl, "DATA"))
    assert 10 <= filled <= 12


# ----- the paper's listing: CONNECT of the band lengths -----------------------------------------
def planar_lengths_mm(user_pose, platform_mm, base_mm) -> np.ndarray:
    """|t + R p_i − b_i| (mm) for planar joints, the robot.inverse formula in numpy."""
    t = np.asarray(user_pose[:3], dtype=float)
    R = matrix_from_angles(np.radians(user_pose[3:]))
    p = np.column_stack([platform_mm, np.zeros(6)])
    b = np.column_stack([base_mm, np.zeros(6)])
    return np.linalg.norm(t + p @ R.T - b, axis=1)


POSES = [  # user units: x, y, z (mm), a, b, c (deg)
    (0.0, 0.0, -600.0, 0.0, 0.0, 0.0),
    (12.0, -7.5, -580.0, 0.0, 0.0, 0.0),
    (-20.0, 15.0, -620.0, 10.0, -4.0, 6.0),
    (5.0, 30.0, -550.0, -15.0, 8.0, -3.0),
]


def test_paper_listing_runs_and_connects_band_lengths(acspl_ctl, acspl_paper_program, acspl_paper_joints):
    platform_mm, base_mm = acspl_paper_joints
    run(acspl_ctl, acspl_paper_program(platform_mm, base_mm), 0.05)
    status = acspl_ctl.program_status(0)
    assert status["running"] and status["error"] is None
    axes = [0, 1, 2, 4, 5, 6]
    for k, pose in enumerate(POSES):
        if k % 2:       # through SET APOS on the terminal, and straight into the axis array
            for a, v in zip(axes, pose):
                acspl_ctl.programs.immediate(f"SET APOS({a}) = {v}")
        else:
            acspl_ctl.axr[axes, 0] = pose
        acspl_ctl.sleep(0.002)
        want = planar_lengths_mm(pose, platform_mm, base_mm)
        got = np.array([acspl_ctl.variable("RPOS", a) for a in axes])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
        # the same as robot.inverse's kernel on planar joints (m, rad)
        si = np.concatenate([np.asarray(pose[:3]) * 1e-3, np.radians(pose[3:])])[None, :]
        kernel = np.empty((1, 6))
        lengths_kernel(si, np.column_stack([base_mm * 1e-3, np.zeros(6)]),
                       np.column_stack([platform_mm * 1e-3, np.zeros(6)]), kernel)
        np.testing.assert_allclose(got, kernel[0] * 1e3, rtol=0, atol=1e-9)
    # the motor axes follow their CONNECT formula, not APOS (#DEFCON clear); the program runs on
    assert acspl_ctl.programs.query("MFLAGS(0).#DEFCON") == "0"
    assert acspl_ctl.program_status(0)["running"] and acspl_ctl.program_status(0)["line"] > 0


def test_connect_formulas_are_not_reparsed(acspl_ctl, acspl_paper_program, acspl_paper_joints, monkeypatch):
    from hexaband.acspl import parser
    from hexaband.sim.programs import buffers as interpreter
    from hexaband.sim.programs import compiler

    platform_mm, base_mm = acspl_paper_joints
    run(acspl_ctl, acspl_paper_program(platform_mm, base_mm), 0.05)

    def forbidden(*args, **kwargs):
        raise AssertionError("the program text was parsed or compiled again while running")

    for module, name in ((parser, "parse"), (parser, "tokenize"), (compiler, "_function"),
                         (compiler, "compile_program"), (interpreter, "parse"), (interpreter, "compile_program"),
                         (interpreter, "compile_expression")):
        monkeypatch.setattr(module, name, forbidden)
    pose = POSES[2]
    acspl_ctl.axr[[0, 1, 2, 4, 5, 6], 0] = pose
    acspl_ctl.sleep(0.2)
    got = np.array([acspl_ctl.variable("RPOS", a) for a in (0, 1, 2, 4, 5, 6)])
    np.testing.assert_allclose(got, planar_lengths_mm(pose, platform_mm, base_mm), atol=1e-9)
    assert acspl_ctl.program_status(0)["error"] is None


def test_connect_and_depends_on_a_free_axis(acspl_ctl):
    # axis T (3) has no motor: clear #DEFCON, connect it to twice X plus one, follow X's motion
    acspl_ctl.enable()
    acspl_ctl.sleep(0.02)
    text = ("GLOBAL INT MOVING\nMFLAGS(T).#DEFCON = 0\nCONNECT RPOS(T) = 2 * X_APOS + 1\nDEPENDS T, X\n"
            "PTP X, 10\nMOVING = MST(X).#MOVE\nTILL ^MST(X).#MOVE")
    run(acspl_ctl, text, 0.01)
    assert value(acspl_ctl, "MOVING") == 1 and acspl_ctl.axis_moving(3)
    acspl_ctl.wait_program(0, timeout=5.0)
    acspl_ctl.sleep(0.002)
    assert acspl_ctl.variable("RPOS", 3) == pytest.approx(21.0, abs=1e-9)
    assert not acspl_ctl.axis_moving(3)


# ----- runtime errors stop one buffer, never the controller -------------------------------------
RUNTIME_ERRORS = [
    # (program, code, line of the error, needs enabled motors)
    ("GLOBAL REAL V, W\nV = 1\nV = 1 / W", codes.DIVISION_BY_ZERO, 3, False),
    ("GLOBAL REAL ARR(3)\nGLOBAL INT I\nI = 5\nARR(I) = 1", codes.INDEX_OUT_OF_RANGE, 4, False),
    ("GLOBAL REAL ARR(3)\nGLOBAL REAL V\nV = ARR(-1)", codes.INDEX_OUT_OF_RANGE, 3, False),
    ("GLOBAL REAL V\nWAIT 5\nV = sqrt(-1)", codes.MATH_DOMAIN, 3, False),
    ("GLOBAL REAL V\nBLOCK\nV = 1\nV = log(0)\nEND", codes.MATH_DOMAIN, 4, False),     # the line inside the BLOCK
    ("GLOBAL REAL V\nBLOCK\nIF V = 1\n  V = 2\nELSEIF sqrt(V - 3) > 0\nEND\nEND", codes.MATH_DOMAIN, 5, False),
    ("GLOBAL INT I\nI = 1e300 * 1e300", codes.MATH_DOMAIN, 2, False),
    ("GLOBAL REAL V\nV = APOS(V - 1)", codes.INDEX_OUT_OF_RANGE, 2, False),
    ("WAIT 2\nPTP X, 10", codes.MOTOR_DISABLED, 2, False),
    ("PTP X, 10\nPTP X, 20", codes.MOTION_IN_PROGRESS, 2, True),
    ("WAIT 2\nMFLAGS(0).#DEFCON = 1", 1078, 2, True),
    ("WAIT 1\nRET", codes.RETURN_WITHOUT_CALL, 2, False),
    ("VEL(X) = -5", codes.BAD_ARGUMENT, 1, False),
    ("START 12", codes.BAD_ARGUMENT, 1, False),
]


@pytest.mark.parametrize("text, code, line, enabled", RUNTIME_ERRORS,
                         ids=[t.replace("\n", "⏎")[-28:] for t, *_ in RUNTIME_ERRORS])
def test_runtime_error_stops_only_its_buffer(acspl_ctl, text, code, line, enabled):
    if enabled:
        acspl_ctl.enable()
        acspl_ctl.sleep(0.02)
    run(acspl_ctl, COUNTER, 0.01)
    before = value(acspl_ctl, "COUNT")
    t0 = acspl_ctl.time
    run(acspl_ctl, text, 0.05, buffer=1)
    status = acspl_ctl.program_status(1)
    assert status["running"] is False
    assert status["error_code"] == code, status
    assert status["line"] == line, status
    assert status["error"].startswith(f"?{code} buffer 1, line {line}")
    err = acspl_ctl.programs.error(1)
    assert isinstance(err, AcsplError) and (err.code, err.buffer, err.line) == (code, 1, line)
    # the other buffer kept counting and the twin kept running
    assert acspl_ctl.program_status(0)["running"] and acspl_ctl.program_status(0)["error"] is None
    assert value(acspl_ctl, "COUNT") - before == round((acspl_ctl.time - t0) * 1e3)
    acspl_ctl.sleep(0.01)
    assert acspl_ctl.time == pytest.approx(t0 + 0.06)
    # the buffer can be fixed and run again
    acspl_ctl.load_program(1, "GLOBAL INT OK\nOK = 1")
    acspl_ctl.start(1)
    acspl_ctl.sleep(0.005)
    assert value(acspl_ctl, "OK") == 1 and acspl_ctl.program_status(1)["error"] is None


def test_failing_connect_formula_stops_its_buffer_not_the_twin(acspl_ctl):
    run(acspl_ctl, COUNTER, 0.01)
    text = "GLOBAL REAL W\nW = 1\nMFLAGS(T).#DEFCON = 0\nCONNECT RPOS(T) = 5 / W\nW = 0\nWAIT 1000"
    run(acspl_ctl, text, 0.05, buffer=1)
    status = acspl_ctl.program_status(1)
    assert (status["running"], status["error_code"], status["line"]) == (False, codes.DIVISION_BY_ZERO, 4)
    assert acspl_ctl.variable("RPOS", 3) == 5.0       # the last good value holds
    # the twin latched its CONNECT fault on the axis, and goes on
    assert [(f.axis, f.names, f.code) for f in acspl_ctl.faults] == [(3, ["CONNECT"], B.MERR_CONNECT_FORMULA)]
    count = value(acspl_ctl, "COUNT")
    acspl_ctl.sleep(0.05)
    assert acspl_ctl.program_status(0)["running"] and value(acspl_ctl, "COUNT") == count + 50


def test_failing_dc_variable_stops_its_buffer(acspl_ctl):
    run(acspl_ctl, "GLOBAL REAL DATA(1)(50), W\nW = 1\nDC DATA, 50, 1, 1 / W\nWAIT 5\nW = 0\nWAIT 1000", 0.05)
    status = acspl_ctl.program_status(0)
    assert (status["running"], status["error_code"], status["line"]) == (False, codes.DIVISION_BY_ZERO, 3)
    assert not acspl_ctl.programs.dcs
    acspl_ctl.sleep(0.01)


def test_runaway_while_inside_block_is_stopped(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT I\nBLOCK\nWHILE 1; I = I + 1; END\nEND", 0.01)
    status = acspl_ctl.program_status(0)
    assert (status["error_code"], status["line"]) == (codes.CYCLE_BUDGET, 3)
    assert "operations in one controller cycle" in status["error"]
    assert value(acspl_ctl, "I") == 0        # the block's writes are not stored: it failed as a whole


def test_runaway_loop_of_commands_inside_block_is_stopped(acspl_ctl):
    run(acspl_ctl, COUNTER, 0.005)
    run(acspl_ctl, "GLOBAL INT J\nBLOCK\nWHILE 1\n  STOP 5; J = J + 1\nEND\nEND", 0.01, buffer=1)
    status = acspl_ctl.program_status(1)
    assert status["error_code"] == codes.CYCLE_BUDGET and 3 <= status["line"] <= 5
    assert acspl_ctl.program_status(0)["running"]


def test_huge_loop_inside_block_is_refused(acspl_ctl):
    run(acspl_ctl, "GLOBAL INT I\nBLOCK\nLOOP 1e12; I = I + 1; END\nEND", 0.01)
    status = acspl_ctl.program_status(0)
    assert (status["error_code"], status["line"]) == (codes.CYCLE_BUDGET, 3)


def test_nested_loops_inside_block_stop_within_one_cycle(acspl_ctl):
    """LOOP 100000 inside LOOP 100000: the outer loop's turns alone are over the budget; the buffer
    stops at the outer LOOP before a turn runs, the counter in buffer 0 goes on cycle by cycle, and the CPU time stays small."""
    import time

    run(acspl_ctl, COUNTER, 0.002)
    t0 = time.process_time()
    run(acspl_ctl, "GLOBAL INT N1\nBLOCK\nLOOP 100000\nLOOP 100000\nN1 = N1 + 1\nEND\nEND\nEND", 0.01, buffer=1)
    assert time.process_time() - t0 < 2.0
    status = acspl_ctl.program_status(1)
    assert (status["running"], status["error_code"], status["line"]) == (False, codes.CYCLE_BUDGET, 3)
    assert value(acspl_ctl, "N1") == 0
    assert acspl_ctl.program_status(0)["running"] and value(acspl_ctl, "COUNT") == round(acspl_ctl.time * 1e3)


def test_budget_is_per_buffer_and_per_cycle(acspl_ctl):
    """A BLOCK just under the budget runs every cycle in two buffers at once; the budget comes back
    each cycle."""
    from hexaband.sim.programs.compiler import CYCLE_BUDGET

    turns = CYCLE_BUDGET // 20     # LOOP of an assignment of 5 nodes and the turn itself: ≤ 10 per turn
    for buffer in (1, 2):
        run(acspl_ctl, f"GLOBAL INT K{buffer}\nWHILE 1; BLOCK; LOOP {turns}; K{buffer} = K{buffer} + 1; END; END; END",
            0.0, buffer=buffer)
    acspl_ctl.sleep(0.01)
    for buffer in (1, 2):
        assert acspl_ctl.program_status(buffer)["error"] is None
        assert value(acspl_ctl, f"K{buffer}") == 10 * turns


def test_load_refused_while_running(acspl_ctl):
    run(acspl_ctl, COUNTER, 0.01)
    with pytest.raises(AcsplError) as err:
        acspl_ctl.load_program(0, "WAIT 1")
    assert err.value.code == codes.COMMAND_REFUSED
    acspl_ctl.stop(0)
    acspl_ctl.load_program(0, "WAIT 1")


# ----- terminal: queries and immediate commands -------------------------------------------------
def test_queries(acspl_ctl):
    pm = acspl_ctl.programs
    pm.immediate("GLOBAL REAL V, M2(2)(3)")
    pm.immediate("GLOBAL INT I, ARR(4)")
    pm.immediate("V = 2.5; I = 7; ARR(1) = 3; M2(1)(2) = -1.25")
    assert pm.query("V") == "2.5" and pm.query("I") == "7"
    assert pm.query("ARR") == "0 3 0 0"
    assert pm.query("M2") == "0 0 0\r0 0 -1.25"
    assert pm.query("M2(1)(2)") == "-1.25"
    assert pm.query("V * 2 + I") == "12"
    assert pm.query("Z_APOS") == "-600" and pm.query("APOS(Z)") == "-600"
    assert pm.query("MST(0).#ENABLED") == "0"
    acspl_ctl.enable()
    assert pm.query("MST(0).#ENABLED") == "1" and pm.query("MST(0).#MOVE") == "0"
    assert pm.query("MFLAGS(3).#DEFCON") == "1"
    assert pm.query("TIME") == "0"
    acspl_ctl.sleep(0.003)
    assert pm.query("TIME") == "3"
    assert pm.query("1 / 3") == "0.333333333333333"
    assert format_value(np.array([[1, 2], [3, 4]])) == "1 2\r3 4"


@pytest.mark.parametrize("text, error, code", [
    ("NOPE", CompileError, codes.UNDEFINED_VARIABLE),
    ("1 / 0", RuntimeFault, codes.DIVISION_BY_ZERO),
    ("sqrt(-4)", RuntimeFault, codes.MATH_DOMAIN),
    ("APOS", CompileError, codes.ARGUMENT_MISSING),
    ("1 +", CompileError, codes.ARGUMENT_MISSING),
    ("MST(0).#NOPE", CompileError, codes.BAD_ARGUMENT),
])
def test_bad_queries(acspl_ctl, text, error, code):
    with pytest.raises(error) as err:
        acspl_ctl.programs.query(text)
    assert err.value.code == code


def test_immediate_commands(acspl_ctl):
    pm = acspl_ctl.programs
    pm.immediate("GLOBAL REAL V(3)")
    pm.immediate("V(0) = 1\nV(1) = 2")               # every line of the text runs
    pm.immediate("IF V(0) = 1; V(2) = 3; ELSE; V(2) = -3; END")
    pm.immediate("GOTO SKIP; V(0) = 99; SKIP: V(1) = V(1) * 10")
    assert pm.query("V") == "1 20 3"
    assert pm.immediate("VEL(X) = 40").wait_axes == []
    assert acspl_ctl.variable("VEL", 0) == 40
    pm.immediate("ENABLE ALL")
    assert acspl_ctl.enabled.all()
    result = pm.immediate("PTP/e X, 5")
    assert result.wait_axes == [0] and acspl_ctl.axis_moving(0)
    acspl_ctl.wait()
    assert pm.query("X_APOS") == "5"
    pm.immediate("DISABLE ALL")
    assert not acspl_ctl.enabled.any()


@pytest.mark.parametrize("text, what", [
    ("WAIT 10", "WAIT"), ("TILL 1", "TILL"), ("WHILE 1; END", "WHILE"), ("LOOP 3; END", "LOOP"),
    ("L: GOTO L", "backward GOTO"), ("CALL L; L: RET", "CALL"), ("BLOCK; WHILE 0; END; END", "WHILE"),
    ("ON 1; RET", "ON"), ("ENABLE ALL; PTP/e X, 1; VEL(X) = 5", "PTP/e"),
])
def test_immediate_refuses_waits_and_loops(acspl_ctl, text, what):
    with pytest.raises(AcsplError) as err:
        acspl_ctl.programs.immediate(text)
    assert err.value.code == codes.COMMAND_REFUSED and what in str(err.value)


def test_immediate_runtime_errors_raise_and_leave_the_twin_running(acspl_ctl):
    pm = acspl_ctl.programs
    with pytest.raises(RuntimeFault) as err:
        pm.immediate("PTP X, 10")
    assert err.value.code == codes.MOTOR_DISABLED
    with pytest.raises(RuntimeFault) as err:
        pm.immediate("GLOBAL REAL Q\nQ = 1 / Q")
    assert err.value.code == codes.DIVISION_BY_ZERO
    assert pm.query("Q") == "0"          # the declaration took effect, the assignment did not
    acspl_ctl.sleep(0.01)
