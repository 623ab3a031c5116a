"""ACSPL+ lexer and parser: each construct's syntax tree, the paper's listing, and compile errors with their codes."""

from __future__ import annotations

import math

import pytest

from hexaband.acspl import CompileError, parse, parse_expression
from hexaband.acspl import ast as A
from hexaband.acspl import errors as codes
from hexaband.acspl.lexer import tokenize


def only(text: str) -> A.Stmt:
    """The single statement of a program."""
    program = parse(text)
    assert len(program.statements) == 1, program.statements
    return program.statements[0]


def num(node: A.Expr) -> float:
    assert isinstance(node, A.Number), node
    return node.value


# ----- lexer --------------------------------------------------------------------------------------
def test_lexer_positions_comments_and_separators():
    tokens = tokenize("v = 1 ! a comment; not code\n  W=2;X_APOS")
    assert [(t.kind, t.text) for t in tokens] == [
        ("NAME", "V"), ("OP", "="), ("NUMBER", "1"), ("NEWLINE", "\n"),
        ("NAME", "W"), ("OP", "="), ("NUMBER", "2"), ("NEWLINE", ";"), ("NAME", "X_APOS"),
        ("NEWLINE", "\n"), ("EOF", "")]
    assert (tokens[4].line, tokens[4].column) == (2, 3)
    assert (tokens[8].line, tokens[8].column) == (2, 7)


@pytest.mark.parametrize("text, value", [("12", 12.0), ("1.5", 1.5), (".25", 0.25), ("3.", 3.0), ("2e3", 2000.0),
                                         ("1.5E-2", 0.015), ("0x1F", 31.0), ("0XfF", 255.0)])
def test_lexer_numbers(text, value):
    tokens = tokenize(text)
    assert [t.kind for t in tokens] == ["NUMBER", "NEWLINE", "EOF"]
    assert tokens[0].value == value


def test_lexer_switches_only_after_commands():
    assert [(t.kind, t.text) for t in tokenize("PTP/rv X, 1, 2")[:3]] == [("NAME", "PTP"), ("SWITCH", "RV"),
                                                                           ("NAME", "X")]
    # a division of two names is a division, not a switch
    assert [(t.kind, t.text) for t in tokenize("V = W/X")][2:5] == [("NAME", "W"), ("OP", "/"), ("NAME", "X")]
    assert [(t.kind, t.text) for t in tokenize("V = PTP/X")][2:5] == [("NAME", "PTP"), ("OP", "/"), ("NAME", "X")]
    assert [(t.kind, t.text) for t in tokenize("L1: PTP/e X, 1")][2:4] == [("NAME", "PTP"), ("SWITCH", "E")]
    assert [(t.kind, t.text) for t in tokenize("IF 1; JOG/v X, 1")][3:5] == [("NAME", "JOG"), ("SWITCH", "V")]


def test_lexer_rejects_bad_characters_and_huge_numbers():
    with pytest.raises(CompileError) as err:
        tokenize('V = $', buffer=3)
    assert (err.value.code, err.value.buffer, err.value.line, err.value.column) == (codes.SYNTAX, 3, 1, 5)
    with pytest.raises(CompileError) as err:       # a string is a token, but only DISP takes one
        parse('V = "text"', buffer=3)
    assert (err.value.code, err.value.line, err.value.column) == (codes.SYNTAX, 1, 5)
    with pytest.raises(CompileError) as err:
        tokenize("V = 1e999")
    assert err.value.code == codes.BAD_ARGUMENT and err.value.column == 5


# ----- expressions --------------------------------------------------------------------------------
def test_precedence_and_associativity():
    e = parse_expression("1 + 2 * 3 - 4 / 2")
    assert isinstance(e, A.Binary) and e.op == "-"
    assert e.left.op == "+" and e.left.right.op == "*" and e.right.op == "/"
    e = parse_expression("A_APOS > 1 & B_APOS < 2 | ^V = 0")
    assert e.op == "|" and e.left.op == "&" and e.left.left.op == ">" and e.right.op == "="
    assert isinstance(e.right.left, A.Unary) and e.right.left.op == "^"
    e = parse_expression("-(1 - 2) - 3")
    assert e.op == "-" and isinstance(e.left, A.Unary) and e.left.operand.op == "-"
    for op in ("=", "<>", "<", ">", "<=", ">=", "&", "|", "~"):
        assert parse_expression(f"1 {op} 2").op == op
    assert parse_expression("~V").op == "~"


