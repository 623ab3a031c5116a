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

Compiling natively takes seconds of CPU (≈ 2–3 s for the paper's listing, 6–9 s for the generated
program at the full level, 15–18 s at the elastic level), so it is done once per machine: a BLOCK
that has run ``HOT_CALLS`` times (a short program never pays) has its native function built by a
child process, while the twin goes on with the Python function, into a module and numba's on-disk
cache under :func:`cache_directory`; the twin then loads the machine code from there (≈ 10–50 ms) and
keeps it by its source for the life of the process, so a program loaded again (a new twin, the
same robot) runs natively from its first cycle, and in a new process once it is hot.
:func:`compile_now` (``ProgramManager.compile_native``) builds or loads at once and waits.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.util
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

from ...acspl import ast as A
from .blocks import BodyWriter
from .costs import body_cost

__all__ = ["Unsupported", "native_source", "NativeBlock", "HOT_CALLS", "compile_now", "compile_times", "cache_directory"]

HOT_CALLS = 1000           # runs of a BLOCK (1 s at one a cycle) before its native function is built
CACHE_SIZE = 64            # native functions kept by their source
MAX_BUILDS = 2             # child processes building at a time (each needs a few hundred MB)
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


class _Source(BodyWriter):
    """Native source of one BLOCK body, on names resolved by the program's Python generator ``gen``
    (its symbols, slot tables, memory and bit names)."""

    spent = "raise OverflowError('budget')"
    marks = False

    def __init__(self, gen: Any):
        super().__init__()
        self.gen = gen
        self.scalars: dict[tuple[str, str], tuple[str, str, int]] = {}   # (scope, name) → (ident, kind, slot)
        self.assigned: set[tuple[str, str]] = set()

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

    def condition(self, node: A.Expr) -> str:
        source, kind = self.expr(node)
        return source if kind == "b" else f"({source}) != 0"

    def assign(self, stmt: A.Assign) -> str:
        if not isinstance(stmt.target, A.Name):
            raise Unsupported("assignment to a standard variable")
        value, kind = self.expr(stmt.value)
        ident, want = self.variable(stmt.target)
        self.assigned.add(("L" if stmt.target.name in self.gen.symbols.locals_ else "G", stmt.target.name))
        return f"{ident} = {self.int(value, kind) if want == 'i' else self.float(value, kind)}"

    def count(self, node: A.Expr) -> str:
        return self.int(*self.expr(node))

    def other(self, stmt: A.Stmt) -> str:
        raise Unsupported(type(stmt).__name__)


# Arguments a native function may take, in this order, and where its caller finds them.
_ARGUMENTS = {"Gr": "G.real", "Gi": "G.ints", "Lr": "L.real", "Li": "L.ints", "AXR": "AXR", "AXI": "AXI"}
_TYPES = {"Gr": "float64[::1]", "Gi": "int64[::1]", "Lr": "float64[::1]", "Li": "int64[::1]",
          "AXR": "float64[:, ::1]", "AXI": "int64[:, ::1]"}


def native_source(block: A.Block, gen: Any) -> str:
    """Source of the native function ``block(..., _b)`` of a BLOCK: the arrays it uses of the slot
    arrays ``Gr Gi Lr Li`` and the twin's axis arrays ``AXR AXI``, and the budget left ``_b``; it
    returns the budget left after it.

    Raises
    ------
    Unsupported
        When the BLOCK uses something the native code does not do.
    """
    src = _Source(gen)
    src.deadline = gen.deadline
    lines = src.body(block.body)
    arrays = {("G", "REAL"): "Gr", ("G", "INT"): "Gi", ("L", "REAL"): "Lr", ("L", "INT"): "Li"}
    loads, stores = [], []
    for (scope, name), (ident, kind, slot) in src.scalars.items():
        home = f"{arrays[scope, kind]}[{slot}]"
        loads.append(f"    {ident} = {home}" if kind == "REAL" else f"    {ident} = _iload({home})")
        if (scope, name) in src.assigned:
            stores.append(f"    {home} = {ident}")
    text = "\n".join(loads + lines + stores)
    args = [a for a in _ARGUMENTS if re.search(rf"\b{a}\[", text)]
    head = [f"def block({', '.join(args + ['_b'])}):"] + src.charge("    ", str(body_cost(block.body) + 1), "")
    return "\n".join(head + loads + lines + stores + ["    return _b"]) + "\n"


