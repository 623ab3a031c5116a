"""ACSPL+ parser: tokens → syntax tree (recursive descent), errors with line, column and code."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from ..control.codes import AXIS_LETTERS, AXIS_VARIABLES
from . import ast as A
from . import errors as codes
from .commands import COMMANDS
from .errors import CompileError
from .lexer import Token, tokenize
from .limits import MAX_NESTING, Deadline, check_depth, check_size, nesting_error

__all__ = ["parse", "parse_expression", "AXIS_VARIABLES", "SYSTEM_VARIABLES", "AXIS_LETTERS", "FUNCTIONS", "STATEMENTS",
           "RULES", "Statement"]

SYSTEM_VARIABLES = {"TIME"}
FUNCTIONS = {"SIN": 1, "COS": 1, "TAN": 1, "ASIN": 1, "ACOS": 1, "ATAN": 1, "ATAN2": 2, "SQRT": 1, "ABS": 1,
             "POW": 2, "EXP": 1, "LOG": 1, "LOG10": 1, "FLOOR": 1, "CEIL": 1, "MIN": 2, "MAX": 2, "SIGN": 1,
             "ROUND": 1, "TRUNC": 1}
BLOCK_ENDS = {"END", "ELSE", "ELSEIF"}
MAX_ARRAY_ELEMENTS = 1_000_000      # per array (a twin setting; the controller's memory is smaller still)
# Binary operators by precedence, lowest first; "~" between operands is exclusive or.
PRECEDENCE = [("|", "~"), ("&",), ("=", "<>", "<", ">", "<=", ">="), ("+", "-"), ("*", "/")]


class _Parser:
    def __init__(self, tokens: list[Token], buffer: int | None, deadline: Deadline | None = None):
        self.tokens = tokens
        self.pos = 0
        self.buffer = buffer
        self.deadline = deadline
        self.nesting = 0          # expressions and signs open (limits.MAX_NESTING)

    # ----- token helpers --------------------------------------------------------------------------
    @property
    def tok(self) -> Token:
        return self.tokens[self.pos]

    def error(self, message: str, tok: Token | None = None, code: int = codes.SYNTAX) -> CompileError:
        tok = tok or self.tok
        return CompileError(code, message, self.buffer, tok.line, tok.column)

    def next(self) -> Token:
        tok = self.tokens[self.pos]
        self.pos += 1
        return tok

    def at(self, kind: str, text: str | None = None) -> bool:
        return self.tok.kind == kind and (text is None or self.tok.text == text)

    def accept(self, kind: str, text: str | None = None) -> Token | None:
        return self.next() if self.at(kind, text) else None

    def expect(self, kind: str, text: str | None = None, what: str | None = None) -> Token:
        if not self.at(kind, text):
            found = "end of line" if self.tok.kind == "NEWLINE" else repr(self.tok.text or self.tok.kind)
            raise self.error(f"expected {what or text or kind}, found {found}",
                             code=codes.ARGUMENT_MISSING if self.tok.kind in ("NEWLINE", "EOF") else codes.SYNTAX)
        return self.next()

    def skip_newlines(self) -> None:
        """Step over empty lines (and the line ends of comments)."""
        while self.at("NEWLINE"):
            self.next()

    def end_of_statement(self) -> None:
        if not (self.at("NEWLINE") or self.at("EOF")):
            raise self.error(f"unexpected {self.tok.text!r} after the statement")
        self.skip_newlines()

    # ----- program and statements -----------------------------------------------------------------
    def program(self) -> A.Program:
        self.skip_newlines()
        body = self.statements(stop=set())
        if not self.at("EOF"):
            raise self.error(f"{self.tok.text} without a matching block", code=codes.UNBALANCED_BLOCK)
        autos = tuple(s for s in body if isinstance(s, A.On))
        return A.Program(tuple(s for s in body if not isinstance(s, A.On)), autos)

    def statements(self, stop: set[str]) -> tuple[A.Stmt, ...]:
        out: list[A.Stmt] = []
        while not self.at("EOF"):
            if self.at("NAME") and self.tok.text in stop:
                break
            if self.at("NAME") and self.tok.text in BLOCK_ENDS:
                raise self.error(f"{self.tok.text} without a matching block", code=codes.UNBALANCED_BLOCK)
            if self.deadline is not None:
                self.deadline.check(self.tok.line, self.tok.column)
            out.append(self.statement())
            check_depth(out[-1], self.buffer)
        return tuple(out)

    def block_body(self, opener: Token, stop: set[str]) -> tuple[A.Stmt, ...]:
        self.end_of_statement()
        body = self.nested(self.statements, stop)
        if self.at("EOF"):
            raise self.error(f"{opener.text} at line {opener.line} has no END", opener, code=codes.UNBALANCED_BLOCK)
        return body

    def statement(self) -> A.Stmt:
        tok = self.tok
        if tok.kind != "NAME":
            raise self.error(f"a statement cannot start with {tok.text!r}")
        # label
        if self.tokens[self.pos + 1].kind == "OP" and self.tokens[self.pos + 1].text == ":":
            self.pos += 2
            self.skip_newlines()
            return A.Label(tok.line, tok.column, tok.text)
        word = tok.text
        entry = STATEMENTS.get(word)
        if entry is not None and word not in AXIS_VARIABLES:
            self.next()
            return entry.parse(self, tok)
        if word in COMMANDS:
            self.next()
            return self.motion(tok)
        target = self.postfix()
        self.expect("OP", "=", "'=' of an assignment")
        value = self.expression()
        self.end_of_statement()
        if isinstance(target, (A.Number, A.Call, A.SystemVariable)):
            raise self.error("this cannot be assigned to", tok, code=codes.READ_ONLY)
        return A.Assign(tok.line, tok.column, target, value)

    def declaration_statement(self, tok: Token) -> A.Stmt:
        """GLOBAL or LOCAL REAL|INT names; a bare REAL or INT declares locals."""
        if tok.text in ("REAL", "INT"):
            self.pos -= 1
            return self.declaration(tok, "LOCAL")
        return self.declaration(tok, tok.text)

    def declaration(self, tok: Token, scope: str) -> A.Declare:
        kind_tok = self.expect("NAME", what="REAL or INT")
        if kind_tok.text not in ("REAL", "INT"):
            kind_tok = self.untyped_declaration(kind_tok)
        names = []
        while True:
            name = self.expect("NAME", what="a variable name")
            if _reserved(name.text):
                raise self.error(f"{name.text} is a reserved name", name, code=codes.DUPLICATE_NAME)
            dims = []
            while self.accept("OP", "("):
                size = self.expect("NUMBER", what="an array size")
                if size.value is None or size.value < 1 or size.value != int(size.value):
                    raise self.error(f"array size {size.text} must be a whole number ≥ 1", size, codes.BAD_ARGUMENT)
                dims.append(int(size.value))
                self.expect("OP", ")")
                if len(dims) > 2:
                    raise self.error(f"{name.text}: arrays have one or two dimensions", size, codes.BAD_ARGUMENT)
                if math.prod(dims) > MAX_ARRAY_ELEMENTS:
                    raise self.error(f"{name.text}: {math.prod(dims)} elements, more than {MAX_ARRAY_ELEMENTS}",
                                     size, codes.BAD_ARGUMENT)
            names.append((name.text, tuple(dims)))
            if not self.accept("OP", ","):
                break
        self.end_of_statement()
        return A.Declare(tok.line, tok.column, scope, kind_tok.text, tuple(names))

    def untyped_declaration(self, name: Token) -> Token:
        """``GLOBAL name`` / ``LOCAL name`` without a type declares a REAL (as older programs write):
        step back to the name and give the type."""
        self.pos -= 1
        return Token("NAME", "REAL", name.line, name.column)

    def stmt_disp(self, tok: Token) -> A.Stmt:
        """DISP items: strings and expressions, separated by commas."""
        items: list[str | A.Expr] = []
        while True:
            text = self.accept("STRING")
            items.append(text.text if text is not None else self.expression())
            if not self.accept("OP", ","):
                break
        self.end_of_statement()
        return A.Disp(tok.line, tok.column, tuple(items))

    def stmt_while(self, tok: Token) -> A.Stmt:
        cond = self.expression()
        body = self.block_body(tok, {"END"})
        end = self.next()
        self.end_of_statement()
        return A.While(tok.line, tok.column, cond, body, end.line)

    def stmt_loop(self, tok: Token) -> A.Stmt:
        count = self.expression()
        body = self.block_body(tok, {"END"})
        end = self.next()
        self.end_of_statement()
        return A.Loop(tok.line, tok.column, count, body, end.line)

    def stmt_block(self, tok: Token) -> A.Stmt:
        body = self.block_body(tok, {"END"})
        end = self.next()
        self.end_of_statement()
        self.check_block(body)
        return A.Block(tok.line, tok.column, body, end.line)

    def check_block(self, body: tuple[A.Stmt, ...]) -> None:
        """A BLOCK runs within one cycle: nothing in it may wait, jump or nest another BLOCK."""
        for stmt in body:
            waits = isinstance(stmt, A.Motion) and "E" in stmt.switches
            if not RULES[type(stmt)].in_block or waits:
                what = f"{stmt.command}/{stmt.switches.lower()}" if waits else type(stmt).__name__.upper()
                raise self.error(f"{what} is not allowed inside BLOCK", A_token(stmt), code=codes.SYNTAX)
            for child in A.bodies(stmt):
                self.check_block(child)

    def stmt_if(self, tok: Token) -> A.Stmt:
        branches = []
        cond = self.expression()
        cond_line = tok.line
        while True:
            body = self.block_body(tok, {"END", "ELSE", "ELSEIF"})
            branches.append((cond, body, cond_line))
            word = self.next()
            if word.text == "ELSEIF":
                cond_line = word.line
                cond = self.expression()
                continue
            if word.text == "ELSE":
                otherwise = self.block_body(tok, {"END"})
                end = self.next()
                self.end_of_statement()
                return A.If(tok.line, tok.column, tuple(branches), otherwise, end.line)
            self.end_of_statement()
            return A.If(tok.line, tok.column, tuple(branches), (), word.line)

    def stmt_till(self, tok: Token) -> A.Stmt:
        cond = self.expression()
        timeout = self.expression() if self.accept("OP", ",") else None
        self.end_of_statement()
        return A.Till(tok.line, tok.column, cond, timeout)

    def stmt_wait(self, tok: Token) -> A.Stmt:
        ms = self.expression()
        self.end_of_statement()
        return A.Wait(tok.line, tok.column, ms)

    def stmt_goto(self, tok: Token) -> A.Stmt:
        label = self.expect("NAME", what="a label")
        self.end_of_statement()
        return A.Goto(tok.line, tok.column, label.text)

    def stmt_call(self, tok: Token) -> A.Stmt:
        label = self.expect("NAME", what="a label")
        self.end_of_statement()
        return A.CallLabel(tok.line, tok.column, label.text)

    def stmt_ret(self, tok: Token) -> A.Stmt:
        self.end_of_statement()
        return A.Ret(tok.line, tok.column)

    def stmt_on(self, tok: Token) -> A.Stmt:
        cond = self.expression()
        body = self.block_body(tok, {"RET"})
        self.next()
        self.end_of_statement()
        return A.On(tok.line, tok.column, cond, body)

    def stmt_start(self, tok: Token) -> A.Stmt:
        buffer = self.expression()
        label = None
        if self.accept("OP", ","):
            line = self.accept("NUMBER")         # START buffer, line: a source line number
            label = str(int(line.value)) if line is not None else self.expect("NAME", what="a label or line").text
        self.end_of_statement()
        return A.Start(tok.line, tok.column, buffer, label)

    def stmt_stop(self, tok: Token) -> A.Stmt:
        buffer = None if (self.at("NEWLINE") or self.at("EOF")) else self.expression()
        self.end_of_statement()
        return A.Stop(tok.line, tok.column, buffer)

    def stmt_connect(self, tok: Token) -> A.Stmt:
        target = self.postfix()
        if not (isinstance(target, A.AxisVariable) and target.name == "RPOS"):
            raise self.error("CONNECT needs RPOS(axis) = formula", tok, code=codes.BAD_ARGUMENT)
        self.expect("OP", "=")
        formula = self.expression()
        self.end_of_statement()
        return A.Connect(tok.line, tok.column, target.axis, formula)

    def stmt_depends(self, tok: Token) -> A.Stmt:
        axis = self.axes()
        self.expect("OP", ",", "',' and the axes it depends on")
        axes = self.axes()
        self.end_of_statement()
        if len(axis) != 1:
            raise self.error("DEPENDS names one connected axis first", tok, code=codes.BAD_ARGUMENT)
        return A.Depends(tok.line, tok.column, axis[0], axes)

    def stmt_set(self, tok: Token) -> A.Stmt:
        target = self.postfix()
        if not isinstance(target, A.AxisVariable) or target.name not in ("APOS", "RPOS", "FPOS"):
            raise self.error("SET needs APOS, RPOS or FPOS of an axis", tok, code=codes.BAD_ARGUMENT)
        self.expect("OP", "=")
        value = self.expression()
        self.end_of_statement()
        return A.SetVariable(tok.line, tok.column, target, value)

    def stmt_dc(self, tok: Token) -> A.Stmt:
        switches = self.accept("SWITCH")
        axis = None
        if switches is not None and "S" in switches.text:       # DC/s axis, array, ...: per axis
            axis = self.expression()
            self.expect("OP", ",")
        array = self.expect("NAME", what="the array to fill").text
        self.expect("OP", ",")
        samples = self.expression()
        self.expect("OP", ",")
        period = self.expression()
        variables = []
        while self.accept("OP", ","):
            variables.append(self.expression())
        if not variables:
            raise self.error("DC needs at least one variable to collect", tok, code=codes.ARGUMENT_MISSING)
        self.end_of_statement()
        held = axis is not None and "W" in switches.text
        return A.DataCollection(tok.line, tok.column, array, samples, period, tuple(variables), axis, held)

    def stmt_stopdc(self, tok: Token) -> A.Stmt:
        switches = self.accept("SWITCH")
        axis = self.expression() if switches is not None and "S" in switches.text else None
        self.end_of_statement()
        return A.StopDataCollection(tok.line, tok.column, axis)

    def motion(self, tok: Token) -> A.Stmt:
        """A command statement of ``commands.COMMANDS``: switches, axes, values, then its entry's check."""
        command = COMMANDS[tok.text]
        switches_tok = self.accept("SWITCH")
        switches = switches_tok.text if switches_tok else ""
        if command.all_axes_when_bare and self.tok.kind in ("NEWLINE", "EOF"):
            axes = tuple(A.Number(tok.line, tok.column, float(a)) for a in range(8))
        else:
            axes = self.axes()
        args = []
        while self.accept("OP", ","):
            if tok.text == "JOG" and self.tok.kind == "OP" and self.tok.text in "+-" \
                    and self.tokens[self.pos + 1].kind in ("NEWLINE", "EOF"):
                # JOG X, - : the direction alone
                sign = self.next()
                args.append(A.Number(sign.line, sign.column, -1.0 if sign.text == "-" else 1.0))
                switches += "D"
                continue
            args.append(self.expression())
        self.end_of_statement()
        problem = command.check(switches, len(axes), len(args))
        if problem is not None:
            raise self.error(problem[1], tok, problem[0])
        return A.Motion(tok.line, tok.column, tok.text, switches, axes, tuple(args))

    def axes(self) -> tuple[A.Expr, ...]:
        """An axis, (a, b, ...), ALL, or run-together letters such as XYZABC."""
        tok = self.tok
        if self.accept("OP", "("):
            out = [self.expression()]
            while self.accept("OP", ","):
                out.append(self.expression())
            self.expect("OP", ")")
            return tuple(out)
        if tok.kind == "NAME" and tok.text == "ALL":
            self.next()
            return tuple(A.Number(tok.line, tok.column, float(a)) for a in range(8))
        if tok.kind == "NAME" and len(tok.text) > 1 and all(ch in AXIS_LETTERS for ch in tok.text) \
                and not (self.tokens[self.pos + 1].kind == "OP" and self.tokens[self.pos + 1].text == "("):
            self.next()
            return tuple(A.Number(tok.line, tok.column, float(AXIS_LETTERS.index(ch))) for ch in tok.text)
        return (self.expression(),)

    # ----- expressions ------------------------------------------------------------------------------
    def expression(self) -> A.Expr:
        return self.nested(self.binary, 0)

    def binary(self, level: int) -> A.Expr:
        if level == len(PRECEDENCE):
            return self.unary()
        left = self.binary(level + 1)
        while self.tok.kind == "OP" and self.tok.text in PRECEDENCE[level]:
            op = self.next()
            right = self.binary(level + 1)
            left = A.Binary(op.line, op.column, op.text, left, right)
        return left

    def unary(self) -> A.Expr:
        tok = self.tok
        if tok.kind == "OP" and tok.text in ("-", "+", "^", "~"):
            self.next()
            return A.Unary(tok.line, tok.column, tok.text, self.nested(self.unary))
        return self.postfix()

    def nested(self, parse, *args) -> A.Expr:
        """``parse(*args)`` one level deeper; ``?1026`` beyond ``MAX_NESTING`` levels, long before the
        parser's own recursion could reach Python's limit."""
        if self.nesting >= MAX_NESTING:
            raise nesting_error(self.buffer, self.tok.line, self.tok.column)
        self.nesting += 1
        try:
            return parse(*args)
        finally:
            self.nesting -= 1

    def postfix(self) -> A.Expr:
        expr = self.atom()
        while self.at("BIT"):
            bit = self.next()
            expr = A.Bit(bit.line, bit.column, expr, bit.text)
        return expr

    def arguments(self) -> list[A.Expr]:
        self.expect("OP", "(")
        if self.accept("OP", ")"):
            return []
        args = [self.expression()]
        while self.accept("OP", ","):
            args.append(self.expression())
        self.expect("OP", ")")
        return args

    def atom(self) -> A.Expr:
        tok = self.tok
        if tok.kind == "NUMBER":
            self.next()
            return A.Number(tok.line, tok.column, float(tok.value))
        if tok.kind == "OP" and tok.text == "(":
            self.next()
            inner = self.expression()
            self.expect("OP", ")")
            return inner
        if tok.kind != "NAME":
            found = "end of line" if tok.kind in ("NEWLINE", "EOF") else repr(tok.text)
            raise self.error(f"expected a value, found {found}",
                             code=codes.ARGUMENT_MISSING if tok.kind in ("NEWLINE", "EOF") else codes.SYNTAX)
        self.next()
        name = tok.text
        followed_by_paren = self.at("OP", "(")
        if name == "PI":
            return A.Number(tok.line, tok.column, 3.141592653589793)
        if len(name) == 1 and name in AXIS_LETTERS:
            return A.Number(tok.line, tok.column, float(AXIS_LETTERS.index(name)))
        if len(name) > 2 and name[1] == "_" and name[0] in AXIS_LETTERS and name[2:] in AXIS_VARIABLES:
            return A.AxisVariable(tok.line, tok.column, name[2:],
                                  A.Number(tok.line, tok.column, float(AXIS_LETTERS.index(name[0]))))
        suffixed = _suffixed(name)
        if suffixed is not None and not followed_by_paren:
            return A.AxisVariable(tok.line, tok.column, suffixed[0], A.Number(tok.line, tok.column, suffixed[1]))
        if name in AXIS_VARIABLES:
            if not followed_by_paren:
                raise self.error(f"{name} needs an axis: {name}(0) or {name}(X)", tok, codes.ARGUMENT_MISSING)
            args = self.arguments()
            if len(args) != 1:
                raise self.error(f"{name} takes one axis, got {len(args)}", tok, codes.BAD_ARGUMENT)
            return A.AxisVariable(tok.line, tok.column, name, args[0])
        if name in SYSTEM_VARIABLES:
            return A.SystemVariable(tok.line, tok.column, name)
        if name in FUNCTIONS:
            args = self.arguments() if followed_by_paren else []
            if len(args) != FUNCTIONS[name]:
                raise self.error(f"{name} takes {FUNCTIONS[name]} argument(s), got {len(args)}", tok,
                                 codes.ARGUMENT_MISSING if len(args) < FUNCTIONS[name] else codes.BAD_ARGUMENT)
            return A.Call(tok.line, tok.column, name, tuple(args))
        indices = []
        while self.at("OP", "("):
            args = self.arguments()
            if len(args) != 1:
                raise self.error(f"array {name} is indexed one dimension at a time: {name}(i)(j)", tok,
                                 codes.BAD_ARGUMENT)
            indices.append(args[0])
        return A.Name(tok.line, tok.column, name, tuple(indices))