def test_functions_and_constants():
    e = parse_expression("atan2(sin(V), cos(PI)) + sqrt(abs(-2)) + pow(2, 3) + min(1, 2) + max(exp(1), log(3))"
                         " + floor(1.5) + ceil(1.5) + tan(asin(0.5)) + acos(atan(1))")
    calls = []

    def walk(node):
        if isinstance(node, A.Call):
            calls.append(node.function)
            for a in node.args:
                walk(a)
        elif isinstance(node, A.Binary):
            walk(node.left)
            walk(node.right)
        elif isinstance(node, A.Unary):
            walk(node.operand)

    walk(e)
    assert sorted(calls) == sorted(["ATAN2", "SIN", "COS", "SQRT", "ABS", "POW", "MIN", "MAX", "EXP", "LOG", "FLOOR",
                                    "CEIL", "TAN", "ASIN", "ACOS", "ATAN"])
    assert math.isclose(num(parse_expression("PI")), math.pi)


@pytest.mark.parametrize("text", ["APOS(0)", "APOS(X)", "X_APOS", "apos(x)", "x_apos"])
def test_axis_variable_forms(text):
    e = parse_expression(text)
    assert isinstance(e, A.AxisVariable) and e.name == "APOS" and num(e.axis) == 0


@pytest.mark.parametrize("name", ["APOS", "RPOS", "FPOS", "FVEL", "PE", "VEL", "ACC", "DEC", "JERK", "KDEC", "MST",
                                  "AST", "FAULT", "FMASK", "MFLAGS", "MERR", "SLLIMIT", "SRLIMIT", "CERRV"])
def test_standard_variables(name):
    for text, axis in ((f"{name}(2)", 2), (f"{name}(C)", 6), (f"B_{name}", 5)):
        e = parse_expression(text)
        assert isinstance(e, A.AxisVariable) and (e.name, num(e.axis)) == (name, axis)
    assert isinstance(parse_expression("TIME"), A.SystemVariable)


def test_axis_expression_and_bits():
    e = parse_expression("APOS(I + 1)")
    assert isinstance(e.axis, A.Binary) and e.axis.op == "+"
    e = parse_expression("MST(0).#MOVE")
    assert isinstance(e, A.Bit) and e.bit == "MOVE" and e.target.name == "MST"
    e = parse_expression("MFLAGS(Y).#DEFCON")
    assert e.bit == "DEFCON" and num(e.target.axis) == 1
    e = parse_expression("^FAULT(0).#LL")
    assert isinstance(e, A.Unary) and isinstance(e.operand, A.Bit) and e.operand.bit == "LL"


def test_arrays():
    e = parse_expression("ARR(1)(I)")
    assert isinstance(e, A.Name) and e.name == "ARR" and len(e.indices) == 2
    assert num(e.indices[0]) == 1 and e.indices[1].name == "I"


# ----- statements ---------------------------------------------------------------------------------
def test_declarations():
    s = only("GLOBAL REAL V, ARR(10), M2(3)(4)")
    assert isinstance(s, A.Declare) and (s.scope, s.kind) == ("GLOBAL", "REAL")
    assert s.names == (("V", ()), ("ARR", (10,)), ("M2", (3, 4)))
    assert only("LOCAL INT I").scope == "LOCAL" and only("INT K(2)").kind == "INT"
    assert only("REAL W").scope == "LOCAL"