def _arguments(source: str) -> list[str]:
    """The array arguments of a native function, from its ``def`` line."""
    head = source[source.index("(") + 1:source.index(")")]
    return [a.strip() for a in head.split(",")][:-1]


# ----- the module file of a native function ------------------------------------------------------
# Its helpers, written into every module so that it needs numba and math only. Where Python raises or
# may raise, they raise (any exception hands the BLOCK to its Python function).
_MATH1_HELPER = """
@njit
def _{name}(x):
    r = math.{name}(x)
    if not (math.isfinite(x) and math.isfinite(r)):
        raise ValueError("math")
    return r
"""
_MATH2_HELPER = """
@njit
def _{name}(x, y):
    r = math.{name}(x, y)
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(r)):
        raise ValueError("math")
    return r
"""
_WHOLE_HELPER = """
@njit
def _{name}(x):
    if not abs(x) < LIMIT:
        raise ValueError("math")
    return float(math.{name}(x))
"""
_HELPERS = f"""
import math

from numba import njit

LIMIT = {float(_EXACT_INT)!r}
ILIMIT = {_EXACT_INT}


@njit
def _int(x):
    if not abs(x) < LIMIT:            # NaN too
        raise OverflowError("int")
    return int(x)


@njit
def _ichk(v):
    if v > ILIMIT or v < -ILIMIT:
        raise OverflowError("int")
    return v


_iload = _ichk


@njit
def _iadd(a, b):
    return _ichk(a + b)


@njit
def _isub(a, b):
    return _ichk(a - b)


@njit
def _imul(a, b):
    if abs(float(a) * float(b)) > LIMIT:      # first, so that a * b cannot overflow int64
        raise OverflowError("int")
    return _ichk(a * b)


@njit
def _sign(x):
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


@njit
def _min(a, b):        # Python's min(a, b)
    return b if b < a else a


@njit
def _max(a, b):        # Python's max(a, b)
    return b if b > a else a
""" + "".join(_MATH1_HELPER.format(name=n) for n in ("sin", "cos", "tan", "asin", "acos", "atan", "sqrt", "exp",
                                                      "log", "log10")) \
    + "".join(_MATH2_HELPER.format(name=n) for n in ("atan2", "pow")) \
    + "".join(_WHOLE_HELPER.format(name=n) for n in ("floor", "ceil", "trunc"))


def _module_text(source: str) -> str:
    """The module of one native function: helpers, the function (numba's on-disk cache on), its signature."""
    import numba

    signature = f"int64({', '.join([_TYPES[a] for a in _arguments(source)] + ['int64'])})"
    return (f'"""hexaband ACSPL+ native BLOCK (numba {numba.__version__}); generated, kept as a cache."""\n'
            + _HELPERS + "\n\n" + source.replace("def block(", "@njit(cache=True, nogil=True)\ndef block(", 1)
            + f"\n\nSIGNATURE = {signature!r}\n")


def cache_directory() -> Path | None:
    """Where native BLOCK modules and numba's cache of them are kept: ``HEXABAND_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/hexaband`` or ``~/.cache/hexaband``, then ``acspl``; None if it cannot be made."""
    root = os.environ.get("HEXABAND_CACHE_DIR") or Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache",
                                                         "hexaband")
    directory = Path(root) / "acspl"
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return directory if os.access(directory, os.W_OK) else None


def _numba_cache_dir() -> str:
    """This process's ``NUMBA_CACHE_DIR`` as numba read it ("" when unset): its children use the same."""
    from numba.core import config

    return config.CACHE_DIR


def _in_numba_cache(directory: Path, name: str) -> bool:
    """True when numba's cache holds module ``name`` of ``directory`` (beside it, or under numba's
    cache directory when one is set)."""
    roots = [directory / "__pycache__"] + ([Path(_numba_cache_dir())] if _numba_cache_dir() else [])
    return any(next(root.rglob(f"{name}.block-*.nbi"), None) is not None for root in roots if root.is_dir())


