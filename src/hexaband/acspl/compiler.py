"""ACSPL+ compiler: syntax tree → instructions whose expressions are compiled Python code.

Expressions and straight-line statements become Python source compiled once (a BLOCK of
assignments, SET, IF, WHILE and LOOP becomes one function; a BLOCK with commands runs its
instructions without a cycle break), so a running program never re-parses. Names resolve at compile
time: user variables must be declared (``?1064`` otherwise), standard variables index the
controller's arrays directly.
"""

from __future__ import annotations

import math
import re
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np

from ..control import codes as B
from ..sim import engine as E
from . import ast as A
from . import errors as codes
from .errors import CompileError, RuntimeFault

__all__ = ["Instr", "CompiledProgram", "compile_program", "Symbols", "compile_expression", "BITS"]

# Bit numbers by variable for `.#NAME` access.
BITS = B.BITS
_REAL_COLUMNS = {name: getattr(E, name) for name in
                 ("APOS", "RPOS", "FPOS", "FVEL", "PE", "VEL", "ACC", "DEC", "JERK", "KDEC", "SLLIMIT", "SRLIMIT",
                  "CERRV", "TARGRAD", "RVEL", "RACC")}
_INT_COLUMNS = {"MST": E.MST, "AST": E.MST, "FAULT": E.FAULT, "FMASK": E.FMASK, "MERR": E.MERR}
WRITABLE = {"VEL", "ACC", "DEC", "JERK", "KDEC", "SLLIMIT", "SRLIMIT", "CERRV", "TARGRAD", "FMASK"}
_FUNCTIONS = {"SIN": "math.sin", "COS": "math.cos", "TAN": "math.tan", "ASIN": "math.asin", "ACOS": "math.acos",
              "ATAN": "math.atan", "ATAN2": "math.atan2", "SQRT": "math.sqrt", "ABS": "abs", "POW": "math.pow",
              "EXP": "math.exp", "LOG": "math.log", "LOG10": "math.log10", "FLOOR": "math.floor",
              "CEIL": "math.ceil", "MIN": "min", "MAX": "max", "SIGN": "_sign", "ROUND": "round",
              "TRUNC": "math.trunc"}


@dataclass
class Symbols:
    """Declared variables: name → (kind REAL|INT, dims). Globals are shared by all buffers."""

    globals_: dict[str, tuple[str, tuple[int, ...]]]
    locals_: dict[str, tuple[str, tuple[int, ...]]] = field(default_factory=dict)


@dataclass
class Instr:
    """One instruction: kind, source position, and compiled callables or a jump target."""

    kind: str
    line: int
    column: int
    fn: Callable[..., Any] | None = None
    fn2: Callable[..., Any] | None = None
    target: int = -1
    data: Any = None


@dataclass
class CompiledProgram:
    instructions: list[Instr]
    labels: dict[str, int]
    autoroutines: list[tuple[Callable[..., Any], int, int]]   # condition, first instruction, line
    locals_: dict[str, tuple[str, tuple[int, ...]]]
    new_globals: dict[str, tuple[str, tuple[int, ...]]]
    text: str


def _sign(x: float) -> float:
    return float((x > 0) - (x < 0))


def _index(i: float, size: int) -> int:
    k = int(i)
    if k != i or not 0 <= k < size:
        raise IndexError(f"index {i} outside 0..{size - 1}")
    return k


def _axis(a: float) -> int:
    k = int(a)
    if k != a or not 0 <= k <= 7:
        raise IndexError(f"axis {a} outside 0..7")
    return k


_ARITHMETIC = {"+": 1, "-": 1, "*": 2, "/": 2}
_UNARY, _ATOM = 3, 4


def _time_ms(controller: Any) -> float:
    """TIME in ms, rounded to a µs so that sums of cycle times read as whole numbers of ms."""
    return round(controller.time * 1000.0, 3)


