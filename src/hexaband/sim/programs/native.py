"""Native BLOCK functions: a BLOCK's body compiled to machine code (numba) on the variables' slot arrays.

A BLOCK of assignments, IF, WHILE and LOOP on scalar variables, the pose axes' standard variables and
the math functions has, beside its Python function, a native one: the same statements in the same
order on float64 and int64 values, reading and writing the slots of :mod:`.variables` directly, so
the interpreter and the native code share every value and a cycle copies none. Anything else in a
BLOCK (arrays, SET, writes to standard variables, TIME, ROUND) leaves it to its Python function.

**The Python function stays the reference.** The native one loads the variables it uses, computes,
and stores what it assigned only at its end; on any condition where the two could differ — a
division by zero, a math function whose finite arguments give no finite result or that gets a
non-finite argument (where Python raises or may), an INT beyond ±2⁵³ or a REAL that does not fit
one, the instruction budget spent — it raises before storing anything, and the Python function
runs that BLOCK instead, from the same values: it gives the exact result or the exact error with
its line. On the values where both run they compute the same IEEE operations in the same order
with the same C math library, so a program's results do not depend on which one ran.

Compiling natively takes seconds of CPU, so it happens on a background thread once a BLOCK has run
``HOT_CALLS`` times (a short test program never pays for it), and a compiled function is kept by
its source for the life of the process: a program loaded again (a new twin, the same robot) runs
natively from its first cycle. :func:`compile_now` compiles at once and waits.
"""

from __future__ import annotations

import math
import queue
import re
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from ...acspl import ast as A
from .costs import body_cost, own_cost

__all__ = ["Unsupported", "native_source", "NativeBlock", "HOT_CALLS", "compile_now", "compile_seconds"]

HOT_CALLS = 200            # BLOCK runs before its native function is compiled in the background
CACHE_SIZE = 64            # native functions kept by their source
_EXACT_INT = 2 ** 53       # INT values the native code handles (exact as floats, no int64 overflow)


class Unsupported(Exception):
    """A BLOCK (or part of it) that has no native form; it keeps its Python function."""


# ----- source --------------------------------------------------------------------------------------
_MATH1 = {"SIN": "_sin", "COS": "_cos", "TAN": "_tan", "ASIN": "_asin", "ACOS": "_acos", "ATAN": "_atan",
          "SQRT": "_sqrt", "EXP": "_exp", "LOG": "_log", "LOG10": "_log10", "FLOOR": "_floor", "CEIL": "_ceil",
          "TRUNC": "_trunc"}
_MATH2 = {"ATAN2": "_atan2", "POW": "_pow"}
_ARITHMETIC = {"+": "_iadd", "-": "_isub", "*": "_imul"}
_LITERAL = re.compile(r"-?\d+")


