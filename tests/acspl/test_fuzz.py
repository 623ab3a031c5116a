"""ACSPL+ robustness with hypothesis: bad text never raises anything but AcsplError, and random valid
programs never disturb the controller or the other buffers."""

from __future__ import annotations

import hypothesis.strategies as st
from hypothesis import HealthCheck, given, settings

import hexaband
from hexaband.acspl import AcsplError, parse

FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PROGRAMS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])

COUNTER = "GLOBAL INT COUNT\nWHILE 1; BLOCK; COUNT = COUNT + 1; END; END"

TOKENS = ["GLOBAL", "LOCAL", "REAL", "INT", "V", "W", "ARR", "(", ")", "(0)", "(X)", "=", "+", "-", "*", "/", "<",
          ">", "<=", ">=", "<>", "&", "|", "~", "^", ",", ";", "\n", ":", ".#MOVE", ".#DEFCON", ".#NOPE", "IF",
          "ELSEIF", "ELSE", "END", "WHILE", "LOOP", "BLOCK", "TILL", "WAIT", "GOTO", "CALL", "RET", "ON", "START",
          "STOP", "CONNECT", "DEPENDS", "ENABLE", "DISABLE", "PTP", "PTP/rv", "JOG", "HALT", "KILL", "SET", "DC",
          "STOPDC", "APOS", "RPOS", "X_APOS", "MST(0)", "MFLAGS(0)", "FAULT", "TIME", "PI", "sin", "sqrt", "atan2",
          "pow", "ALL", "XYZABC", "L1", "L1:", "0", "1", "2.5", "1e3", "0x1F", "1e999", "-1", "10", "! note", "?",
          "\"", "#", "[", "]", "."]


def _controller():
    """A twin with motors enabled, so that random terminal lines may really move it."""
    ctl = hexaband.connect("sim", robot=hexaband.load_robot())
    ctl.enable()
    return ctl


def _load_only_acspl_errors(ctl, text: str) -> None:
    """parse, load into a buffer, query and run as a terminal line: only AcsplError may come out."""
    try:
        parse(text, 5)
    except AcsplError:
        pass
    try:
        ctl.load_program(5, text)
    except AcsplError:
        pass
    try:
        ctl.programs.query(text)
    except AcsplError:
        pass
    try:
        ctl.programs.immediate(text)
    except AcsplError:
        pass


def test_random_text_raises_only_acspl_errors():
    ctl = _controller()

    @FUZZ
    @given(st.text(max_size=200))
    def check(text):
        _load_only_acspl_errors(ctl, text)

    check()


def test_random_token_soups_raise_only_acspl_errors():
    ctl = _controller()

    @FUZZ
    @given(st.lists(st.sampled_from(TOKENS), max_size=40), st.sampled_from([" ", "", "\n"]))
    def check(tokens, sep):
        _load_only_acspl_errors(ctl, sep.join(tokens))

    check()


def test_deep_nesting_is_a_compile_error():
    ctl = _controller()
    for text in ["GLOBAL REAL V\nV = " + "(" * 500 + "1" + ")" * 500, "GLOBAL REAL V\nV = " + "-" * 3000 + "1",
                 "GLOBAL REAL V\nV = " + " + ".join(["1"] * 5000), "IF 1\n" * 400 + "END\n" * 400,
                 "GLOBAL REAL V\nV = " + "sin(" * 300 + "1" + ")" * 300]:
        _load_only_acspl_errors(ctl, text)
    ctl.load_program(5, "GLOBAL REAL V\nV = " + " + ".join(["1"] * 300))     # long but flat: fine
    ctl.start(5)
    ctl.sleep(0.002)
    assert ctl.programs.query("V") == "300"


# ----- random valid programs ------------------------------------------------------------------------
SCALARS = ["V0", "V1", "V2", "I0", "I1"]
DECLARATIONS = "GLOBAL REAL V0, V1, V2, ARR(4)\nGLOBAL INT I0, I1\nLOCAL INT K0, K1, K2\n"


def expressions(depth: int = 2):
    """Expressions over the declared variables; a few of them fail at run time (division by zero,
    a negative square root, an index out of range), most do not."""
    leaves = st.one_of(st.sampled_from(SCALARS + ["TIME", "X_APOS", "MST(0).#MOVE", "PI", "ARR(I0 & 3)"]),
                       st.integers(-5, 5).map(str), st.floats(-100, 100, allow_nan=False).map(lambda v: f"{v:.4g}"))
    if depth == 0:
        return leaves
    sub = expressions(depth - 1)
    safe = ["+", "-", "*", "<", ">", "=", "<>", "&", "|", "<=", ">="]
    return st.one_of(
        leaves,
        st.tuples(sub, st.sampled_from(safe), sub).map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
        st.tuples(sub, st.sampled_from(safe + ["/"]), sub).map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
        st.tuples(sub, sub).map(lambda t: f"({t[0]} / (abs({t[1]}) + 1))"),
        st.tuples(st.sampled_from(["sin", "cos", "abs", "floor", "ceil", "atan"]), sub)
        .map(lambda t: f"{t[0]}({t[1]})"),
        st.tuples(st.sampled_from(["sqrt(abs({}))", "log(abs({}) + 1)", "sqrt({})", "ARR({})"]), sub)
        .map(lambda t: t[0].format(t[1])),
        sub.map(lambda e: f"-{e}"),
    )