class _Gen:
    """Python source for expressions and statements of one program."""

    def __init__(self, symbols: Symbols, buffer: int | None):
        self.symbols = symbols
        self.buffer = buffer
        # Scalars held in Python locals while a BLOCK body runs: (scope, name) → identifier.
        self.cached: dict[tuple[str, str], str] = {}

    def error(self, node: A.Node, message: str, code: int) -> CompileError:
        return CompileError(code, message, self.buffer, node.line, node.column)

    def variable(self, node: A.Name) -> tuple[str, str, tuple[int, ...]]:
        if node.name in self.symbols.locals_:
            kind, dims = self.symbols.locals_[node.name]
            return "L", kind, dims
        if node.name in self.symbols.globals_:
            kind, dims = self.symbols.globals_[node.name]
            return "G", kind, dims
        raise self.error(node, f"variable {node.name} is not declared", codes.UNDEFINED_VARIABLE)

    def name_ref(self, node: A.Name) -> str:
        scope, kind, dims = self.variable(node)
        if len(node.indices) != len(dims):
            raise self.error(node, f"{node.name} has {len(dims)} dimension(s), indexed with {len(node.indices)}",
                             codes.BAD_ARGUMENT)
        if not dims and (scope, node.name) in self.cached:
            return self.cached[(scope, node.name)]
        ref = f"{scope}[{node.name!r}]"
        for idx, size in zip(node.indices, dims):
            ref += f"[_index({self.expr(idx)}, {size})]"
        return ref

    def axis(self, node: A.Expr) -> str:
        if isinstance(node, A.Number):
            k = int(node.value)
            if k != node.value or not 0 <= k <= 7:
                raise self.error(node, f"axis {node.value:g} outside 0..7", codes.BAD_ARGUMENT)
            return str(k)
        return f"_axis({self.expr(node)})"

    def axis_read(self, node: A.AxisVariable) -> str:
        a = self.axis(node.axis)
        if node.name in _REAL_COLUMNS:
            return f"float(AXR[{a}, {_REAL_COLUMNS[node.name]}])"
        if node.name in _INT_COLUMNS:
            return f"float(AXI[{a}, {_INT_COLUMNS[node.name]}])"
        return f"M.variable({node.name!r}, {a})"

    def expr(self, node: A.Expr) -> str:
        return self._expr(node)[0]

    def _expr(self, node: A.Expr) -> tuple[str, int]:
        """Python source of an expression and its precedence (_ATOM for calls, names and numbers).

        Arithmetic is written with the fewest parentheses (Python's + - * / and unary minus bind as
        ACSPL+'s do), so a long sum does not hit Python's limit on nested parentheses.
        """
        if isinstance(node, A.Number):
            return repr(float(node.value)), _ATOM
        if isinstance(node, A.Name):
            return self.name_ref(node), _ATOM
        if isinstance(node, A.AxisVariable):
            return self.axis_read(node), _ATOM
        if isinstance(node, A.SystemVariable):
            return "_time_ms(M)", _ATOM
        if isinstance(node, A.Bit):
            bit = self.bit_number(node)
            return f"float((int({self.expr(node.target)}) >> {bit}) & 1)", _ATOM
        if isinstance(node, A.Unary):
            inner, prec = self._expr(node.operand)
            if node.op in ("-", "+"):
                return f"{node.op}{inner if prec >= _UNARY else f'({inner})'}", _UNARY
            return {"^": f"float(not {inner})", "~": f"float(~int({inner}))"}[node.op], _ATOM
        if isinstance(node, A.Binary):
            if node.op in _ARITHMETIC:
                prec = _ARITHMETIC[node.op]
                left, lp = self._expr(node.left)
                right, rp = self._expr(node.right)
                left = left if lp >= prec else f"({left})"
                right = right if rp > prec else f"({right})"
                return f"{left} {node.op} {right}", prec
            left, right = self.expr(node.left), self.expr(node.right)
            if node.op in ("<", ">", "<=", ">="):
                return f"float({left} {node.op} {right})", _ATOM
            if node.op == "=":
                return f"float({left} == {right})", _ATOM
            if node.op == "<>":
                return f"float({left} != {right})", _ATOM
            py = {"&": "&", "|": "|", "~": "^"}[node.op]
            return f"float(int({left}) {py} int({right}))", _ATOM
        if isinstance(node, A.Call):
            args = ", ".join(self.expr(a) for a in node.args)
            return f"float({_FUNCTIONS[node.function]}({args}))", _ATOM
        raise self.error(node, f"unsupported expression {type(node).__name__}", codes.SYNTAX)

    def bit_number(self, node: A.Bit) -> int:
        base = node.target.name if isinstance(node.target, A.AxisVariable) else None
        table = BITS.get(base or "", None)
        if table is None:
            if base is None:
                # A user variable: only numbered bits make sense; none are named.
                raise self.error(node, f"bit #{node.bit} needs MST, AST, FAULT, FMASK or MFLAGS", codes.BAD_ARGUMENT)
            raise self.error(node, f"{base} has no bits", codes.BAD_ARGUMENT)
        if node.bit not in table:
            raise self.error(node, f"{base} has no bit #{node.bit}; known: {', '.join(sorted(table))}",
                             codes.BAD_ARGUMENT)
        return table[node.bit]

    def assign(self, stmt: A.Assign) -> str:
        target, value = stmt.target, self.expr(stmt.value)
        if isinstance(target, A.Name):
            scope, kind, _ = self.variable(target)
            cast = "int" if kind == "INT" else "float"
            return f"{self.name_ref(target)} = {cast}({value})"
        if isinstance(target, A.AxisVariable):
            if target.name not in WRITABLE:
                raise self.error(stmt, f"{target.name} cannot be assigned; use SET or motion commands",
                                 codes.READ_ONLY)
            return f"M.set_variable({target.name!r}, {self.axis(target.axis)}, {value})"
        if isinstance(target, A.Bit) and isinstance(target.target, A.AxisVariable):
            base = target.target.name
            bit = self.bit_number(target)
            a = self.axis(target.target.axis)
            if base == "MFLAGS":
                return f"M.set_defcon({a}, {value})"
            if base == "FMASK":
                return f"M.set_variable('FMASK', {a}, _setbit(AXI[{a}, {E.FMASK}], {bit}, {value}))"
            raise self.error(stmt, f"{base} bits are read-only", codes.READ_ONLY)
        raise self.error(stmt, "this cannot be assigned to", codes.READ_ONLY)

    def straight(self, statements: tuple[A.Stmt, ...], indent: str = "    ") -> list[str]:
        """Python lines for the contents of a BLOCK: assignments, SET, IF, WHILE and LOOP. Each line
        ends in a ``# @line:column`` comment naming its ACSPL+ statement (see ``positions``)."""
        out: list[str] = []
        for stmt in statements:
            at = f"  # @{stmt.line}:{stmt.column}"
            if isinstance(stmt, A.Assign):
                out.append(indent + self.assign(stmt) + at)
            elif isinstance(stmt, A.Declare):
                continue
            elif isinstance(stmt, A.If):
                for k, (cond, body, line) in enumerate(stmt.branches):
                    out.append(f"{indent}{'if' if k == 0 else 'elif'} {self.expr(cond)}:  # @{line}:"
                               f"{stmt.column if k == 0 else 0}")
                    out.extend(self.straight(body, indent + "    ") or [indent + "    pass"])
                if stmt.otherwise:
                    out.append(f"{indent}else:")
                    out.extend(self.straight(stmt.otherwise, indent + "    ") or [indent + "    pass"])
            elif isinstance(stmt, A.SetVariable):
                out.append(f"{indent}M.set_position({stmt.target.name!r}, {self.axis(stmt.target.axis)}, "
                           f"{self.expr(stmt.value)}){at}")
            elif isinstance(stmt, A.While):
                # A bounded loop: a WHILE that never ends inside a BLOCK would stall the controller cycle.
                out.append(f"{indent}for _ in _BLOCK_LOOP_LIMIT:")
                out.append(f"{indent}    if not ({self.expr(stmt.condition)}):{at}")
                out.append(f"{indent}        break")
                out.extend(self.straight(stmt.body, indent + "    "))
                out.append(f"{indent}else:")
                out.append(f"{indent}    _loop_too_long(){at}")
            elif isinstance(stmt, A.Loop):
                out.append(f"{indent}for _ in range(_loop_count({self.expr(stmt.count)})):{at}")
                out.extend(self.straight(stmt.body, indent + "    ") or [indent + "    pass"])
            else:
                raise self.error(stmt, f"{type(stmt).__name__.upper()} is not allowed inside BLOCK", codes.SYNTAX)
        return out