def _reserved(name: str) -> bool:
    """Names a declaration may not take: keywords, standard variables and functions, axis letters
    and the X_APOS, VEL0 and FPOSX forms."""
    return (name in AXIS_VARIABLES or name in SYSTEM_VARIABLES or name in FUNCTIONS or name in KEYWORDS
            or (len(name) == 1 and name in AXIS_LETTERS) or _suffixed(name) is not None
            or (len(name) > 2 and name[1] == "_" and name[0] in AXIS_LETTERS and name[2:] in AXIS_VARIABLES))


def _suffixed(name: str) -> tuple[str, float] | None:
    """An axis-suffixed standard variable, as drivers write them: ``VEL0`` (axis 0), ``FPOSX`` (axis
    X): (variable, axis); None for any other name."""
    base, last = name[:-1], name[-1:]
    if name in AXIS_VARIABLES or base not in AXIS_VARIABLES or not last:
        return None
    if last.isdigit():
        return base, float(last)
    return (base, float(AXIS_LETTERS.index(last))) if last in AXIS_LETTERS else None


def A_token(stmt: A.Node) -> Token:
    return Token("NAME", type(stmt).__name__, stmt.line, stmt.column)


@dataclass(frozen=True)
class Statement:
    """One statement kind: the node it parses to, how it parses, where it may stand.

    Attributes
    ----------
    node : type
        Its syntax-tree node.
    parse : callable(parser, keyword token) -> node, or None for statements without a keyword
    in_block : bool
        It may stand inside BLOCK (it neither waits nor jumps).
    immediate : bool
        It may run as a terminal line (it neither waits nor loops).
    """

    node: type
    parse: "Callable[[_Parser, Token], A.Stmt] | None"
    in_block: bool
    immediate: bool