class _Source:
    """Native source of one BLOCK body, on names resolved by the program's Python generator ``gen``
    (its symbols, slot tables, memory and bit names)."""

    def __init__(self, gen: Any):
        self.gen = gen
        self.scalars: dict[tuple[str, str], tuple[str, str, int]] = {}   # (scope, name) → (ident, kind, slot)
        self.assigned: set[tuple[str, str]] = set()
        self.loops = 0

    def variable(self, node: A.Name) -> tuple[str, str]:
        scope, kind, dims = self.gen.variable(node)
        if dims or node.indices:
            raise Unsupported("arrays")
        key = (scope, node.name)
        if key not in self.scalars:
            slots = self.gen.symbols.local_slots if scope == "L" else self.gen.symbols.global_slots
            self.scalars[key] = (f"v{len(self.scalars)}", kind, slots.slot(node.name, kind))
        ident, kind, _ = self.scalars[key]
        return ident, ("f" if kind == "REAL" else "i")

    def expr(self, node: A.Expr) -> tuple[str, str]:
        """Source and type (``f`` float64, ``i`` int64, ``b`` bool) of an expression."""
        if isinstance(node, A.Number):
            if node.value.is_integer() and abs(node.value) <= 2 ** 31:
                return repr(int(node.value)), "i"
            return repr(float(node.value)), "f"
        if isinstance(node, A.Name):
            return self.variable(node)
        if isinstance(node, A.AxisVariable):
            return self.axis_variable(node), "f"
        if isinstance(node, A.Bit):
            if not isinstance(node.target, A.AxisVariable):
                raise Unsupported("bits of user variables")
            return f"((_int({self.axis_variable(node.target)}) >> {self.gen.bit_number(node)}) & 1)", "i"
        if isinstance(node, A.Unary):
            inner, kind = self.expr(node.operand)
            if node.op in ("-", "+"):
                return (f"({node.op}int({inner}))", "i") if kind == "b" else (f"({node.op}{inner})", kind)
            if node.op == "^":
                return f"(not {inner})", "b"
            return f"_ichk(~{self.int(inner, kind)})", "i"
        if isinstance(node, A.Binary):
            return self.binary(node)
        if isinstance(node, A.Call):
            return self.call(node)
        raise Unsupported(type(node).__name__)

    @staticmethod
    def int(source: str, kind: str) -> str:
        """An expression as an int64 (Python's ``int()``: truncation)."""
        return {"i": source, "b": f"int({source})", "f": f"_int({source})"}[kind]

    @staticmethod
    def float(source: str, kind: str) -> str:
        """An expression as a float64; a whole-number literal is written as the float it becomes (exact
        up to 2³¹, as Python converts it in mixed arithmetic)."""
        if kind == "f":
            return source
        return repr(float(source)) if _LITERAL.fullmatch(source) else f"float({source})"

    def axis_variable(self, node: A.AxisVariable) -> str:
        if not isinstance(node.axis, A.Number):
            raise Unsupported("axis given by an expression")
        column = self.gen.memory.column(node.name)
        if column is None:
            raise Unsupported(f"{node.name} is read through the controller")
        array, index = column
        element = f"{array}[{int(self.gen.axis(node.axis))}, {index}]"
        return element if array == "AXR" else f"float({element})"

    def binary(self, node: A.Binary) -> tuple[str, str]:
        (left, lk), (right, rk) = self.expr(node.left), self.expr(node.right)
        if node.op == "/":
            return f"({self.float(left, lk)} / {self.float(right, rk)})", "f"
        if node.op in _ARITHMETIC:
            if lk != "f" and rk != "f":       # Python's exact integers: checked to stay within ±2⁵³
                return f"{_ARITHMETIC[node.op]}({self.int(left, lk)}, {self.int(right, rk)})", "i"
            return f"({self.float(left, lk)} {node.op} {self.float(right, rk)})", "f"
        if node.op in ("<", ">", "<=", ">="):
            return f"({left} {node.op} {right})", "b"
        if node.op in ("=", "<>"):
            return f"({left} {'==' if node.op == '=' else '!='} {right})", "b"
        py = {"&": "&", "|": "|", "~": "^"}[node.op]
        if lk == rk == "b":
            return f"({left} {py} {right})", "b"
        return f"_ichk({self.int(left, lk)} {py} {self.int(right, rk)})", "i"

    def call(self, node: A.Call) -> tuple[str, str]:
        args = [self.expr(a) for a in node.args]
        name = node.function
        if name in _MATH1:
            return f"{_MATH1[name]}({self.float(*args[0])})", "f"
        if name in _MATH2:
            return f"{_MATH2[name]}({self.float(*args[0])}, {self.float(*args[1])})", "f"
        ints = [(self.int(s, k) if k == "b" else s) for s, k in args]     # bools count as ints, as in Python
        floats = all(k == "f" or _LITERAL.fullmatch(s) for s, k in args)
        if floats:         # a literal beside floats: as the float it becomes (the same value comes out)
            ints = [self.float(s, k) for s, k in args]
        if name == "ABS":
            return (f"abs({ints[0]})" if floats else f"float(abs({ints[0]}))"), "f"
        if name in ("MIN", "MAX"):
            call = f"_{name.lower()}({ints[0]}, {ints[1]})"
            return (call if floats else f"float({call})"), "f"
        if name == "SIGN":
            return f"_sign({self.float(*args[0])})", "f"
        raise Unsupported(name)

    def truth(self, node: A.Expr) -> str:
        source, kind = self.expr(node)
        return source if kind == "b" else f"({source}) != 0"

    def assign(self, stmt: A.Assign) -> str:
        if not isinstance(stmt.target, A.Name):
            raise Unsupported("assignment to a standard variable")
        value, kind = self.expr(stmt.value)
        ident, want = self.variable(stmt.target)
        self.assigned.add(("L" if stmt.target.name in self.gen.symbols.locals_ else "G", stmt.target.name))
        return f"{ident} = {self.int(value, kind) if want == 'i' else self.float(value, kind)}"

    def body(self, statements: tuple[A.Stmt, ...], indent: str) -> list[str]:
        out: list[str] = []
        for stmt in statements:
            if isinstance(stmt, A.Assign):
                out.append(indent + self.assign(stmt))
            elif isinstance(stmt, A.Declare):
                continue
            elif isinstance(stmt, A.If):
                for k, (cond, body, _) in enumerate(stmt.branches):
                    out.append(f"{indent}{'if' if k == 0 else 'elif'} {self.truth(cond)}:")
                    out.extend(self.body(body, indent + "    ") or [indent + "    pass"])
                if stmt.otherwise:
                    out.append(f"{indent}else:")
                    out.extend(self.body(stmt.otherwise, indent + "    ") or [indent + "    pass"])
            elif isinstance(stmt, A.While):
                out.append(f"{indent}while {self.truth(stmt.condition)}:")
                out.append(f"{indent}    b -= {body_cost(stmt.body) + own_cost(stmt)}")
                out.append(f"{indent}    if b < 0: raise OverflowError('budget')")
                out.extend(self.body(stmt.body, indent + "    "))
            elif isinstance(stmt, A.Loop):
                self.loops += 1
                n = f"n{self.loops}"
                count, kind = self.expr(stmt.count)
                out.append(f"{indent}{n} = max({self.int(count, kind)}, 0)")
                # n ≤ b first: n·cost may not overflow, and over b the budget is spent anyway.
                out.append(f"{indent}if {n} > b: raise OverflowError('budget')")
                out.append(f"{indent}b -= {n} * {body_cost(stmt.body) + 1}")
                out.append(f"{indent}if b < 0: raise OverflowError('budget')")
                out.append(f"{indent}for _ in range({n}):")
                out.extend(self.body(stmt.body, indent + "    ") or [indent + "    pass"])
            else:
                raise Unsupported(type(stmt).__name__)
        return out