_POSITION = re.compile(r"# @(\d+):(\d+)$")


def positions(body_lines: list[str]) -> dict[int, tuple[int, int]]:
    """Line number in the generated function (its ``def`` is line 1) → ACSPL+ (line, column)."""
    out = {}
    for k, text in enumerate(body_lines):
        m = _POSITION.search(text)
        if m:
            out[k + 2] = (int(m.group(1)), int(m.group(2)))
    return out


def block_scalars(statements: tuple[A.Stmt, ...]) -> tuple[set[str], set[str]]:
    """Names of the variables a BLOCK body reads or writes, and of those it assigns as whole values."""
    used: set[str] = set()
    assigned: set[str] = set()

    def walk(node: Any) -> None:
        if isinstance(node, A.Name):
            used.add(node.name)
        if isinstance(node, A.Assign) and isinstance(node.target, A.Name) and not node.target.indices:
            assigned.add(node.target.name)
        if isinstance(node, (tuple, list)):
            for item in node:
                walk(item)
        elif isinstance(node, A.Node):
            for name in node.__dataclass_fields__:
                walk(getattr(node, name))

    walk(statements)
    return used, assigned


# Most turns a WHILE or LOOP inside a BLOCK may take in one cycle (as many as a cycle's instructions).
BLOCK_LOOP_LIMIT = 100_000


