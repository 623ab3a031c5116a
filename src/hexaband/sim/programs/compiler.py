"""ACSPL+ compiled onto the twin's memory: syntax tree → instructions whose code is Python compiled once.

A program becomes a list of instructions (one per statement, jumps for the control flow) that the
program buffers step through, a line per cycle. Expressions and straight-line statements are Python
source compiled once: a BLOCK of assignments, SET, IF, WHILE and LOOP is one function, a CONNECT
formula another, so a running program never re-parses and its hot path has no per-statement
dispatch. A BLOCK that the native code can do also gets a native function (:mod:`.native`), which
replaces the Python one once it is built. Names resolve at compile time: user variables must be
declared (``?1064`` otherwise) and each scalar reads and writes its slot (:mod:`.variables`);
standard variables come from :class:`~hexaband.sim.programs.memory.TwinMemory`.

Compiling is a pure step: it reads the declared globals (a copy) and the memory's table, writes
nothing the controller uses (it may reserve slots for the names it compiles, which no value holds
until they are declared), and is bounded by the language's limits (``hexaband.acspl.limits``), so
it may run outside the twin's lock.

Every instruction and BLOCK function charges the buffer's **instruction budget** of the cycle
(``CYCLE_BUDGET`` operations, one per node of the syntax tree executed; a loop charges its body's
cost per turn, a LOOP all its turns at entry). A buffer that runs out stops with ``?3045``.
"""

from __future__ import annotations

import math
import re
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np

from ...acspl import ast as A
from ...acspl import errors as codes
from ...acspl.errors import CompileError, RuntimeFault
from ...acspl.limits import Deadline
from .blocks import BodyWriter
from .costs import body_cost, own_cost
from .memory import TwinMemory
from .native import NativeBlock, Unsupported, native_source
from .variables import Slots

__all__ = ["Instr", "CompiledProgram", "compile_program", "Symbols", "compile_expression", "compile_formula",
           "CYCLE_BUDGET", "positions"]

CYCLE_BUDGET = 50_000       # operations per buffer per controller cycle: at most ≈ 0.5–3 ms of CPU


@dataclass
class Symbols:
    """Declared variables: name → (kind REAL|INT, dims), and the slot tables that place their scalars
    (:mod:`.variables`). Globals are shared by all buffers; each program has its own locals."""

    globals_: dict[str, tuple[str, tuple[int, ...]]]
    locals_: dict[str, tuple[str, tuple[int, ...]]] = field(default_factory=dict)
    global_slots: Slots = field(default_factory=Slots)
    local_slots: Slots = field(default_factory=Slots)


@dataclass
class Instr:
    """One instruction: kind, source position, its cost in budget operations, and compiled callables
    or a jump target."""

    kind: str
    line: int
    column: int
    fn: Callable[..., Any] | None = None
    fn2: Callable[..., Any] | None = None
    target: int = -1
    data: Any = None
    cost: int = 1
    native: NativeBlock | None = None     # a BLOCK's native function beside its Python one ``fn``


@dataclass
class CompiledProgram:
    instructions: list[Instr]
    labels: dict[str, int]
    autoroutines: list[tuple[Callable[..., Any], int, int]]   # condition, first instruction, line
    locals_: dict[str, tuple[str, tuple[int, ...]]]
    new_globals: dict[str, tuple[str, tuple[int, ...]]]
    text: str
    local_slots: Slots = field(default_factory=Slots)


# ----- run-time helpers the generated code calls ------------------------------------------------------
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


def _setbit(word: float, bit: int, value: float) -> int:
    word = int(word)
    return word | (1 << bit) if value else word & ~(1 << bit)


def _over_budget() -> None:
    raise RuntimeFault(codes.CYCLE_BUDGET, f"more than {CYCLE_BUDGET} operations in one controller cycle; a BLOCK "
                       "or a loop inside it runs too long")


# ACSPL+ function → (Python callable name, result type). Types: "f" float, "i" int, "b" bool, "?" unknown.
_FUNCTIONS = {"SIN": ("_sin", "f"), "COS": ("_cos", "f"), "TAN": ("_tan", "f"), "ASIN": ("_asin", "f"),
              "ACOS": ("_acos", "f"), "ATAN": ("_atan", "f"), "ATAN2": ("_atan2", "f"), "SQRT": ("_sqrt", "f"),
              "POW": ("_pow", "f"), "EXP": ("_exp", "f"), "LOG": ("_log", "f"), "LOG10": ("_log10", "f"),
              "SIGN": ("_sign", "f"), "FLOOR": ("_floor", "?"), "CEIL": ("_ceil", "?"), "ROUND": ("round", "?"),
              "TRUNC": ("_trunc", "?"), "ABS": ("abs", "="), "MIN": ("min", "="), "MAX": ("max", "=")}