# Arguments a native function may take, in this order, and where its caller finds them.
_ARGUMENTS = {"Gr": "G.real", "Gi": "G.ints", "Lr": "L.real", "Li": "L.ints", "AXR": "AXR", "AXI": "AXI"}
_TYPES = {"Gr": "float64[::1]", "Gi": "int64[::1]", "Lr": "float64[::1]", "Li": "int64[::1]",
          "AXR": "float64[:, ::1]", "AXI": "int64[:, ::1]"}


def native_source(block: A.Block, gen: Any) -> str:
    """Source of the native function ``block(..., b)`` of a BLOCK: the arrays it uses of the slot
    arrays ``Gr Gi Lr Li`` and the twin's axis arrays ``AXR AXI``, and the budget left ``b``; it
    returns the budget left after it.

    Raises
    ------
    Unsupported
        When the BLOCK uses something the native code does not do.
    """
    src = _Source(gen)
    lines = src.body(block.body, "    ")
    arrays = {("G", "REAL"): "Gr", ("G", "INT"): "Gi", ("L", "REAL"): "Lr", ("L", "INT"): "Li"}
    loads, stores = [], []
    for (scope, name), (ident, kind, slot) in src.scalars.items():
        home = f"{arrays[scope, kind]}[{slot}]"
        loads.append(f"    {ident} = {home}" if kind == "REAL" else f"    {ident} = _iload({home})")
        if (scope, name) in src.assigned:
            stores.append(f"    {home} = {ident}")
    text = "\n".join(loads + lines + stores)
    args = [a for a in _ARGUMENTS if re.search(rf"\b{a}\[", text)]
    head = [f"def block({', '.join(args + ['b'])}):", f"    b -= {body_cost(block.body) + 1}",
            "    if b < 0: raise OverflowError('budget')"]
    return "\n".join(head + loads + lines + stores + ["    return b"]) + "\n"