# The child process that compiles one module: numba writes its cache beside the module, and the
# twin's process then loads the machine code from there (milliseconds) without compiling.
_BUILD = ("import importlib, sys, time; sys.path.insert(0, sys.argv[1]); t0 = time.process_time(); "
          "m = importlib.import_module(sys.argv[2]); m.block.compile(m.SIGNATURE); print(time.process_time() - t0)")


# ----- compiling, in a child process ----------------------------------------------------------------
class _Compiled:
    """One native function by its source: built by a child process into the cache, then loaded.

    ``function`` is the compiled function once loaded; ``failed`` is True if it cannot be had (no
    cache directory, numba refused the source); ``build_s`` the child's CPU seconds (None when the
    cache held it already), ``load_s`` this process's CPU seconds to load it.
    """

    def __init__(self, source: str):
        self.source = source
        self.function: Callable[..., int] | None = None
        self.failed = False
        self.build_s: float | None = None
        self.load_s = 0.0
        self._process: subprocess.Popen | None = None
        self._module: tuple[Path, str] | None = None
        self._lock = threading.Lock()           # the twin's thread and a caller of compile_now may both poll

    @property
    def done(self) -> bool:
        return self.function is not None or self.failed

    def start(self) -> None:
        """Write the module (once: its time stamp keys numba's cache), then load it if cached or have
        it built (at most ``MAX_BUILDS`` children at a time: a later call starts it then)."""
        with self._lock:
            self._start()

    def _start(self) -> None:
        if self.done or self._process is not None:
            return
        try:
            if self._module is None:
                directory = cache_directory()
                if directory is None:
                    self.failed = True
                    return
                text = _module_text(self.source)
                name = "hb_" + hashlib.sha256(text.encode()).hexdigest()[:24]
                path = directory / f"{name}.py"
                if not path.exists():
                    tmp = path.with_suffix(f".{os.getpid()}.tmp")
                    tmp.write_text(text, encoding="utf-8")
                    os.replace(tmp, path)
                self._module = (path, name)
                if _in_numba_cache(path.parent, name):
                    self._load()
                    return
            if sum(e._process is not None and e._process.poll() is None for e in _building) >= MAX_BUILDS:
                return
            path, name = self._module
            env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
            if _numba_cache_dir():
                env["NUMBA_CACHE_DIR"] = _numba_cache_dir()
            self._process = subprocess.Popen([sys.executable, "-c", _BUILD, str(path.parent), name], env=env,
                                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            _building.add(self)
        except OSError:
            self.failed = True

    def poll(self, timeout: float | None = 0.0) -> bool:
        """True once done; waits up to ``timeout`` s (None: for good) for the child. Another thread
        polling meanwhile makes a quick poll (``timeout`` 0) answer False."""
        if self.done:
            return True
        if not self._lock.acquire(blocking=timeout != 0.0):
            return False
        try:
            return self._poll(timeout)
        finally:
            self._lock.release()

    def _poll(self, timeout: float | None) -> bool:
        if self.done or self._process is None:
            return self.done
        if timeout == 0.0 and self._process.poll() is None:      # the quick check, once per cycle
            return False
        try:
            out, _ = self._process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            return False
        ok = self._process.returncode == 0
        self._process = None
        _building.discard(self)
        # Without numba's cache (one it could not write) loading would compile here, for seconds.
        if not (ok and _in_numba_cache(self._module[0].parent, self._module[1])):
            self.failed = True
            return True
        self.build_s = float(out.split()[-1])
        self._load()
        return True

    def _load(self) -> None:
        assert self._module is not None
        path, name = self._module
        t0 = time.process_time()
        try:
            spec = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module           # numba's cache finds the module's globals by its name
            spec.loader.exec_module(module)
            # compile() gives the compiled function itself, without the dispatcher's type checks: its
            # callers pass the exact arrays of the signature (see NativeBlock).
            self.function = module.block.compile(module.SIGNATURE)
        except Exception:        # noqa: BLE001 - whatever numba refuses, the BLOCK keeps its Python function
            self.failed = True
        self.load_s = time.process_time() - t0


_cache: dict[str, _Compiled] = {}
_building: set[_Compiled] = set()          # entries whose child process was started and not yet reaped


@atexit.register
def _stop_builds() -> None:
    """No build outlives the process that asked for it (numba writes its cache whole or not at all)."""
    for entry in list(_building):
        process = entry._process
        if process is not None and process.poll() is None:
            process.kill()
            process.wait()


def _entry(source: str) -> _Compiled:
    """The entry of ``source`` (built once per process, kept while ``CACHE_SIZE`` allows)."""
    entry = _cache.get(source)
    if entry is None:
        if len(_cache) >= CACHE_SIZE:
            for key in [k for k, e in _cache.items() if e.done][:CACHE_SIZE // 2]:
                del _cache[key]
        entry = _cache[source] = _Compiled(source)
    return entry


def compile_times(source: str) -> tuple[float | None, float] | None:
    """(child CPU s to build, None if cached; CPU s to load) of a native source, None while not loaded."""
    entry = _cache.get(source)
    return (entry.build_s, entry.load_s) if entry is not None and entry.function is not None else None


class NativeBlock:
    """The two functions of one BLOCK and which one its instruction runs (``ins.fn(G, L)``).

    Until the native function is ready that is the Python one, counting its calls: at
    ``HOT_CALLS`` the native function is built in a child process (or loaded from the cache).
    Once it is loaded the instruction calls it, and the Python function wherever the native one
    declines (see the module docstring).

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
        self.native = False              # True while the native function runs
        self.declined = [0]              # runs the native function left to the Python one
        self._axr, self._axi, self._budget = memory.env["AXR"], memory.env["AXI"], memory.budget
        if not (self._axr.flags.c_contiguous and self._axi.flags.c_contiguous):
            raise Unsupported("axis arrays not C-contiguous")
        self._entry: _Compiled | None = _cache.get(source)
        ins.fn = self._counting
        if self._entry is not None and self._entry.function is not None:
            self._use()

    def _counting(self, G: Any, L: Any) -> None:
        self.calls += 1
        if self.calls >= HOT_CALLS:
            self.start()
            if self._entry.poll():
                self._use()
        self.python(G, L)

    def start(self) -> None:
        """Have the native function built (or loaded), once."""
        if self._entry is None:
            self._entry = _entry(self.source)
        self._entry.start()

    def python_only(self) -> None:
        """Run the Python function from now on (the reference, for comparisons)."""
        self.ins.fn = self.python
        self.native = False

    def wait(self, timeout: float | None = None) -> bool:
        """Start, wait up to ``timeout`` s for the native function and use it; True if it runs."""
        end = None if timeout is None else time.monotonic() + timeout
        while True:
            self.start()
            if self._entry.poll(0.05):
                self._use()
                return self.native
            if end is not None and time.monotonic() >= end:
                return False
            if self._entry._process is None:
                time.sleep(0.02)          # waiting for a free build


    def _use(self) -> None:
        native = self._entry.function
        if native is None:                   # it cannot be had: Python for good
            self.ins.fn = self.python
            return
        args = ", ".join(_ARGUMENTS[a] for a in _arguments(self.source))
        source = (f"def make(native, python, AXR, AXI, budget, declined):\n    def run(G, L):\n        try:\n"
                  f"            budget[0] = native({args}, budget[0])\n"
                  "        except Exception:\n            declined[0] += 1\n            python(G, L)\n"
                  "    return run\n")
        namespace: dict[str, Any] = {}
        exec(compile(source, "<acspl native call>", "exec"), {}, namespace)
        # Any exception of the native function means it declined (see the module docstring).
        self.ins.fn = namespace["make"](native, self.python, self._axr, self._axi, self._budget, self.declined)
        self.native = True


def compile_now(blocks: "list[NativeBlock]", timeout: float | None = None) -> bool:
    """Build (in parallel child processes) or load the native functions of ``blocks`` and wait for
    them; True when all run natively within ``timeout`` s."""
    for block in blocks:
        block.start()
    end = None if timeout is None else time.monotonic() + timeout
    return all([block.wait(None if end is None else max(end - time.monotonic(), 0.0)) for block in blocks])