_RUNTIME = {"_sin": math.sin, "_cos": math.cos, "_tan": math.tan, "_asin": math.asin, "_acos": math.acos,
            "_atan": math.atan, "_atan2": math.atan2, "_sqrt": math.sqrt, "_pow": math.pow, "_exp": math.exp,
            "_log": math.log, "_log10": math.log10, "_floor": math.floor, "_ceil": math.ceil, "_trunc": math.trunc,
            "_sign": _sign, "_index": _index, "_axis": _axis, "_setbit": _setbit,
            "_over_budget": _over_budget, "np": np}

_ARITHMETIC = {"+": 1, "-": 1, "*": 2, "/": 2}
_SMALL_INT = 2 ** 31        # whole numbers up to this are written as Python ints
_UNARY, _ATOM = 3, 4


def _sum_type(a: str, b: str) -> str:
    """Type of a + b, a - b, a * b."""
    if "f" in (a, b):
        return "f"
    return "i" if a in "ib" and b in "ib" else "?"


class _Gen(BodyWriter):
    """Python source for expressions and straight-line statements of one program; a BLOCK body's
    lines (``body``) end, where they may raise, in a ``# @line:column`` comment naming their ACSPL+
    statement (see ``positions``)."""

    def __init__(self, symbols: Symbols, memory: TwinMemory, buffer: int | None):
        super().__init__()
        self.symbols = symbols
        self.memory = memory
        self.buffer = buffer
        # Variables held in Python locals while a BLOCK body runs: (scope, name) → identifier.
        self.cached: dict[tuple[str, str], str] = {}
        # Standard variables read once at the start of a BLOCK that writes none: source → identifier.
        self.hoisted: dict[str, str] = {}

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

    def home(self, scope: str, name: str, prefix: str = "") -> str:
        """Source of where a variable lives: its slot (``G.r[3]``, ``L.i[0]``) or its array
        (``G.a['X']``); ``prefix`` replaces ``G.``/``L.`` by a name bound to ``G.r`` etc. (``_Gr``)."""
        kind, dims = (self.symbols.locals_ if scope == "L" else self.symbols.globals_)[name]
        part = "a" if dims else ("r" if kind == "REAL" else "i")
        where = f"{prefix}{scope}{part}" if prefix else f"{scope}.{part}"
        if dims:
            return f"{where}[{name!r}]"
        slots = self.symbols.local_slots if scope == "L" else self.symbols.global_slots
        return f"{where}[{slots.slot(name, kind)}]"

    def bind(self, node: Any, indent: str) -> tuple[dict[tuple[str, str], str], dict[tuple[str, str], str], list[str]]:
        """Python locals for the declared variables under ``node``: (scope, name) → local name, →
        where it lives (on ``_Gr`` etc.), and the lines that bind ``_Gr = G.r`` etc. once."""
        cached = {}
        for name in sorted({n.name for n in A.nodes(node) if isinstance(n, A.Name)}):
            try:
                scope, _, _ = self.variable(A.Name(0, 0, name))
            except CompileError:
                continue     # undeclared: reported with its position when the code is generated
            cached[(scope, name)] = f"_{scope}_{name}"
        homes = {key: self.home(*key, prefix="_") for key in cached}
        binds = [f"{indent}_{scope}{part} = {scope}.{part}" for scope in "GL" for part in "ria"
                 if any(home.startswith(f"_{scope}{part}[") for home in homes.values())]
        return cached, homes, binds

    def name_ref(self, node: A.Name) -> tuple[str, str]:
        """Source of a variable or element reference and its type."""
        scope, kind, dims = self.variable(node)
        if len(node.indices) != len(dims):
            raise self.error(node, f"{node.name} has {len(dims)} dimension(s), indexed with {len(node.indices)}",
                             codes.BAD_ARGUMENT)
        ref = self.cached.get((scope, node.name)) or self.home(scope, node.name)
        for idx, size in zip(node.indices, dims):
            ref += f"[_index({self.expr(idx)}, {size})]"
        return ref, ("f" if kind == "REAL" else "i")

    def axis(self, node: A.Expr) -> str:
        if isinstance(node, A.Number):
            k = int(node.value)
            if k != node.value or not 0 <= k <= 7:
                raise self.error(node, f"axis {node.value:g} outside 0..7", codes.BAD_ARGUMENT)
            return str(k)
        return f"_axis({self.expr(node)})"

    def expr(self, node: A.Expr) -> str:
        return self.typed(node)[0]

    def typed(self, node: A.Expr) -> tuple[str, str]:
        source, _, kind = self._expr(node)
        return source, kind

    def _expr(self, node: A.Expr) -> tuple[str, int, str]:
        """Python source of an expression, its precedence (_ATOM for calls, names and numbers) and its
        type ("f", "i", "b" or "?"), so that casts are written only where a value may not be a float.

        Arithmetic is written with the fewest parentheses (Python's + - * / and unary minus bind as
        ACSPL+'s do), so a long sum does not hit Python's limit on nested parentheses. Comparisons
        give Python bools, and ``&``, ``|``, ``~`` of two bools stay bools: both sides are always
        evaluated, as the controller does.
        """
        if isinstance(node, A.Number):
            if node.value.is_integer() and abs(node.value) <= _SMALL_INT:
                return repr(int(node.value)), _ATOM, "i"     # integer arithmetic stays exact and quick
            return repr(float(node.value)), _ATOM, "f"
        if isinstance(node, A.Name):
            ref, kind = self.name_ref(node)
            return ref, _ATOM, kind
        if isinstance(node, A.AxisVariable):
            source, kind = self.memory.read(node.name, self.axis(node.axis))
            return self.hoisted.get(source, source), _ATOM, kind
        if isinstance(node, A.SystemVariable):
            return self.memory.time(), _ATOM, "f"
        if isinstance(node, A.Bit):
            return f"((int({self.expr(node.target)}) >> {self.bit_number(node)}) & 1)", _ATOM, "i"
        if isinstance(node, A.Unary):
            inner, prec, kind = self._expr(node.operand)
            if node.op in ("-", "+"):
                return f"{node.op}{inner if prec >= _UNARY else f'({inner})'}", _UNARY, ("i" if kind == "b" else kind)
            if node.op == "^":
                return f"(not {inner})", _ATOM, "b"
            return f"(~int({inner}))", _ATOM, "i"
        if isinstance(node, A.Binary):
            return self._binary(node)
        if isinstance(node, A.Call):
            args = [self.typed(a) for a in node.args]
            name, kind = _FUNCTIONS[node.function]
            source = f"{name}({', '.join(s for s, _ in args)})"
            if kind == "=":      # ABS, MIN, MAX: the type of their arguments
                kind = "f" if all(k == "f" for _, k in args) else "?"
            return (source if kind == "f" else f"float({source})"), _ATOM, "f"
        raise self.error(node, f"unsupported expression {type(node).__name__}", codes.SYNTAX)

    def _binary(self, node: A.Binary) -> tuple[str, int, str]:
        if node.op in _ARITHMETIC:
            prec = _ARITHMETIC[node.op]
            left, lp, lk = self._expr(node.left)
            right, rp, rk = self._expr(node.right)
            left = left if lp >= prec else f"({left})"
            right = right if rp > prec else f"({right})"
            return f"{left} {node.op} {right}", prec, ("f" if node.op == "/" else _sum_type(lk, rk))
        (left, lk), (right, rk) = self.typed(node.left), self.typed(node.right)
        if node.op in ("<", ">", "<=", ">="):
            return f"({left} {node.op} {right})", _ATOM, "b"
        if node.op in ("=", "<>"):
            return f"({left} {'==' if node.op == '=' else '!='} {right})", _ATOM, "b"
        py = {"&": "&", "|": "|", "~": "^"}[node.op]
        if lk == rk == "b":
            return f"({left} {py} {right})", _ATOM, "b"
        return f"(int({left}) {py} int({right}))", _ATOM, "i"

    def bit_number(self, node: A.Bit) -> int:
        if node.bit.isdigit():          # a numbered bit: MFLAGS(0).30, FLAGS.3
            if int(node.bit) > 63:
                raise self.error(node, f"bit {node.bit}: bits are 0..63", codes.BAD_ARGUMENT)
            return int(node.bit)
        base = node.target.name if isinstance(node.target, A.AxisVariable) else None
        table = self.memory.bits(base) if base else None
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
        target = stmt.target
        value, kind = self.typed(stmt.value)
        if isinstance(target, A.Name):
            ref, want = self.name_ref(target)
            if kind != want:
                value = f"{'int' if want == 'i' else 'float'}({value})"
            return f"{ref} = {value}"
        if isinstance(target, A.AxisVariable):
            if not self.memory.writable(target.name):
                raise self.error(stmt, f"{target.name} cannot be assigned; use SET or motion commands",
                                 codes.READ_ONLY)
            return self.memory.write(target.name, self.axis(target.axis), value)
        if isinstance(target, A.Bit) and isinstance(target.target, A.AxisVariable):
            base = target.target.name
            source = self.memory.write_bit(base, self.axis(target.target.axis), self.bit_number(target), value)
            if source is None:
                raise self.error(stmt, f"{base} bits are read-only", codes.READ_ONLY)
            return source
        if isinstance(target, A.Bit) and isinstance(target.target, A.Name):     # FLAGS.3 = 1
            ref, want = self.name_ref(target.target)
            bit = self.bit_number(target)
            return f"{ref} = {'' if want == 'i' else 'float'}(_setbit({ref}, {bit}, {value}))"
        raise self.error(stmt, "this cannot be assigned to", codes.READ_ONLY)

    # ----- a BLOCK body (``BodyWriter.body``): its LOOP counts and other statements -------------------
    def condition(self, node: A.Expr) -> str:
        return self.expr(node)

    def count(self, node: A.Expr) -> str:
        return f"int({self.expr(node)})"

    def other(self, stmt: A.Stmt) -> str:
        if isinstance(stmt, A.SetVariable):
            return self.memory.set_position(stmt.target.name, self.axis(stmt.target.axis), self.expr(stmt.value))
        raise self.error(stmt, f"{type(stmt).__name__.upper()} is not allowed inside BLOCK", codes.SYNTAX)