def _arguments(source: str) -> list[str]:
    """The array arguments of a native function, from its ``def`` line."""
    head = source[source.index("(") + 1:source.index(")")]
    return [a.strip() for a in head.split(",")][:-1]


# ----- run-time helpers of the native code ----------------------------------------------------------
def _helpers() -> dict[str, Any]:
    """The njit helpers the native source calls (compiled with the first BLOCK that uses them)."""
    from numba import njit

    limit = float(_EXACT_INT)

    def checked(fn: Callable[[float], float]) -> Callable[[float], float]:
        @njit
        def one(x):
            r = fn(x)
            if not (math.isfinite(x) and math.isfinite(r)):
                raise ValueError("math")
            return r
        return one

    def checked2(fn: Callable[[float, float], float]) -> Callable[[float, float], float]:
        @njit
        def two(x, y):
            r = fn(x, y)
            if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(r)):
                raise ValueError("math")
            return r
        return two

    @njit
    def to_int(x):
        if not abs(x) < limit:            # NaN too
            raise OverflowError("int")
        return int(x)

    @njit
    def ichk(v):
        if v > _EXACT_INT or v < -_EXACT_INT:
            raise OverflowError("int")
        return v

    @njit
    def imul(a, b):
        if abs(float(a) * float(b)) > limit:
            raise OverflowError("int")
        return a * b

    def integral(fn: Callable[[float], float]) -> Callable[[float], float]:
        @njit
        def whole(x):
            if not abs(x) < limit:
                raise ValueError("math")
            return float(fn(x))
        return whole

    @njit
    def sign(x):
        return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)

    @njit
    def lesser(a, b):               # Python's min(a, b)
        return b if b < a else a

    @njit
    def greater(a, b):              # Python's max(a, b)
        return b if b > a else a

    env: dict[str, Any] = {name: checked(getattr(math, name[1:])) for name in
                           ("_sin", "_cos", "_tan", "_asin", "_acos", "_atan", "_sqrt", "_exp", "_log", "_log10")}
    env.update({"_atan2": checked2(math.atan2), "_pow": checked2(math.pow), "_floor": integral(math.floor),
                "_ceil": integral(math.ceil), "_trunc": integral(math.trunc), "_int": to_int, "_ichk": ichk,
                "_iload": ichk, "_iadd": njit(lambda a, b: ichk(a + b)),
                "_isub": njit(lambda a, b: ichk(a - b)), "_imul": imul, "_sign": sign,
                "_min": lesser, "_max": greater})
    return env


# ----- compiling, in the background -------------------------------------------------------------
@dataclass
class _Compiled:
    """One native function by its source: ready when ``function`` is set (None if compiling failed)."""

    done: threading.Event = field(default_factory=threading.Event)
    function: Callable[..., int] | None = None
    seconds: float = 0.0                  # CPU time of its compilation


_cache: dict[str, _Compiled] = {}
_cache_lock = threading.Lock()
_queue: "queue.Queue[tuple[str, _Compiled]]" = queue.Queue()
_worker: threading.Thread | None = None
_env: dict[str, Any] | None = None


def _compile(source: str, entry: _Compiled) -> None:
    global _env
    from numba import njit

    t0 = time.thread_time()
    try:
        if _env is None:
            _env = {"math": math, **_helpers()}
        namespace: dict[str, Any] = {}
        exec(compile(source, "<acspl native block>", "exec"), _env, namespace)
        function = njit(nogil=True)(namespace["block"])
        # compile() gives the compiled function itself, without the dispatcher's type checks: its
        # callers pass the exact arrays of the signature (see NativeBlock).
        entry.function = function.compile(f"int64({', '.join([_TYPES[a] for a in _arguments(source)] + ['int64'])})")
    except Exception:        # noqa: BLE001 - whatever numba refuses, the BLOCK keeps its Python function
        entry.function = None
    entry.seconds = time.thread_time() - t0
    entry.done.set()


def _work() -> None:
    while True:
        source, entry = _queue.get()
        _compile(source, entry)


