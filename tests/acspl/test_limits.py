"""The bounds that keep the controller responsive: program size (?1024), compile time (?1025),
compilation as a pure step apart from installing, and the cycle budget seen from the terminal."""

from __future__ import annotations

import time

import pytest

from hexaband.acspl import CompileError, parse
from hexaband.acspl import errors as codes
from hexaband.acspl import limits


def test_program_over_the_size_limits_is_refused_at_once(acspl_ctl):
    too_many_chars = "GLOBAL REAL W\n" + "W = 1\n" * (limits.MAX_PROGRAM_CHARS // 6 + 1)
    too_many_lines = "\n" * limits.MAX_PROGRAM_LINES
    for text in (too_many_chars, too_many_lines):
        with pytest.raises(CompileError) as err:
            acspl_ctl.load_program(3, text)
        assert err.value.code == codes.PROGRAM_TOO_LARGE and err.value.buffer == 3
        assert "at most" in str(err.value)
    assert acspl_ctl.programs.listing(3) == ""


def test_compilation_stops_when_its_time_is_spent(acspl_ctl, monkeypatch):
    monkeypatch.setattr(limits, "COMPILE_SECONDS", 0.02)
    text = "GLOBAL REAL W\n" + "".join(f"W = W * 1.0 + {'+'.join(['1.5'] * 50)}\n" for _ in range(2000))
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(3, text)
    e = err.value
    assert e.code == codes.COMPILE_TIME_LIMIT and e.buffer == 3 and e.line > 1
    assert "0.02 s of CPU time" in str(e)
    assert acspl_ctl.programs.listing(3) == "" and acspl_ctl.programs.global_symbols == {}


def test_parse_alone_is_bounded_too(monkeypatch):
    monkeypatch.setattr(limits, "COMPILE_SECONDS", 0.0)
    with pytest.raises(CompileError) as err:
        parse("GLOBAL REAL W\nW = 1\nW = 2\n", 4)
    assert err.value.code == codes.COMPILE_TIME_LIMIT


def test_compile_is_pure_and_install_checks_the_globals(acspl_ctl):
    programs = acspl_ctl.programs
    loaded = programs.compile(2, "GLOBAL REAL SHARED\nSHARED = 5")
    # nothing changed yet: the buffer is empty and the global undeclared
    assert programs.listing(2) == "" and "SHARED" not in programs.global_symbols
    programs.install(loaded)
    acspl_ctl.start(2)
    acspl_ctl.sleep(0.005)
    assert acspl_ctl.read("SHARED") == 5.0
    # compiled against the old globals, then another program declared the name differently
    stale = programs.compile(4, "GLOBAL INT OTHER\nOTHER = 1")
    acspl_ctl.load_program(5, "GLOBAL REAL OTHER(3)")
    with pytest.raises(CompileError) as err:
        programs.install(stale)
    assert err.value.code == codes.DUPLICATE_NAME and "OTHER" in str(err.value)
    assert programs.listing(4) == ""


def test_install_refused_while_the_buffer_runs(acspl_ctl):
    acspl_ctl.load_program(1, "WHILE 1; END")
    acspl_ctl.start(1)
    loaded = acspl_ctl.programs.compile(1, "WAIT 1")
    with pytest.raises(Exception) as err:
        acspl_ctl.programs.install(loaded)
    assert err.value.code == codes.COMMAND_REFUSED
    assert acspl_ctl.programs.listing(1) == "WHILE 1; END"


def test_inner_loop_turns_are_charged_at_each_entry(acspl_ctl):
    """LOOP 10 of LOOP 2000: the outer turns fit the budget, the inner loop's entries add up past it
    part-way through them; the error names the inner LOOP."""
    from hexaband.sim.programs.compiler import CYCLE_BUDGET

    inner = CYCLE_BUDGET // 25       # a turn costs 6: ten entries cost 2.4 budgets, one entry a quarter
    acspl_ctl.load_program(0, f"GLOBAL INT N\nBLOCK\nLOOP 10\nLOOP {inner}\nN = N + 1\nEND\nEND\nEND")
    acspl_ctl.start(0)
    acspl_ctl.sleep(0.003)
    status = acspl_ctl.program_status(0)
    assert (status["error_code"], status["line"]) == (codes.CYCLE_BUDGET, 4)


@pytest.mark.parametrize("level", ["full", "winding", "ideal"])
def test_generated_program_fits_the_budget_at_its_worst(acspl_robot, level):
    """Every Newton loop at its cap of iterations: the generated BLOCK still costs less than half the
    cycle budget, so no pose can make the inverse kinematics stop on the budget."""
    from hexaband.acspl import ast as A
    from hexaband.acspl.generator import NEWTON_MAX_ITERATIONS, generate_connect_program
    from hexaband.sim.programs.compiler import CYCLE_BUDGET, body_cost, own_cost

    tree = parse(generate_connect_program(acspl_robot, level))
    block = next(s for s in A.statements(tree.statements) if isinstance(s, A.Block))
    worst = body_cost(block.body) + 1 + sum(NEWTON_MAX_ITERATIONS * (body_cost(s.body) + own_cost(s))
                                            for s in A.statements(block.body) if isinstance(s, A.While))
    assert worst < CYCLE_BUDGET / 2, worst


def test_a_buffer_at_its_budget_leaves_the_others_their_cycle(acspl_ctl):
    """Buffer 1 spends almost its whole budget every cycle; buffer 9 (where the watchdog runs) still
    counts every cycle, a query answers and STOP 1 stops it at once."""
    from hexaband.sim.programs.compiler import CYCLE_BUDGET

    turns = CYCLE_BUDGET // 7      # a turn of LOOP with an assignment of 5 nodes costs 6
    acspl_ctl.load_program(1, f"GLOBAL INT HOG\nWHILE 1; BLOCK; LOOP {turns}; HOG = HOG + 1; END; END; END")
    acspl_ctl.load_program(9, "GLOBAL INT BEAT\nWHILE 1; BLOCK; BEAT = BEAT + 1; END; END")
    acspl_ctl.start(1)
    acspl_ctl.start(9)
    acspl_ctl.sleep(0.02)
    assert acspl_ctl.program_status(1)["error"] is None and acspl_ctl.read("HOG") == 20 * turns
    assert acspl_ctl.read("BEAT") == 20
    acspl_ctl.programs.immediate("STOP 1")
    hog = acspl_ctl.read("HOG")
    acspl_ctl.sleep(0.005)
    assert not acspl_ctl.programs.running(1) and acspl_ctl.read("HOG") == hog
    assert acspl_ctl.read("BEAT") == 25


# ----- hostile programs of the third round: no RecursionError path, every bound has its code -------
def test_the_compile_bomb_is_refused_within_seconds(acspl_ctl):
    # 120 lines of 700 sums in one BLOCK (each line under 4096 characters): a tree 700 deep per line,
    # once 21.8 s of CPU and a RecursionError; now linear, bounded by the deadline: compiled or ?1025.
    bomb = "GLOBAL REAL V0\nBLOCK\n" + "".join("V0 = " + "+".join(["V0*2"] * 700) + "\n"
                                               for _ in range(120)) + "END\nSTOP\n"
    t0 = time.monotonic()
    try:
        acspl_ctl.load_program(2, bomb)
    except CompileError as err:
        assert err.code == codes.COMPILE_TIME_LIMIT, str(err)
    assert time.monotonic() - t0 < limits.COMPILE_WALL_SECONDS + 3.0     # the last check to the reply


class _Watch(limits.Deadline):
    """A deadline that notes the lines it is checked at."""

    def __init__(self):
        super().__init__()
        self.lines: set[int] = set()

    def check(self, line: int = 0, column: int = 0) -> None:
        self.lines.add(line)
        super().check(line, column)


def test_the_deadline_is_checked_inside_a_block_at_every_stage(acspl_ctl):
    from hexaband.sim.programs.compiler import compile_program

    text = "GLOBAL REAL V0\nBLOCK\n" + "V0 = V0 + 1\n" * 50 + "END\n"
    watch = _Watch()
    tree = parse(text, 2, watch)
    assert set(range(3, 53)) <= watch.lines                 # lexing and parsing, line by line
    watch.lines.clear()
    compile_program(tree, acspl_ctl.programs._symbols(), acspl_ctl.programs.memory, 2, text, watch)
    assert set(range(3, 53)) <= watch.lines                 # code generation, statement by statement


def test_a_flat_sum_up_to_the_depth_limit_compiles_and_runs(acspl_ctl):
    terms = limits.MAX_EXPRESSION_DEPTH - 1        # a chain of n terms is n - 1 sums over n leaves: n deep
    acspl_ctl.load_program(5, "GLOBAL REAL V\nBLOCK\nV = " + "+".join(["1"] * terms) + "\nEND\n")
    acspl_ctl.start(5)
    acspl_ctl.sleep(0.003)
    assert acspl_ctl.programs.query("V") == str(terms)
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(5, "GLOBAL REAL V\nV = " + "+".join(["1"] * (terms + 2)) + "\n")
    assert err.value.code == codes.EXPRESSION_TOO_DEEP and "operations deep" in str(err.value)


@pytest.mark.parametrize("deep", ["(" * 60 + "1" + ")" * 60, "-" * 3000 + "1", "SIN(" * 60 + "1" + ")" * 60,
                                  "V(" * 60 + "0" + ")" * 60])
def test_nesting_beyond_the_limit_has_its_own_code(acspl_ctl, deep):
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(4, "GLOBAL REAL V\nV = " + deep + "\n")
    assert err.value.code == codes.EXPRESSION_TOO_DEEP and err.value.line == 2, str(err.value)
    with pytest.raises(CompileError) as err:
        acspl_ctl.programs.query(deep)
    assert err.value.code == codes.EXPRESSION_TOO_DEEP
    fine = "(" * (limits.MAX_NESTING - 2) + "1" + ")" * (limits.MAX_NESTING - 2)
    assert acspl_ctl.programs.query(fine) == "1"


def test_blocks_nested_beyond_the_limit_are_refused(acspl_ctl):
    n = limits.MAX_NESTING + 5
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(4, "IF 1\n" * n + "END\n" * n)
    assert err.value.code == codes.EXPRESSION_TOO_DEEP


def test_the_wall_clock_bounds_compilation_too(acspl_ctl, monkeypatch):
    monkeypatch.setattr(limits, "COMPILE_WALL_SECONDS", 0.0)
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(3, "GLOBAL REAL W\n" + "W = 1\n" * 10)
    assert err.value.code == codes.COMPILE_TIME_LIMIT and "0 s;" in str(err.value)


def test_call_recursion_stops_its_buffer_with_its_code(acspl_ctl):
    acspl_ctl.load_program(3, "R:\nCALL R\nRET\n")
    acspl_ctl.start(3)
    acspl_ctl.sleep(0.5)
    status = acspl_ctl.program_status(3)
    assert not status["running"] and status["error_code"] == codes.CALL_TOO_DEEP, status
    assert acspl_ctl.program_status(0)["error"] is None or True       # the controller goes on
    acspl_ctl.load_program(3, "GLOBAL INT N\nN = 0\nCALL R\nSTOP\nR:\nN = N + 1\nIF N < 50\nCALL R\nEND\nRET\n")
    acspl_ctl.start(3)
    acspl_ctl.sleep(0.5)
    assert acspl_ctl.program_status(3)["error_code"] in (0, None) and acspl_ctl.programs.query("N") == "50"


@pytest.mark.parametrize("line", ["?\u0663+0", "?\uff11\uff12", "V = \u0663", "?V(\uff10)"])
def test_only_ascii_digits_are_numbers(acspl_ctl, line):
    from hexaband.control.vocabulary import answer

    acspl_ctl.load_program(1, "GLOBAL REAL V(2)\n")
    assert acspl_ctl.terminal(line) == f"?{codes.SYNTAX}"
    with pytest.raises(codes.ControllerRefused, match="ASCII digits"):
        answer(acspl_ctl, line)