_POSITION = re.compile(r"# @(\d+):(\d+)$")


def positions(body_lines: list[str]) -> dict[int, tuple[int, int]]:
    """Line number in the generated function (its ``def`` is line 1) → ACSPL+ (line, column)."""
    out = {}
    for k, text in enumerate(body_lines):
        m = _POSITION.search(text)
        if m:
            out[k + 2] = (int(m.group(1)), int(m.group(2)))
    return out


def _function(source: str, env: dict[str, Any], name: str = "f") -> Callable[..., Any]:
    namespace: dict[str, Any] = {}
    exec(compile(source, f"<acspl {name}>", "exec"), {**_RUNTIME, **env}, namespace)
    return namespace[name]


def compile_expression(node: A.Expr, symbols: Symbols, memory: TwinMemory, buffer: int | None = None):
    """A callable f(G, L) for one expression (used for CONNECT formulas, DC variables and queries)."""
    with _too_complex(buffer, node):
        source = f"def f(G, L):\n    return {_Gen(symbols, memory, buffer).expr(node)}\n"
        return _function(source, memory.env)


def compile_formula(node: A.Expr, symbols: Symbols, memory: TwinMemory, buffer: int | None = None):
    """A CONNECT formula: ``make(G, L)`` gives the callable ``formula(apos)`` that the controller calls
    every cycle (the variables bound once, no wrapper between the controller and the expression)."""
    with _too_complex(buffer, node):
        gen = _Gen(symbols, memory, buffer)
        # Each variable read once per call (a formula often squares its terms), through G.r bound once.
        gen.cached, homes, binds = gen.bind(node, "        ")
        loads = [f"        {ident} = {homes[key]}" for key, ident in gen.cached.items()]
        body = "\n".join(binds + loads + [f"        return {gen.expr(node)}"])
        return _function(f"def make(G, L):\n    def formula(apos):\n{body}\n    return formula\n", memory.env, "make")