_DECLARE = Statement(A.Declare, _Parser.declaration_statement, True, True)
# Statement kinds by their keyword; command statements (PTP, ENABLE, ...) are one entry each of
# ``commands.COMMANDS`` and parse to A.Motion.
STATEMENTS: dict[str, Statement] = {
    "GLOBAL": _DECLARE, "LOCAL": _DECLARE, "REAL": _DECLARE, "INT": _DECLARE,
    "WHILE": Statement(A.While, _Parser.stmt_while, True, False),
    "LOOP": Statement(A.Loop, _Parser.stmt_loop, True, False),
    "BLOCK": Statement(A.Block, _Parser.stmt_block, False, True),
    "IF": Statement(A.If, _Parser.stmt_if, True, True),
    "TILL": Statement(A.Till, _Parser.stmt_till, False, False),
    "WAIT": Statement(A.Wait, _Parser.stmt_wait, False, False),
    "GOTO": Statement(A.Goto, _Parser.stmt_goto, False, True),
    "CALL": Statement(A.CallLabel, _Parser.stmt_call, False, False),
    "RET": Statement(A.Ret, _Parser.stmt_ret, False, False),
    "ON": Statement(A.On, _Parser.stmt_on, False, False),
    "START": Statement(A.Start, _Parser.stmt_start, True, True),
    "STOP": Statement(A.Stop, _Parser.stmt_stop, True, True),
    "CONNECT": Statement(A.Connect, _Parser.stmt_connect, True, True),
    "DEPENDS": Statement(A.Depends, _Parser.stmt_depends, True, True),
    "SET": Statement(A.SetVariable, _Parser.stmt_set, True, True),
    "DC": Statement(A.DataCollection, _Parser.stmt_dc, True, True),
    "STOPDC": Statement(A.StopDataCollection, _Parser.stmt_stopdc, True, True),
    "DISP": Statement(A.Disp, _Parser.stmt_disp, False, True),
}
# Node type → its statement kind, for the checks (BLOCK contents, terminal lines).
RULES: dict[type, Statement] = {entry.node: entry for entry in STATEMENTS.values()} | {
    A.Assign: Statement(A.Assign, None, True, True), A.Label: Statement(A.Label, None, False, True),
    A.Motion: Statement(A.Motion, _Parser.motion, True, True)}