def _loop_too_long() -> None:
    raise RuntimeFault(codes.COMMAND_REFUSED, f"a WHILE inside BLOCK ran {BLOCK_LOOP_LIMIT} times in one cycle")


def _loop_count(count: float) -> int:
    n = int(count)
    if n > BLOCK_LOOP_LIMIT:
        raise RuntimeFault(codes.COMMAND_REFUSED, f"LOOP {n} inside BLOCK: more than {BLOCK_LOOP_LIMIT} turns in "
                           "one cycle")
    return n


def _setbit(word: float, bit: int, value: float) -> int:
    word = int(word)
    return word | (1 << bit) if value else word & ~(1 << bit)


_RUNTIME = {"math": math, "abs": abs, "min": min, "max": max, "round": round, "float": float, "int": int,
            "_sign": _sign, "_index": _index, "_axis": _axis, "_setbit": _setbit, "np": np,
            "_BLOCK_LOOP_LIMIT": range(BLOCK_LOOP_LIMIT), "_loop_too_long": _loop_too_long, "_time_ms": _time_ms,
            "_loop_count": _loop_count}


def _function(source: str, env: dict[str, Any], name: str = "f") -> Callable[..., Any]:
    namespace: dict[str, Any] = {}
    exec(compile(source, f"<acspl {name}>", "exec"), {**_RUNTIME, **env}, namespace)
    return namespace[name]


def compile_expression(node: A.Expr, symbols: Symbols, env: dict[str, Any], buffer: int | None = None):
    """A callable f(G, L) for one expression (used for CONNECT formulas and DC variables)."""
    with _too_complex(buffer, node):
        source = f"def f(G, L):\n    return {_Gen(symbols, buffer).expr(node)}\n"
        return _function(source, env)


@contextmanager
def _too_complex(buffer: int | None, node: A.Node) -> Iterator[None]:
    """Python's own limits (nesting depth of the generated code) as a compile error at the statement."""
    try:
        yield
    except (SyntaxError, RecursionError, MemoryError) as exc:
        raise CompileError(codes.SYNTAX, f"statement too complex to compile ({type(exc).__name__}: {exc})",
                           buffer, node.line, node.column) from None