@contextmanager
def _too_complex(buffer: int | None, node: A.Node) -> Iterator[None]:
    """Python's own limits (nesting depth of the generated code) as a compile error at the statement."""
    try:
        yield
    except (SyntaxError, RecursionError, MemoryError) as exc:
        raise CompileError(codes.EXPRESSION_TOO_DEEP, f"statement too complex to compile ({type(exc).__name__}: {exc})",
                           buffer, node.line, node.column) from None


def _assigned_before_use(statements: tuple[A.Stmt, ...]) -> set[str]:
    """Scalars that a body's top level assigns before anything reads them (they need no load)."""
    fresh: set[str] = set()
    seen: set[str] = set()
    for stmt in statements:
        reads = {n.name for n in A.nodes(stmt.value if isinstance(stmt, A.Assign) else stmt) if isinstance(n, A.Name)}
        seen |= reads
        if isinstance(stmt, A.Assign) and isinstance(stmt.target, A.Name) and not stmt.target.indices:
            if stmt.target.name not in seen:
                fresh.add(stmt.target.name)
            seen.add(stmt.target.name)
        elif isinstance(stmt, A.Assign):
            seen |= {n.name for n in A.nodes(stmt.target) if isinstance(n, A.Name)}
    return fresh


def _writes_memory(statements: tuple[A.Stmt, ...]) -> bool:
    """True if a body writes a standard variable (an assignment to one, or SET)."""
    return any(isinstance(s, A.SetVariable) or (isinstance(s, A.Assign) and not isinstance(s.target, A.Name))
               for s in A.statements(statements))