KEYWORDS = (set(STATEMENTS) | set(COMMANDS) | BLOCK_ENDS
            | {"PI", "ALL", "RET"})


def parse(text: str, buffer: int | None = None, deadline: Deadline | None = None) -> A.Program:
    """Parse ACSPL+ program text; a pure step, bounded by ``hexaband.acspl.limits``.

    Parameters
    ----------
    deadline : Deadline, optional
        CPU time left for the whole compilation (default: a fresh ``COMPILE_SECONDS``); pass the
        same one on to the compiler.

    Raises
    ------
    CompileError
        With the buffer, line, column and code of the first problem; ``?1024`` for a text over the
        size limits, ``?1025`` when the time is spent.
    """
    check_size(text, buffer)
    deadline = deadline or Deadline(buffer=buffer)
    parser = _Parser(tokenize(text, buffer, deadline), buffer, deadline)
    return parser.program()


def parse_expression(text: str) -> A.Expr:
    """Parse one ACSPL+ expression (a terminal query ``?expr`` without its ``?``)."""
    parser = _Parser(tokenize(text, None), None)
    expr = parser.expression()
    check_depth(expr)
    if parser.tok.kind not in ("NEWLINE", "EOF"):
        raise parser.error(f"unexpected {parser.tok.text!r} after the expression")
    return expr
