"""Program buffers: load, compile, start and stop ACSPL+ programs and run them with the controller's timing.

Each controller cycle every running buffer executes one source line — all statements that start on
it — and a BLOCK…END runs whole within one cycle. A backward jump ends the cycle. A line that waits
(WAIT n, TILL, PTP/e) resumes with the next line in the cycle where its wait ends: ``T0 = TIME;
WAIT 10`` then ``T1 = TIME`` gives T1 − T0 = 10; a TILL already true costs its line's cycle only.

Autoroutines (ON cond … RET) of a compiled buffer are checked every cycle, also while it does not
run, and fire on the condition's rising edge (the condition counts as false at load), one at a time
per buffer; RET restores what they interrupted, waits included.

A runtime error — in a line, a BLOCK (reported at the statement inside it), an autoroutine
condition, a CONNECT formula or a DC variable — stops its buffer with a code and line; the
controller and the other buffers go on. A failing CONNECT formula also latches the twin's CONNECT
fault on its axis (RPOS holds, the robot stops), as any fault does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import HexabandError, InputError, UnreachablePoseError
from ..sim import engine as E
from . import ast as A
from . import errors as codes
from .compiler import CompiledProgram, Instr, Symbols, compile_expression, compile_program
from .compiler import _time_ms as _now_ms
from .errors import AcsplError, RuntimeFault
from .parser import parse, parse_expression

if TYPE_CHECKING:
    from ..sim.controller import SimController

__all__ = ["ProgramManager", "BufferState", "ImmediateResult", "format_value"]

# Statements a terminal line may not hold: they wait, loop or jump, and a terminal line runs at once.
_NOT_IMMEDIATE = {A.Wait: "WAIT", A.Till: "TILL", A.CallLabel: "CALL", A.Ret: "RET", A.While: "WHILE",
                  A.Loop: "LOOP", A.On: "ON"}

BUFFERS = 10
MAX_INSTRUCTIONS_PER_CYCLE = 100_000


@dataclass
class BufferState:
    """One program buffer."""

    text: str = ""
    program: CompiledProgram | None = None
    locals_: dict[str, Any] = field(default_factory=dict)
    running: bool = False
    pc: int = 0
    stack: list[int] = field(default_factory=list)
    wake_ms: float = -math.inf
    till_deadline_ms: float | None = None
    tilling: bool = False                 # a TILL is waiting (it was false at least once)
    waiting_motion: list[int] | None = None
    in_routine: list["_Interrupted"] = field(default_factory=list)   # the autoroutine running, if any
    edges: list[bool] = field(default_factory=list)
    error: AcsplError | None = None
    line: int = 0


@dataclass
class _Interrupted:
    """What an autoroutine interrupted: restored at its RET."""

    routine: int
    depth: int                   # CALL stack depth when it fired
    was_running: bool
    pc: int
    wake_ms: float
    till_deadline_ms: float | None
    tilling: bool
    waiting_motion: list[int] | None


# Cycle times are sums of floats: compare times with a margin far below a cycle.
_TIME_EPS_MS = 1e-6


def _zero(kind: str, dims: tuple[int, ...]) -> Any:
    if not dims:
        return 0 if kind == "INT" else 0.0
    return np.zeros(dims, dtype=np.int64 if kind == "INT" else np.float64)


class ProgramManager:
    """The controller's program buffers and global variables.

    Parameters
    ----------
    controller : SimController
    buffers : int
        Number of buffers (the paper's card has 10).
    """

    def __init__(self, controller: "SimController", buffers: int = BUFFERS):
        self.controller = controller
        self.buffers = [BufferState() for _ in range(buffers)]
        self.global_symbols: dict[str, tuple[str, tuple[int, ...]]] = {}
        self.globals: dict[str, Any] = {}
        self.dc: dict[str, Any] | None = None

    # ----- buffers ------------------------------------------------------------------------------
    def _buffer(self, index: int) -> BufferState:
        if not isinstance(index, (int, np.integer)) or not 0 <= int(index) < len(self.buffers):
            raise InputError(f"buffer {index!r} not known; buffers are 0..{len(self.buffers) - 1}")
        return self.buffers[int(index)]

    def load(self, index: int, text: str) -> None:
        """Replace a buffer's program and compile it (its globals are declared on success)."""
        buf = self._buffer(index)
        if buf.running:
            raise AcsplError(codes.COMMAND_REFUSED, "buffer is running; stop it first", index)
        symbols = Symbols(dict(self.global_symbols))
        env = {"M": self.controller, "AXR": self.controller.axr, "AXI": self.controller.axi}
        program = compile_program(parse(text, index), symbols, env, index, text)
        for name, (kind, dims) in program.new_globals.items():
            if name not in self.globals:
                self.globals[name] = _zero(kind, dims)
        self.global_symbols.update(program.new_globals)
        self.buffers[index] = BufferState(text=text, program=program,
                                          locals_={n: _zero(k, d) for n, (k, d) in program.locals_.items()},
                                          edges=[False] * len(program.autoroutines))

    def listing(self, index: int) -> str:
        """The program text of a buffer."""
        return self._buffer(index).text

    def start(self, index: int, label: str | None = None) -> None:
        """Start a compiled buffer at its first line or at a label."""
        buf = self._buffer(index)
        if buf.program is None:
            raise AcsplError(codes.COMMAND_REFUSED, "buffer holds no compiled program", index)
        pc = 0
        if label is not None:
            label = label.upper()
            if label not in buf.program.labels:
                raise AcsplError(codes.UNKNOWN_LABEL, f"label {label} is not defined", index)
            pc = buf.program.labels[label]
        buf.running, buf.pc, buf.stack, buf.error = True, pc, [], None
        buf.wake_ms, buf.till_deadline_ms, buf.tilling, buf.waiting_motion = -math.inf, None, False, None
        buf.in_routine = []

    def stop(self, index: int) -> None:
        """Stop a buffer (its autoroutines stay armed while it is compiled)."""
        buf = self._buffer(index)
        buf.running = False
        buf.in_routine = []

    def running(self, index: int) -> bool:
        return self._buffer(index).running

    def status(self, index: int) -> dict[str, Any]:
        """``running``, ``line`` (last executed, 1-based), ``error`` (text or None), ``error_code``."""
        buf = self._buffer(index)
        return {"running": buf.running, "line": buf.line, "error": str(buf.error) if buf.error else None,
                "error_code": buf.error.code if buf.error else None}

    def error(self, index: int) -> AcsplError | None:
        """The runtime error that stopped a buffer, if any."""
        return self._buffer(index).error

    @property
    def active(self) -> bool:
        """True while any buffer runs, has armed autoroutines, or a DC from a program runs."""
        return self.dc is not None or any(b.running or (b.program is not None and b.program.autoroutines)
                                          for b in self.buffers)

    # ----- terminal commands --------------------------------------------------------------------
    def _env(self) -> dict[str, Any]:
        return {"M": self.controller, "AXR": self.controller.axr, "AXI": self.controller.axi}

    def query(self, text: str) -> str:
        """The value of a terminal query ``?expr`` (text without the ``?``), formatted as the reply.

        A bare array name gives all its elements, one row per line.
        """
        return format_value(self.read(text))

    def read(self, text: str) -> "float | np.ndarray":
        """The value of an ACSPL+ expression: a variable (``RPOS(0)``, ``X_APOS``, ``MST(0).#MOVE``,
        a global or one of its elements) in user units; a bare array name gives a copy of the array."""
        expr = parse_expression(text)
        if isinstance(expr, A.Name) and not expr.indices:
            kind_dims = self.global_symbols.get(expr.name)
            if kind_dims is not None and kind_dims[1]:
                return self.globals[expr.name].copy()
        fn = compile_expression(expr, Symbols(dict(self.global_symbols)), self._env())
        try:
            return float(fn(self.globals, {}))
        except _RUNTIME_ERRORS as exc:
            raise _runtime_error(exc) from exc

    def write(self, name: str, value: float) -> None:
        """Assign a finite number to a writable variable or element (``VEL(0)``, ``G``, ``G(3)``), as
        the terminal line ``name = value`` would; errors name the variable."""
        number = float(value)
        if not math.isfinite(number):
            raise InputError(f"write {name}: value {value!r}; give a finite number")
        if "\n" in name or "\r" in name or ";" in name:
            raise InputError(f"write: name {name!r} must be one variable, not several statements")
        self.immediate(f"{name} = {number!r}")

    def immediate(self, text: str) -> "ImmediateResult":
        """Execute a terminal line at once (commands, assignments, declarations, motion).

        Lines that wait, loop or jump back (WAIT, TILL, CALL, RET, WHILE, LOOP, GOTO back, ON) are
        refused: they belong in a program buffer. ``PTP/e`` starts the motion; the result names the
        axes whose end the caller waits for before it replies.
        """
        tree = parse(text, None)
        refused = _first_refused(tree)
        if refused is not None:
            what, node = refused
            raise AcsplError(codes.COMMAND_REFUSED, f"{what} cannot run as an immediate command; "
                             "load it into a program buffer", None, node.line, node.column)
        symbols = Symbols(dict(self.global_symbols))
        program = compile_program(tree, symbols, self._env(), None, text)
        for k, ins in enumerate(program.instructions):
            if ins.kind == "JUMP" and ins.target <= k:
                raise AcsplError(codes.COMMAND_REFUSED, "a backward GOTO cannot run as an immediate command; "
                                 "load it into a program buffer", None, ins.line, ins.column)
            waits = ins.kind == "MOTION" and "E" in ins.data[1]
            if waits and any(later.kind not in ("NOP", "STOP") for later in program.instructions[k + 1:]):
                raise AcsplError(codes.COMMAND_REFUSED, "PTP/e waits for the motion end: it must end a terminal "
                                 "line", None, ins.line, ins.column)
        for name, (kind, dims) in program.new_globals.items():
            if name not in self.globals:
                self.globals[name] = _zero(kind, dims)
        self.global_symbols.update(program.new_globals)
        buf = BufferState(text=text, program=program, running=True,
                          locals_={n: _zero(k, d) for n, (k, d) in program.locals_.items()})
        now_ms = _now_ms(self.controller)
        try:
            # Only forward jumps: every line runs once, and the last instruction ends the program.
            while buf.running and buf.waiting_motion is None:
                self._line(-1, buf, now_ms)
        except _RUNTIME_ERRORS as exc:
            raise _runtime_error(exc) from exc
        return ImmediateResult(buf.waiting_motion or [])

    # ----- one controller cycle -----------------------------------------------------------------
    def cycle(self) -> None:
        """Run one line of every running buffer, fire autoroutines, sample program DC."""
        now_ms = _now_ms(self.controller)
        for index, buf in enumerate(self.buffers):
            if buf.program is None:
                continue
            try:
                self._autoroutines(index, buf)
                if buf.running:
                    self._line(index, buf, now_ms)
            except _RUNTIME_ERRORS as exc:
                self._fail(index, buf, _runtime_error(exc), *_where_in_block(buf, exc))
        self._sample_dc(now_ms)

    def _fail(self, index: int, buf: BufferState, exc: AcsplError, line: int | None = None,
              column: int | None = None) -> None:
        """Stop a buffer with a runtime error at its present instruction (or at ``line``, ``column``)."""
        if index < 0 or buf.program is None:
            return
        ins = buf.program.instructions[min(buf.pc, len(buf.program.instructions) - 1)]
        buf.error = exc.located(index, line or ins.line, (column or 0) if line else ins.column)
        buf.line = buf.error.line
        buf.running = False
        buf.in_routine = []
        buf.waiting_motion = None

    def _autoroutines(self, index: int, buf: BufferState) -> None:
        """Fire ON autoroutines on their condition's rising edge (one at a time per buffer)."""
        G, L = self.globals, buf.locals_
        for k, (cond, start, line) in enumerate(buf.program.autoroutines):
            try:
                value = bool(cond(G, L))
            except _RUNTIME_ERRORS as exc:
                self._fail(index, buf, _runtime_error(exc), line)
                return
            rising = value and not buf.edges[k]
            buf.edges[k] = value
            if rising and not buf.in_routine:
                buf.in_routine.append(_Interrupted(k, len(buf.stack), buf.running, buf.pc, buf.wake_ms,
                                                   buf.till_deadline_ms, buf.tilling, buf.waiting_motion))
                buf.pc = start
                buf.running = True
                buf.wake_ms, buf.till_deadline_ms, buf.tilling, buf.waiting_motion = -math.inf, None, False, None

    def _return_from_routine(self, buf: BufferState) -> None:
        back = buf.in_routine.pop()
        del buf.stack[back.depth:]
        buf.running, buf.pc = back.was_running, back.pc
        buf.wake_ms, buf.till_deadline_ms, buf.tilling = back.wake_ms, back.till_deadline_ms, back.tilling
        buf.waiting_motion = back.waiting_motion

    def _line(self, index: int, buf: BufferState, now_ms: float) -> None:
        code = buf.program.instructions
        if buf.wake_ms > now_ms + _TIME_EPS_MS:
            return
        if buf.waiting_motion is not None:
            if any(self.controller.axis_moving(a) for a in buf.waiting_motion):
                return
            buf.waiting_motion = None
        G, L = self.globals, buf.locals_
        line = code[buf.pc].line
        block = 0
        for _ in range(MAX_INSTRUCTIONS_PER_CYCLE):
            ins = code[buf.pc]
            if ins.line != line:
                if block == 0:
                    return
                line = ins.line
            buf.line = ins.line
            kind = ins.kind
            if kind == "EXEC":
                ins.fn(G, L)
                buf.pc += 1
            elif kind == "JUMPF":
                buf.pc = buf.pc + 1 if ins.fn(G, L) else ins.target
            elif kind == "JUMP":
                backward = ins.target <= buf.pc
                buf.pc = ins.target
                if backward and block == 0:
                    return
            elif kind == "NOP":
                buf.pc += 1
            elif kind == "BLOCK":
                block += 1
                buf.pc += 1
            elif kind == "ENDBLOCK":
                block -= 1
                line = ins.line
                buf.pc += 1
            elif kind == "WAIT":
                buf.wake_ms = now_ms + float(ins.fn(G, L))
                buf.pc += 1
                return
            elif kind == "TILL":
                resumed = buf.tilling
                done = bool(ins.fn(G, L))
                if not done and ins.fn2 is not None:
                    if buf.till_deadline_ms is None:
                        buf.till_deadline_ms = now_ms + float(ins.fn2(G, L))
                    done = now_ms >= buf.till_deadline_ms - _TIME_EPS_MS
                if not done:
                    buf.tilling = True
                    return
                buf.tilling, buf.till_deadline_ms = False, None
                buf.pc += 1
                if resumed:
                    line = code[buf.pc].line     # the wait ended this cycle: the next line runs in it
            elif kind == "CALL":
                buf.stack.append(buf.pc + 1)
                buf.pc = ins.target
                return
            elif kind == "RET":
                if buf.in_routine and len(buf.stack) <= buf.in_routine[-1].depth:
                    self._return_from_routine(buf)
                    return
                if not buf.stack:
                    raise RuntimeFault(codes.RETURN_WITHOUT_CALL, "RET without CALL")
                buf.pc = buf.stack.pop()
                return
            elif kind == "STOP":
                buf.running = False
                buf.in_routine = []
                return
            elif kind == "STOPBUFFER":
                self.stop(int(ins.fn(G, L)))
                buf.pc += 1
                if not buf.running:
                    return
            elif kind == "START":
                number = int(ins.fn(G, L))
                self.start(number, ins.data)
                if self._buffer(number) is buf:          # START of its own buffer: it begins again next cycle
                    return
                buf.pc += 1
            elif kind == "CONNECT":
                axis = int(ins.fn(G, L))
                self.controller.connect_formula(axis, self._formula(index, buf, ins, axis))
                buf.pc += 1
            elif kind == "DEPENDS":
                self.controller.set_depends(int(ins.fn(G, L)), [int(f(G, L)) for f in ins.data])
                buf.pc += 1
            elif kind == "MOTION":
                wait = self._motion(ins, G, L)
                buf.pc += 1
                if wait:
                    buf.waiting_motion = wait
                    return
            elif kind == "DC":
                where, array, variables = ins.data
                store = G if where == "G" else L
                n, period = int(ins.fn(G, L)), float(ins.fn2(G, L))
                if n < 1 or not period >= 1.0:
                    raise RuntimeFault(codes.BAD_ARGUMENT, f"DC needs n ≥ 1 samples and a period ≥ 1 ms, "
                                       f"got {n} and {period:g}")
                self.dc = {"array": store[array], "n": n, "period_ms": period, "variables": variables, "count": 0,
                           "next_ms": now_ms, "L": L, "buffer": (index, buf, ins.line)}
                buf.pc += 1
            elif kind == "STOPDC":
                self.dc = None
                buf.pc += 1
            else:
                raise RuntimeFault(codes.SYNTAX, f"unknown instruction {kind}")
        raise RuntimeFault(codes.COMMAND_REFUSED, f"more than {MAX_INSTRUCTIONS_PER_CYCLE} instructions in one cycle")

    def _formula(self, index: int, buf: BufferState, ins: Instr, axis: int):
        """The controller's CONNECT callback: the compiled formula of the buffer's locals and the globals.

        A formula that fails (or gives a value that is not finite) stops the buffer that issued the
        CONNECT with the error and code, and raises on: the twin then holds the axis's RPOS and
        latches its CONNECT fault, which stops the robot.
        """
        f, L, manager = ins.fn2, buf.locals_, self

        def formula(apos: Any) -> float:
            try:
                value = float(f(manager.globals, L))
                if not math.isfinite(value):
                    raise ValueError(f"CONNECT RPOS({axis}) formula gave {value}")
            except _RUNTIME_ERRORS as exc:
                if buf.error is None:
                    manager._fail(index, buf, _runtime_error(exc), ins.line)
                raise
            return value

        return formula

    def _motion(self, ins: Instr, G: dict, L: dict) -> list[int] | None:
        command, switches, axis_fns, arg_fns = ins.data
        axes = [int(f(G, L)) for f in axis_fns]
        args = [float(f(G, L)) for f in arg_fns]
        ctl = self.controller
        if command == "ENABLE":
            ctl.enable(axes)
        elif command == "DISABLE":
            ctl.disable(axes, force=True)    # the controller's DISABLE: at once, in motion or not
        elif command == "PTP":
            velocity = None
            if "V" in switches:
                if len(args) != len(axes) + 1:
                    raise AcsplError(codes.ARGUMENT_MISSING, f"PTP/{switches.lower()} needs {len(axes)} position(s) "
                                     "and a velocity")
                velocity = args.pop()
            if len(args) != len(axes):
                raise AcsplError(codes.ARGUMENT_MISSING, f"PTP needs {len(axes)} position(s), got {len(args)}")
            ctl.move_axes(axes, args, relative="R" in switches, velocity=velocity)
            return axes if "E" in switches else None
        elif command == "JOG":
            velocity = args[0] if args else None
            if "D" in switches:      # JOG X, -  : the axis's VEL in that direction
                velocity = args[0] * float(ctl.axr[axes[0], E.VEL])
            ctl.jog(axes, velocity)
        elif command == "PATH":
            # PATH/t axes, interval_ms: points follow at that interval (default: one per cycle).
            ctl.path_begin(axes, args[0] * 1e-3 if args else ctl.cycle_time)
        elif command == "POINT":
            ctl.path_point(axes, args)
        elif command == "ENDS":
            ctl.path_end(axes)
        elif command == "HALT":
            ctl.halt()
        elif command == "KILL":
            ctl.kill()
        elif command == "FCLEAR":
            # The twin's faults latch robot-wide (the robot stops as one), so FCLEAR of any axis
            # clears them all; the motors stay disabled until ENABLE.
            ctl.clear_faults()
        return None

    def _sample_dc(self, now_ms: float) -> None:
        dc = self.dc
        if dc is None or now_ms + _TIME_EPS_MS < dc["next_ms"]:
            return
        k = dc["count"]
        try:
            for row, f in enumerate(dc["variables"]):
                dc["array"][row, k] = f(self.globals, dc["L"])
        except _RUNTIME_ERRORS as exc:
            self.dc = None
            index, buf, line = dc["buffer"]
            self._fail(index, buf, _runtime_error(exc), line)
            return
        dc["count"] = k + 1
        dc["next_ms"] = dc["next_ms"] + dc["period_ms"]
        if dc["count"] >= min(dc["n"], dc["array"].shape[1]):
            self.dc = None


@dataclass
class ImmediateResult:
    """What an immediate command left running: axes whose motion end a ``/e`` asks to wait for."""

    wait_axes: list[int]


def format_value(value: Any) -> str:
    """A value as the terminal prints it: integers without a decimal point, reals with up to 15
    significant digits, arrays a row per line with values separated by spaces."""
    if isinstance(value, np.ndarray):
        rows = value.reshape(1, -1) if value.ndim == 1 else value.reshape(value.shape[0], -1)
        return "\r".join(" ".join(format_value(v) for v in row) for row in rows)
    number = float(value)
    if number.is_integer() and abs(number) < 1e15:
        return str(int(number))
    return f"{number:.15g}"


def _first_refused(program: A.Program) -> tuple[str, A.Node] | None:
    """The first statement of a terminal line that only a program buffer may run."""
    def walk(statements) -> tuple[str, A.Node] | None:
        for stmt in statements:
            if type(stmt) in _NOT_IMMEDIATE:
                return _NOT_IMMEDIATE[type(stmt)], stmt
            for body in _bodies(stmt):
                found = walk(body)
                if found:
                    return found
        return None

    return walk(program.autoroutines) or walk(program.statements)


def _bodies(stmt: A.Stmt) -> list[tuple[A.Stmt, ...]]:
    if isinstance(stmt, (A.While, A.Loop, A.Block, A.On)):
        return [stmt.body]
    if isinstance(stmt, A.If):
        return [b for _, b, _ in stmt.branches] + [stmt.otherwise]
    return []


def _where_in_block(buf: BufferState, exc: BaseException) -> tuple[int, int] | tuple[()]:
    """(line, column) of the statement inside a BLOCK that raised, from the traceback; () elsewhere."""
    if buf.program is None or not 0 <= buf.pc < len(buf.program.instructions):
        return ()
    ins = buf.program.instructions[buf.pc]
    if ins.kind != "EXEC" or not isinstance(ins.data, dict) or ins.fn is None:
        return ()
    tb, found = exc.__traceback__, None
    while tb is not None:
        if tb.tb_frame.f_code is ins.fn.__code__:
            found = ins.data.get(tb.tb_lineno)
        tb = tb.tb_next
    return found or ()


_RUNTIME_ERRORS = (ZeroDivisionError, ValueError, OverflowError, IndexError, TypeError, HexabandError)


def _runtime_error(exc: Exception) -> AcsplError:
    if isinstance(exc, AcsplError):
        return exc
    if isinstance(exc, ZeroDivisionError):
        return RuntimeFault(codes.DIVISION_BY_ZERO, "division by zero")
    if isinstance(exc, IndexError):
        return RuntimeFault(codes.INDEX_OUT_OF_RANGE, str(exc))
    if isinstance(exc, InputError):
        return RuntimeFault(codes.BAD_ARGUMENT, str(exc))
    if isinstance(exc, (ValueError, OverflowError)):
        return RuntimeFault(codes.MATH_DOMAIN, str(exc))
    code = getattr(exc, "code", codes.COMMAND_REFUSED)
    if isinstance(exc, UnreachablePoseError):
        code = codes.COMMAND_REFUSED
    return RuntimeFault(int(code) if isinstance(code, int) else codes.COMMAND_REFUSED, getattr(exc, "detail", str(exc)))