def _straight_only(statements: tuple[A.Stmt, ...]) -> bool:
    """True when a BLOCK holds only what ``_Gen.body`` turns into one Python function."""
    return all(isinstance(s, (A.Assign, A.Declare, A.If, A.SetVariable, A.While, A.Loop))
               and all(_straight_only(body) for body in A.bodies(s)) for s in statements)


class _Compiler:
    def __init__(self, program: A.Program, symbols: Symbols, memory: TwinMemory, buffer: int | None, text: str,
                 deadline: Deadline):
        self.program = program
        self.symbols = symbols
        self.memory = memory
        self.buffer = buffer
        self.deadline = deadline
        self.gen = _Gen(symbols, memory, buffer)
        self.gen.deadline = deadline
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
        return _function(source, self.memory.env)

    def block_body(self, block: A.Block) -> list[str]:
        """Python lines of a BLOCK as one function.

        Its variables live in Python locals while it runs (a dict lookup per use would cost several
        times more): a scalar is loaded first unless the body assigns it before any use, those it
        assigns are stored back at the end, arrays are bound once. A BLOCK that writes no standard
        variable reads each constant-axis one once, first. The budget is a local count too.
        """
        g = self.gen
        body = block.body
        assigned = {s.target.name for s in A.statements(body)
                    if isinstance(s, A.Assign) and isinstance(s.target, A.Name) and not s.target.indices}
        assigned |= {s.target.target.name for s in A.statements(body)        # FLAGS.3 = 1
                     if isinstance(s, A.Assign) and isinstance(s.target, A.Bit) and isinstance(s.target.target, A.Name)
                     and not s.target.target.indices}
        cached, homes, binds = g.bind(body, "    ")
        at = f"  # @{block.line}:{block.column}"
        prologue = [f"    _b = _B[0] - {body_cost(body) + 1}", f"    if _b < 0: _over_budget(){at}"] + binds
        fresh = _assigned_before_use(body)
        prologue += [f"    {ident} = {homes[key]}" for key, ident in cached.items() if key[1] not in fresh]
        epilogue = [f"    {homes[key]} = {ident}" for key, ident in cached.items() if key[1] in assigned]
        if not _writes_memory(body):
            reads = sorted({self.memory.read(n.name, g.axis(n.axis))[0] for n in A.nodes(body)
                            if isinstance(n, A.AxisVariable) and isinstance(n.axis, A.Number)})
            g.hoisted = {source: f"_r{k}" for k, source in enumerate(reads)}
            prologue += [f"    {ident} = {source}{at}" for source, ident in g.hoisted.items()]
        g.cached = cached
        try:
            lines = g.body(body)
        finally:
            g.cached, g.hoisted = {}, {}
        return prologue + lines + epilogue + ["    _B[0] = _b"]

    def expr_fn(self, node: A.Expr) -> Callable[..., Any]:
        return self.fn([f"    return {self.gen.expr(node)}"])

    def declare_all(self, statements: tuple[A.Stmt, ...]) -> None:
        """Declarations take effect at compile time, wherever they stand (the controller's rule).

        A name may be declared once per program. A GLOBAL that another buffer declared already must
        have the same type and dimensions; a LOCAL may hide a global of the same name.
        """
        for stmt in A.statements(statements):
            if not isinstance(stmt, A.Declare):
                continue
            table = self.symbols.globals_ if stmt.scope == "GLOBAL" else self.symbols.locals_
            for name, dims in stmt.names:
                if name in self.declared:
                    raise CompileError(codes.DUPLICATE_NAME, f"{name} is declared twice in this program "
                                       f"(first at line {self.declared[name]})", self.buffer, stmt.line, stmt.column)
                self.declared[name] = stmt.line
                if stmt.scope == "GLOBAL" and name in table and table[name] != (stmt.kind, dims):
                    raise CompileError(codes.DUPLICATE_NAME, f"{name} is already declared as "
                                       f"{table[name][0]}{''.join(f'({d})' for d in table[name][1])}",
                                       self.buffer, stmt.line, stmt.column)
                table[name] = (stmt.kind, dims)
                if stmt.scope == "GLOBAL":
                    self.new_globals[name] = (stmt.kind, dims)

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
        return CompiledProgram(self.code, self.labels, autos, dict(self.symbols.locals_), self.new_globals, self.text,
                               self.symbols.local_slots)

    def statements(self, statements: tuple[A.Stmt, ...]) -> None:
        for stmt in statements:
            self.deadline.check(stmt.line, stmt.column)
            with _too_complex(self.buffer, stmt):
                first = len(self.code)
                _LOWER[type(stmt)](self, stmt)
                if len(self.code) > first:
                    self.code[first].cost = own_cost(stmt)

    # ----- one lowering per statement kind (the table _LOWER below) --------------------------------
    def declare(self, s: A.Declare) -> None:
        """Declarations took effect in declare_all."""

    def assign(self, s: A.Assign) -> None:
        self.emit("EXEC", s, fn=self.fn(["    " + self.gen.assign(s)]))

    def set_variable(self, s: A.SetVariable) -> None:
        self.emit("EXEC", s, fn=self.fn(self.gen.body((s,))))

    def block(self, s: A.Block) -> None:
        self.emit("BLOCK", s)
        if _straight_only(s.body):
            body = self.block_body(s)
            ins = self.emit("EXEC", s, fn=self.fn(body), data=positions(body), cost=0)
            try:
                native = NativeBlock(ins, native_source(s, self.gen), ins.fn, self.memory)
            except Unsupported:   # a statement numba's form lacks: the Python function alone runs it
                native = None
            ins.native = native
        else:
            # Commands inside: their instructions, run without a cycle break until ENDBLOCK.
            self.statements(s.body)
        self.emit("ENDBLOCK", s, line=s.end_line)

    def while_(self, s: A.While) -> None:
        top = len(self.code)
        test = self.emit("JUMPF", s, fn=self.expr_fn(s.condition))
        self.statements(s.body)
        self.emit("JUMP", s, line=s.end_line, target=top)
        test.target = len(self.code)

    def loop(self, s: A.Loop) -> None:
        counter = f"__LOOP{self.loops}"
        self.loops += 1
        self.symbols.locals_[counter] = ("INT", ())
        home = self.gen.home("L", counter)
        self.emit("EXEC", s, fn=self.fn([f"    {home} = int({self.gen.expr(s.count)})"]))
        top = len(self.code)
        test = self.emit("JUMPF", s, fn=self.fn([f"    return {home} > 0"]))
        self.statements(s.body)
        self.emit("EXEC", s, line=s.end_line, fn=self.fn([f"    {home} -= 1"]))
        self.emit("JUMP", s, line=s.end_line, target=top)
        test.target = len(self.code)

    def if_(self, s: A.If) -> None:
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

    def till(self, s: A.Till) -> None:
        self.emit("TILL", s, fn=self.expr_fn(s.condition),
                  fn2=self.expr_fn(s.timeout) if s.timeout is not None else None)

    def wait(self, s: A.Wait) -> None:
        self.emit("WAIT", s, fn=self.expr_fn(s.milliseconds))

    def label(self, s: A.Label) -> None:
        if s.name in self.labels:
            raise CompileError(codes.DUPLICATE_NAME, f"label {s.name} is defined twice", self.buffer, s.line, s.column)
        self.labels[s.name] = len(self.code)
        self.emit("NOP", s)

    def goto(self, s: A.Goto) -> None:
        self.fixups.append((self.emit("JUMP", s), s.label, s))

    def call(self, s: A.CallLabel) -> None:
        self.fixups.append((self.emit("CALL", s), s.label, s))

    def ret(self, s: A.Ret) -> None:
        self.emit("RET", s)

    def start(self, s: A.Start) -> None:
        self.emit("START", s, fn=self.expr_fn(s.buffer), data=s.label)

    def stop(self, s: A.Stop) -> None:
        if s.buffer is None:
            self.emit("STOP", s)
        else:
            self.emit("STOPBUFFER", s, fn=self.expr_fn(s.buffer))

    def connect(self, s: A.Connect) -> None:
        formula = compile_formula(s.formula, self.symbols, self.memory, self.buffer)
        self.emit("CONNECT", s, fn=self.expr_fn(s.axis), fn2=formula)

    def depends(self, s: A.Depends) -> None:
        self.emit("DEPENDS", s, fn=self.expr_fn(s.axis), data=[self.expr_fn(a) for a in s.axes])

    def motion(self, s: A.Motion) -> None:
        self.emit("MOTION", s, data=(s.command, s.switches, [self.expr_fn(a) for a in s.axes],
                                     [self.expr_fn(a) for a in s.args]))

    def data_collection(self, s: A.DataCollection) -> None:
        if s.array not in self.symbols.globals_ and s.array not in self.symbols.locals_:
            raise CompileError(codes.UNDEFINED_VARIABLE, f"array {s.array} is not declared", self.buffer,
                               s.line, s.column)
        where = "G" if s.array in self.symbols.globals_ else "L"
        kind, dims = (self.symbols.globals_ if where == "G" else self.symbols.locals_)[s.array]
        if len(dims) != 2 or dims[0] < len(s.variables):
            raise CompileError(codes.BAD_ARGUMENT, f"DC needs a 2-D array with a row per variable; {s.array} "
                               f"is {dims}", self.buffer, s.line, s.column)
        self.emit("DC", s, fn=self.expr_fn(s.samples), fn2=self.expr_fn(s.period),
                  data=(where, s.array, [compile_expression(v, self.symbols, self.memory, self.buffer)
                                         for v in s.variables], None if s.axis is None else self.expr_fn(s.axis),
                        s.held))

    def stop_data_collection(self, s: A.StopDataCollection) -> None:
        self.emit("STOPDC", s, fn=None if s.axis is None else self.expr_fn(s.axis))

    def disp(self, s: A.Disp) -> None:
        self.emit("DISP", s, data=[item if isinstance(item, str) else self.expr_fn(item) for item in s.items])