def test_assignments():
    s = only("V = 2 * W")
    assert isinstance(s, A.Assign) and s.target.name == "V" and s.value.op == "*"
    s = only("ARR(3) = 1")
    assert s.target.indices and num(s.target.indices[0]) == 3
    s = only("VEL(X) = 50")
    assert isinstance(s.target, A.AxisVariable) and s.target.name == "VEL"
    s = only("MFLAGS(0).#DEFCON = 0")
    assert isinstance(s.target, A.Bit) and s.target.bit == "DEFCON"


def test_control_flow():
    s = only("WHILE V < 10\n  V = V + 1\nEND")
    assert isinstance(s, A.While) and len(s.body) == 1 and s.end_line == 3
    s = only("LOOP 5; V = V + 1; END")
    assert isinstance(s, A.Loop) and num(s.count) == 5
    s = only("IF V = 1\n W = 1\nELSEIF V = 2\n W = 2\nELSEIF V = 3\n W = 3\nELSE\n W = 4\nEND")
    assert isinstance(s, A.If) and len(s.branches) == 3 and len(s.otherwise) == 1
    assert [line for _, _, line in s.branches] == [1, 3, 5] and s.end_line == 9
    s = only("IF V; IF W; U = 1; END; END")
    assert isinstance(s.branches[0][1][0], A.If)
    s = only("BLOCK\n V = 1\n W = 2\nEND")
    assert isinstance(s, A.Block) and len(s.body) == 2 and s.end_line == 4


def test_block_may_hold_commands_but_nothing_that_waits():
    s = only("BLOCK\n  VEL(X) = 20\n  PTP/r X, 1\n  START 1\n  IF V; CONNECT RPOS(3) = 1; END\nEND")
    assert [type(x).__name__ for x in s.body] == ["Assign", "Motion", "Start", "If"]
    for bad, line in (("WAIT 1", 2), ("PTP/e X, 1", 2), ("GOTO L1", 2), ("L1:", 2), ("TILL 1", 2), ("CALL L1", 2),
                      ("IF 1\n WAIT 1\n END", 3), ("BLOCK; END", 2)):
        with pytest.raises(CompileError) as err:
            parse(f"BLOCK\n{bad}\nEND\nL1:")
        assert (err.value.code, err.value.line) == (codes.SYNTAX, line), bad
        assert "not allowed inside BLOCK" in str(err.value)


def test_waits_labels_calls():
    program = parse("TILL MST(0).#MOVE = 0\nTILL V > 1, 500\nWAIT 10\nTOP: V = 1\nGOTO TOP\nCALL SUB\nSTOP\n"
                    "SUB:\nRET")
    kinds = [type(s).__name__ for s in program.statements]
    assert kinds == ["Till", "Till", "Wait", "Label", "Assign", "Goto", "CallLabel", "Stop", "Label", "Ret"]
    assert program.statements[0].timeout is None and num(program.statements[1].timeout) == 500
    assert program.statements[5].label == "TOP" and program.statements[6].label == "SUB"


def test_autoroutine_is_separate():
    program = parse("V = 1\nSTOP\nON FAULT(0).#LL\n  W = W + 1\nRET\n")
    assert [type(s).__name__ for s in program.statements] == ["Assign", "Stop"]
    (on,) = program.autoroutines
    assert isinstance(on, A.On) and isinstance(on.condition, A.Bit) and len(on.body) == 1


def test_buffers_connect_depends_set_dc():
    program = parse("START 2\nSTART 3, LBL\nSTOP 2\nSTOP\nCONNECT RPOS(0) = APOS(0) * 2\nDEPENDS 0, (0, 1)\n"
                    "DEPENDS X,XYZABC\nSET APOS(4) = 1.5\nDC ARR, 100, 2, TIME, APOS(0)\nSTOPDC")
    s = program.statements
    assert num(s[0].buffer) == 2 and s[0].label is None and s[1].label == "LBL"
    assert num(s[2].buffer) == 2 and s[3].buffer is None
    assert isinstance(s[4], A.Connect) and num(s[4].axis) == 0 and s[4].formula.op == "*"
    assert [num(a) for a in s[5].axes] == [0, 1]
    assert num(s[6].axis) == 0 and [num(a) for a in s[6].axes] == [0, 1, 2, 4, 5, 6]
    assert isinstance(s[7], A.SetVariable) and s[7].target.name == "APOS" and num(s[7].target.axis) == 4
    assert isinstance(s[8], A.DataCollection) and s[8].array == "ARR" and len(s[8].variables) == 2
    assert isinstance(s[9], A.StopDataCollection)