class _Compiler:
    def __init__(self, program: A.Program, symbols: Symbols, env: dict[str, Any], buffer: int | None, text: str):
        self.program = program
        self.symbols = symbols
        self.env = env
        self.buffer = buffer
        self.gen = _Gen(symbols, buffer)
        self.code: list[Instr] = []
        self.labels: dict[str, int] = {}
        self.fixups: list[tuple[Instr, str, A.Node]] = []
        self.loops = 0
        self.new_globals: dict[str, tuple[str, tuple[int, ...]]] = {}
        self.declared: dict[str, int] = {}     # name → line of its declaration in this program
        self.text = text

    def emit(self, kind: str, node: A.Node, line: int | None = None, **kw: Any) -> Instr:
        ins = Instr(kind, line if line is not None else node.line, node.column, **kw)
        self.code.append(ins)
        return ins

    def fn(self, body_lines: list[str]) -> Callable[..., Any]:
        source = "def f(G, L):\n" + ("\n".join(body_lines) if body_lines else "    pass") + "\n"
        return _function(source, self.env)

    def block_body(self, block: A.Block) -> list[str]:
        """Python lines of a BLOCK: its scalar variables live in Python locals while it runs (a dict
        lookup per use would cost several times more), loaded first and stored back at the end."""
        g = self.gen
        used, assigned = block_scalars(block.body)
        scalars = {}
        for name in sorted(used):
            try:
                scope, _, dims = g.variable(A.Name(block.line, block.column, name))
            except CompileError:
                continue     # undeclared: reported with its position when the body is generated
            if not dims:
                scalars[(scope, name)] = f"_{scope}_{name}"
        prologue = [f"    {ident} = {scope}[{name!r}]" for (scope, name), ident in scalars.items()]
        epilogue = [f"    {scope}[{name!r}] = {ident}" for (scope, name), ident in scalars.items() if name in assigned]
        g.cached = scalars
        try:
            body = g.straight(block.body)
        finally:
            g.cached = {}
        return prologue + body + epilogue

    def expr_fn(self, node: A.Expr) -> Callable[..., Any]:
        return self.fn([f"    return {self.gen.expr(node)}"])

    def declare_all(self, statements: tuple[A.Stmt, ...]) -> None:
        """Declarations take effect at compile time, wherever they stand (the controller's rule).

        A name may be declared once per program. A GLOBAL that another buffer declared already must
        have the same type and dimensions; a LOCAL may hide a global of the same name.
        """
        for stmt in statements:
            if isinstance(stmt, A.Declare):
                table = self.symbols.globals_ if stmt.scope == "GLOBAL" else self.symbols.locals_
                for name, dims in stmt.names:
                    if name in self.declared:
                        raise CompileError(codes.DUPLICATE_NAME, f"{name} is declared twice in this program "
                                           f"(first at line {self.declared[name]})", self.buffer, stmt.line,
                                           stmt.column)
                    self.declared[name] = stmt.line
                    if stmt.scope == "GLOBAL" and name in table and table[name] != (stmt.kind, dims):
                        raise CompileError(codes.DUPLICATE_NAME, f"{name} is already declared as "
                                           f"{table[name][0]}{''.join(f'({d})' for d in table[name][1])}",
                                           self.buffer, stmt.line, stmt.column)
                    table[name] = (stmt.kind, dims)
                    if stmt.scope == "GLOBAL":
                        self.new_globals[name] = (stmt.kind, dims)
            for child in _children(stmt):
                self.declare_all(child)

    def compile(self) -> CompiledProgram:
        self.declare_all(self.program.statements)
        for on in self.program.autoroutines:
            self.declare_all(on.body)
        self.statements(self.program.statements)
        last = self.program.statements[-1] if self.program.statements else A.Ret(1, 1)
        self.emit("STOP", last)     # falling off the end ends the program
        autos = []
        for on in self.program.autoroutines:
            start = len(self.code)
            self.statements(on.body)
            self.emit("RET", on)
            with _too_complex(self.buffer, on):
                autos.append((self.expr_fn(on.condition), start, on.line))
        for ins, label, node in self.fixups:
            if label not in self.labels:
                raise CompileError(codes.UNKNOWN_LABEL, f"label {label} is not defined", self.buffer,
                                   node.line, node.column)
            ins.target = self.labels[label]
        return CompiledProgram(self.code, self.labels, autos, dict(self.symbols.locals_), self.new_globals, self.text)

    def statements(self, statements: tuple[A.Stmt, ...]) -> None:
        for stmt in statements:
            with _too_complex(self.buffer, stmt):
                self.statement(stmt)

    def statement(self, s: A.Stmt) -> None:
        g = self.gen
        if isinstance(s, A.Declare):
            return
        if isinstance(s, A.Assign):
            self.emit("EXEC", s, fn=self.fn(["    " + g.assign(s)]))
        elif isinstance(s, A.SetVariable):
            self.emit("EXEC", s, fn=self.fn(g.straight((s,))))
        elif isinstance(s, A.Block):
            self.emit("BLOCK", s)
            if _straight_only(s.body):
                body = self.block_body(s)
                self.emit("EXEC", s, fn=self.fn(body), data=positions(body))
            else:
                # Commands inside: their instructions, run without a cycle break until ENDBLOCK.
                self.statements(s.body)
            self.emit("ENDBLOCK", s, line=s.end_line)
        elif isinstance(s, A.While):
            top = len(self.code)
            test = self.emit("JUMPF", s, fn=self.expr_fn(s.condition))
            self.statements(s.body)
            self.emit("JUMP", s, line=s.end_line, target=top)
            test.target = len(self.code)
        elif isinstance(s, A.Loop):
            counter = f"__LOOP{self.loops}"
            self.loops += 1
            self.symbols.locals_[counter] = ("INT", ())
            self.emit("EXEC", s, fn=self.fn([f"    L[{counter!r}] = int({g.expr(s.count)})"]))
            top = len(self.code)
            test = self.emit("JUMPF", s, fn=self.fn([f"    return L[{counter!r}] > 0"]))
            self.statements(s.body)
            self.emit("EXEC", s, line=s.end_line, fn=self.fn([f"    L[{counter!r}] -= 1"]))
            self.emit("JUMP", s, line=s.end_line, target=top)
            test.target = len(self.code)
        elif isinstance(s, A.If):
            exits = []
            for cond, body, line in s.branches:
                test = self.emit("JUMPF", s, line=line, fn=self.expr_fn(cond))
                self.statements(body)
                exits.append(self.emit("JUMP", s, line=s.end_line))
                test.target = len(self.code)
            self.statements(s.otherwise)
            end = len(self.code)
            self.emit("NOP", s, line=s.end_line)
            for ins in exits:
                ins.target = end
        elif isinstance(s, A.Till):
            self.emit("TILL", s, fn=self.expr_fn(s.condition),
                      fn2=self.expr_fn(s.timeout) if s.timeout is not None else None)
        elif isinstance(s, A.Wait):
            self.emit("WAIT", s, fn=self.expr_fn(s.milliseconds))
        elif isinstance(s, A.Label):
            if s.name in self.labels:
                raise CompileError(codes.DUPLICATE_NAME, f"label {s.name} is defined twice", self.buffer,
                                   s.line, s.column)
            self.labels[s.name] = len(self.code)
            self.emit("NOP", s)
        elif isinstance(s, A.Goto):
            self.fixups.append((self.emit("JUMP", s), s.label, s))
        elif isinstance(s, A.CallLabel):
            self.fixups.append((self.emit("CALL", s), s.label, s))
        elif isinstance(s, A.Ret):
            self.emit("RET", s)
        elif isinstance(s, A.Start):
            self.emit("START", s, fn=self.expr_fn(s.buffer), data=s.label)
        elif isinstance(s, A.Stop):
            if s.buffer is None:
                self.emit("STOP", s)
            else:
                self.emit("STOPBUFFER", s, fn=self.expr_fn(s.buffer))
        elif isinstance(s, A.Connect):
            formula = compile_expression(s.formula, self.symbols, self.env, self.buffer)
            self.emit("CONNECT", s, fn=self.expr_fn(s.axis), fn2=formula)
        elif isinstance(s, A.Depends):
            self.emit("DEPENDS", s, fn=self.expr_fn(s.axis), data=[self.expr_fn(a) for a in s.axes])
        elif isinstance(s, A.Motion):
            self.emit("MOTION", s, data=(s.command, s.switches, [self.expr_fn(a) for a in s.axes],
                                         [self.expr_fn(a) for a in s.args]))
        elif isinstance(s, A.DataCollection):
            if s.array not in self.symbols.globals_ and s.array not in self.symbols.locals_:
                raise CompileError(codes.UNDEFINED_VARIABLE, f"array {s.array} is not declared", self.buffer,
                                   s.line, s.column)
            where = "G" if s.array in self.symbols.globals_ else "L"
            kind, dims = (self.symbols.globals_ if where == "G" else self.symbols.locals_)[s.array]
            if len(dims) != 2 or dims[0] < len(s.variables):
                raise CompileError(codes.BAD_ARGUMENT, f"DC needs a 2-D array with a row per variable; {s.array} "
                                   f"is {dims}", self.buffer, s.line, s.column)
            self.emit("DC", s, fn=self.expr_fn(s.samples), fn2=self.expr_fn(s.period),
                      data=(where, s.array, [compile_expression(v, self.symbols, self.env, self.buffer)
                                             for v in s.variables]))
        elif isinstance(s, A.StopDataCollection):
            self.emit("STOPDC", s)
        else:
            raise CompileError(codes.SYNTAX, f"unsupported statement {type(s).__name__}", self.buffer, s.line, s.column)


def _straight_only(statements: tuple[A.Stmt, ...]) -> bool:
    """True when a BLOCK holds only what ``_Gen.straight`` turns into one Python function."""
    return all(isinstance(s, (A.Assign, A.Declare, A.If, A.SetVariable, A.While, A.Loop))
               and all(_straight_only(body) for body in _children(s)) for s in statements)


def _children(stmt: A.Stmt) -> list[tuple[A.Stmt, ...]]:
    if isinstance(stmt, (A.While, A.Loop, A.Block, A.On)):
        return [stmt.body]
    if isinstance(stmt, A.If):
        return [b for _, b, _ in stmt.branches] + [stmt.otherwise]
    return []


def compile_program(program: A.Program, symbols: Symbols, env: dict[str, Any], buffer: int | None = None,
                    text: str = "") -> CompiledProgram:
    """Compile a parsed program against the declared symbols; env gives M, AXR, AXI to the code."""
    return _Compiler(program, symbols, env, buffer, text).compile()