# Statement kind → its lowering to instructions (ON bodies are lowered after the program).
_LOWER: dict[type, Callable[[_Compiler, Any], None]] = {
    A.Declare: _Compiler.declare, A.Assign: _Compiler.assign, A.SetVariable: _Compiler.set_variable,
    A.Block: _Compiler.block, A.While: _Compiler.while_, A.Loop: _Compiler.loop, A.If: _Compiler.if_,
    A.Till: _Compiler.till, A.Wait: _Compiler.wait, A.Label: _Compiler.label, A.Goto: _Compiler.goto,
    A.CallLabel: _Compiler.call, A.Ret: _Compiler.ret, A.Start: _Compiler.start, A.Stop: _Compiler.stop,
    A.Connect: _Compiler.connect, A.Depends: _Compiler.depends, A.Motion: _Compiler.motion,
    A.DataCollection: _Compiler.data_collection, A.StopDataCollection: _Compiler.stop_data_collection,
    A.Disp: _Compiler.disp,
}


def compile_program(program: A.Program, symbols: Symbols, memory: TwinMemory, buffer: int | None = None,
                    text: str = "", deadline: Deadline | None = None) -> CompiledProgram:
    """Compile a parsed program against the declared symbols onto the memory's variables.

    Pure and bounded: ``symbols`` is the caller's copy (it receives the program's declarations),
    nothing of the controller changes, and ``deadline`` (default a fresh ``COMPILE_SECONDS``) stops
    a compilation that takes too long with ``?1025``.
    """
    return _Compiler(program, symbols, memory, buffer, text, deadline or Deadline(buffer=buffer)).compile()