def test_motion_commands():
    s = parse("ENABLE X\nENABLE (0,1)\nDISABLE ALL\nPTP X, 10\nPTP/r (0,1), 1, 2\nPTP/rv XY, 1, 2, 30\n"
              "PTP/e Z, -600\nJOG X\nJOG/v X, -20\nJOG Y, -\nHALT X\nKILL ALL").statements
    assert [(m.command, m.switches, len(m.axes), len(m.args)) for m in s] == [
        ("ENABLE", "", 1, 0), ("ENABLE", "", 2, 0), ("DISABLE", "", 8, 0), ("PTP", "", 1, 1), ("PTP", "R", 2, 2),
        ("PTP", "RV", 2, 3), ("PTP", "E", 1, 1), ("JOG", "", 1, 0), ("JOG", "V", 1, 1), ("JOG", "D", 1, 1),
        ("HALT", "", 1, 0), ("KILL", "", 8, 0)]
    assert [num(a) for a in s[5].axes] == [0, 1]
    assert num(s[9].args[0]) == -1.0


def test_positions_are_one_based():
    program = parse("\n\n   V = 1;  W = 2\n")
    assert [(s.line, s.column) for s in program.statements] == [(3, 4), (3, 12)]


# ----- the paper's listing ------------------------------------------------------------------------
def test_paper_listing_parses(acspl_paper_listing):
    program = parse(acspl_paper_listing)
    s = program.statements
    connects = [x for x in s if isinstance(x, A.Connect)]
    depends = [x for x in s if isinstance(x, A.Depends)]
    assert [num(c.axis) for c in connects] == [0, 1, 2, 4, 5, 6]
    assert [num(d.axis) for d in depends] == [0, 1, 2, 4, 5, 6]
    assert all([num(a) for a in d.axes] == [0, 1, 2, 4, 5, 6] for d in depends)
    assert connects[0].formula.function == "SQRT"
    loop = s[-1]
    assert isinstance(loop, A.While) and num(loop.condition) == 1
    (block,) = loop.body
    assert isinstance(block, A.Block) and len(block.body) == 6 + 6 + 18
    first = block.body[0]
    assert first.target.name == "CA" and first.value.function == "COS"
    angle = first.value.args[0]
    assert angle.op == "/" and angle.left.op == "*" and isinstance(angle.left.left, A.AxisVariable)
    assert block.body[10].target.name == "C20" and isinstance(block.body[10].value, A.Unary)


# ----- compile errors: code, buffer, line, column -------------------------------------------------
# Programs that must not compile, with their code, line and column: programs/bad (test_programs.py).


def test_failed_load_keeps_the_previous_program(acspl_ctl):
    acspl_ctl.load_program(1, "GLOBAL REAL V\nV = 1")
    with pytest.raises(CompileError):
        acspl_ctl.load_program(1, "V = NOPE")
    assert acspl_ctl.programs.listing(1) == "GLOBAL REAL V\nV = 1"
    acspl_ctl.start(1)
    acspl_ctl.sleep(0.005)
    assert acspl_ctl.programs.query("V") == "1"


def test_globals_shared_between_buffers_must_agree(acspl_ctl):
    acspl_ctl.load_program(0, "GLOBAL REAL SHARED(3)")
    acspl_ctl.load_program(1, "GLOBAL REAL SHARED(3)\nSHARED(2) = 5")    # the same declaration: fine
    with pytest.raises(CompileError) as err:
        acspl_ctl.load_program(2, "GLOBAL REAL SHARED(4)")
    assert err.value.code == codes.DUPLICATE_NAME and err.value.buffer == 2
    # a LOCAL may hide a global of the same name
    acspl_ctl.load_program(3, "LOCAL INT SHARED\nSHARED = 2")