def _entry(source: str, background: bool) -> _Compiled:
    """The cache entry of ``source``, its compilation queued (or done here) if it is new."""
    global _worker
    with _cache_lock:
        entry = _cache.get(source)
        if entry is not None:
            return entry
        if len(_cache) >= CACHE_SIZE:
            for key in [k for k, e in _cache.items() if e.done.is_set()][:CACHE_SIZE // 2]:
                del _cache[key]
        entry = _cache[source] = _Compiled()
        if background:
            if _worker is None:
                _worker = threading.Thread(target=_work, name="acspl-native", daemon=True)
                _worker.start()
            _queue.put((source, entry))
    if not background:
        _compile(source, entry)
    return entry


def compile_seconds(source: str) -> float | None:
    """CPU seconds that compiling ``source`` took, None while it is not compiled."""
    entry = _cache.get(source)
    return entry.seconds if entry is not None and entry.done.is_set() else None


class NativeBlock:
    """The two functions of one BLOCK and which one its instruction runs (``ins.fn(G, L)``).

    Until the native function is ready that is the Python one, counting its calls: at
    ``HOT_CALLS`` the native source is queued for compiling. Once it is compiled the instruction
    calls it, and the Python function wherever the native one declines (see the module docstring).

    Parameters
    ----------
    ins : Instr
        The BLOCK's instruction; its ``fn`` is set here.
    source : str
        The native source (:func:`native_source`).
    python : callable
        The BLOCK's Python function ``f(G, L)``, the reference.
    memory : TwinMemory
        Its ``env`` holds the axis arrays and the budget.
    """

    def __init__(self, ins: Any, source: str, python: Callable[..., Any], memory: Any):
        self.ins = ins
        self.source = source
        self.python = python
        self.calls = 0
        self._axr, self._axi, self._budget = memory.env["AXR"], memory.env["AXI"], memory.budget
        if not (self._axr.flags.c_contiguous and self._axi.flags.c_contiguous):
            raise Unsupported("axis arrays not C-contiguous")
        entry = _cache.get(source)
        self._entry: _Compiled | None = entry
        ins.fn = self._counting
        if entry is not None and entry.done.is_set():
            self._use(entry)

    @property
    def native(self) -> bool:
        """True once the native function runs."""
        return self.ins.fn is not self._counting and self.ins.fn is not self.python

    def _counting(self, G: Any, L: Any) -> None:
        self.calls += 1
        if self.calls >= HOT_CALLS:
            self.start()
        entry = self._entry
        if entry is not None and entry.done.is_set():
            self._use(entry)
        self.python(G, L)

    def start(self, background: bool = True) -> None:
        """Queue (or, ``background=False``, do now) the native compilation, once."""
        if self._entry is None:
            self._entry = _entry(self.source, background)
        if self._entry.done.is_set():
            self._use(self._entry)

    def _use(self, entry: _Compiled) -> None:
        native = entry.function
        if native is None:                   # numba refused it: Python for good
            self.ins.fn = self.python
            return
        args = ", ".join(_ARGUMENTS[a] for a in _arguments(self.source))
        source = (f"def make(native, python, AXR, AXI, budget):\n    def run(G, L):\n        try:\n"
                  f"            budget[0] = native({args}, budget[0])\n"
                  "        except Exception:\n            python(G, L)\n    return run\n")
        namespace: dict[str, Any] = {}
        exec(compile(source, "<acspl native call>", "exec"), {}, namespace)
        # Any exception of the native function means it declined (see the module docstring).
        self.ins.fn = namespace["make"](native, self.python, self._axr, self._axi, self._budget)


def compile_now(blocks: "list[NativeBlock]", timeout: float | None = None) -> bool:
    """Compile the native functions of ``blocks`` (in the background thread, each source once) and
    wait for them; True when all are ready within ``timeout`` s."""
    for block in blocks:
        block.start()
    end = None if timeout is None else time.monotonic() + timeout
    for block in blocks:
        entry = block._entry
        left = None if end is None else max(end - time.monotonic(), 0.0)
        if entry is None or not entry.done.wait(left):
            return False
        block._use(entry)
    return True