def statements(depth: int, in_block: bool = False):
    """Lists of lines; loops run a bounded number of turns with their own counters K0..K2. Inside
    a BLOCK only assignments, IF, WHILE and LOOP."""
    assignments = st.one_of(
        st.tuples(st.sampled_from(SCALARS), expressions()).map(lambda t: [f"{t[0]} = {t[1]}"]),
        st.tuples(st.integers(0, 3), expressions()).map(lambda t: [f"ARR({t[0]}) = {t[1]}"]),
    )
    simple = assignments if in_block else st.one_of(
        assignments, assignments, assignments,
        st.integers(0, 3).map(lambda n: [f"WAIT {n}"]),
        st.tuples(expressions(1), st.integers(0, 5)).map(lambda t: [f"TILL {t[0]}, {t[1]}"]),
        st.just(["PTP X, 1"]),               # motors are disabled: ?3254 stops the program
    )
    if depth == 0:
        return st.lists(simple, min_size=1, max_size=3).map(lambda ls: sum(ls, []))
    inner = statements(depth - 1, in_block)
    k = f"K{depth}"
    choices = [
        simple,
        st.tuples(expressions(1), inner, st.lists(st.tuples(expressions(1), inner), max_size=2),
                  st.one_of(st.none(), inner))
        .map(lambda t: [f"IF {t[0]}", *t[1]] + sum([[f"ELSEIF {c}", *b] for c, b in t[2]], [])
             + ([] if t[3] is None else ["ELSE", *t[3]]) + ["END"]),
        st.tuples(st.integers(0, 4), inner)
        .map(lambda t: [f"{k} = 0", f"WHILE {k} < {t[0]}", *t[1], f"{k} = {k} + 1", "END"]),
        st.tuples(st.integers(0, 4), inner).map(lambda t: [f"LOOP {t[0]}", *t[1], "END"]),
    ]
    if not in_block:
        choices.append(statements(depth - 1, in_block=True).map(lambda body: ["BLOCK", *body, "END"]))
    return st.lists(st.one_of(*choices), min_size=1, max_size=4).map(lambda ls: sum(ls, []))


def test_random_valid_programs_never_disturb_the_controller(acspl_robot):
    ctl = hexaband.connect("sim", robot=acspl_robot)
    ctl.load_program(0, COUNTER)
    ctl.start(0)

    @PROGRAMS
    @given(statements(2))
    def check(lines):
        text = DECLARATIONS + "\n".join(lines)
        ctl.load_program(3, text)               # valid by construction: it compiles
        count0, t0 = int(ctl.programs.query("COUNT")), ctl.time
        ctl.start(3)
        ctl.wait_program(3, timeout=2.0)
        ctl.sleep(0.003)
        status = ctl.program_status(3)
        assert not status["running"], text     # bounded loops: it ends (or stops on an error)
        if status["error"] is not None:
            assert isinstance(ctl.programs.error(3), AcsplError) and status["error_code"] > 0
        # the counter in buffer 0 went on, cycle by cycle
        assert ctl.program_status(0)["running"] and ctl.program_status(0)["error"] is None
        assert int(ctl.programs.query("COUNT")) - count0 == round((ctl.time - t0) * 1e3)

    check()
    ctl.sleep(0.01)
    assert not ctl.moving and not ctl.faults


TERMINAL_LINES = ["ENABLE ALL", "ENABLE X", "DISABLE ALL", "DISABLE Y", "PTP X, 5", "PTP/r (X,Y), 2, -2",
                  "PTP/rv Z, 3, 20",
                  "PTP/e A, 2", "PTP X, 1e6", "JOG/v X, 30", "JOG Y, -", "HALT ALL", "KILL X", "SET APOS(0) = 1",
                  "SET X_APOS = 0", "SET FPOS(0) = 1", "VEL(X) = 0", "VEL(Y) = 50", "ACC(T) = -1", "FMASK(0) = 0",
                  "MFLAGS(0).#DEFCON = 1", "MFLAGS(T).#DEFCON = 0", "CONNECT RPOS(T) = 1 / 0",
                  "CONNECT RPOS(T) = 2 * X_APOS", "CONNECT RPOS(0) = sqrt(-1)", "DEPENDS T, X", "START 3", "STOP 3",
                  "START 11", "GLOBAL REAL DCA(2)(20)", "DC DCA, 20, 1, TIME, 1 / X_APOS", "STOPDC", "SLLIMIT(0) = 1e9"]


def test_random_terminal_sessions_leave_the_twin_running(acspl_robot):
    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(st.lists(st.tuples(st.sampled_from(TERMINAL_LINES), st.integers(0, 30)), min_size=1, max_size=8))
    def check(session):
        ctl = hexaband.connect("sim", robot=acspl_robot)
        ctl.load_program(3, "GLOBAL INT COUNT3\nWHILE 1; BLOCK; COUNT3 = COUNT3 + 1; END; END")
        ctl.load_program(0, COUNTER)
        ctl.start(0)
        for line, ms in session:
            try:
                ctl.programs.immediate(line)
            except AcsplError:
                pass
            ctl.sleep(ms * 1e-3)            # the twin runs on whatever the line did
        assert ctl.program_status(0)["running"], ctl.program_status(0)
        assert int(ctl.programs.query("COUNT")) == round(ctl.time * 1e3)
        ctl.close()

    check()
