"""Program buffers: load, compile, start and stop ACSPL+ programs and run them with the controller's timing.

Each controller cycle every running buffer executes one source line — all statements that start on
it — and a BLOCK…END runs whole within one cycle. A backward jump ends the cycle. Autoroutines
(ON cond … RET) of a compiled buffer are checked every cycle and fire on the condition's rising edge.
A runtime error stops its buffer with a code; the controller and the other buffers go on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import HexabandError, InputError, UnreachablePoseError
from . import errors as codes
from . import ast as A
from .compiler import CompiledProgram, Instr, Symbols, compile_expression, compile_program
from .errors import AcsplError, RuntimeFault
from .parser import parse, parse_expression

if TYPE_CHECKING:
    from ..sim.controller import SimController

__all__ = ["ProgramManager", "BufferState", "ImmediateResult", "format_value"]

# Instructions a terminal line may not hold: they wait or jump, and a terminal line runs at once.
_NOT_IMMEDIATE = {"WAIT": "WAIT", "TILL": "TILL", "CALL": "CALL", "RET": "RET"}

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
    waiting_motion: list[int] | None = None
    in_routine: list[tuple[int, int]] = field(default_factory=list)   # (routine index, return pc)
    edges: list[bool] = field(default_factory=list)
    error: AcsplError | None = None
    line: int = 0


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
        buf.wake_ms, buf.till_deadline_ms, buf.waiting_motion, buf.in_routine = -math.inf, None, None, []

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
        expr = parse_expression(text)
        if isinstance(expr, A.Name) and not expr.indices:
            kind_dims = self.global_symbols.get(expr.name)
            if kind_dims is not None and kind_dims[1]:
                return format_value(self.globals[expr.name])
        fn = compile_expression(expr, Symbols(dict(self.global_symbols)), self._env())
        return format_value(fn(self.globals, {}))

    def immediate(self, text: str) -> "ImmediateResult":
        """Execute one terminal line at once (commands, assignments, declarations, motion).

        Lines that wait or jump back (WAIT, TILL, CALL, RET, WHILE, LOOP, GOTO back) are refused:
        they belong in a program buffer. ``PTP/e`` starts the motion; the result names the axes
        whose end the caller waits for before it replies.
        """
        symbols = Symbols(dict(self.global_symbols))
        program = compile_program(parse(text, None), symbols, self._env(), None, text)
        for k, ins in enumerate(program.instructions):
            backward = ins.kind == "JUMP" and ins.target <= k
            if ins.kind in _NOT_IMMEDIATE or backward:
                what = _NOT_IMMEDIATE.get(ins.kind, "a loop or backward GOTO")
                raise AcsplError(codes.COMMAND_REFUSED, f"{what} cannot run as an immediate command; "
                                 "load it into a program buffer", None, ins.line, ins.column)
        for name, (kind, dims) in program.new_globals.items():
            if name not in self.globals:
                self.globals[name] = _zero(kind, dims)
        self.global_symbols.update(program.new_globals)
        buf = BufferState(text=text, program=program, running=True,
                          locals_={n: _zero(k, d) for n, (k, d) in program.locals_.items()})
        try:
            self._line(-1, buf, self.controller.time * 1000.0)
        except AcsplError:
            raise
        except (ZeroDivisionError, ValueError, OverflowError, IndexError, TypeError, HexabandError) as exc:
            raise _runtime_error(exc) from exc
        return ImmediateResult(buf.waiting_motion or [])

    # ----- one controller cycle -----------------------------------------------------------------
    def cycle(self) -> None:
        """Run one line of every running buffer, fire autoroutines, sample program DC."""
        now_ms = self.controller.time * 1000.0
        for index, buf in enumerate(self.buffers):
            if buf.program is None:
                continue
            try:
                self._autoroutines(buf)
                if buf.running:
                    self._line(index, buf, now_ms)
            except AcsplError as exc:
                self._fail(index, buf, exc)
            except (ZeroDivisionError, ValueError, OverflowError, IndexError, TypeError, HexabandError) as exc:
                self._fail(index, buf, _runtime_error(exc))
        self._sample_dc()

    def _fail(self, index: int, buf: BufferState, exc: AcsplError) -> None:
        ins = buf.program.instructions[min(buf.pc, len(buf.program.instructions) - 1)]
        buf.error = exc.located(index, ins.line, ins.column)
        buf.running = False
        buf.in_routine = []

    def _autoroutines(self, buf: BufferState) -> None:
        G, L = self.globals, buf.locals_
        for k, (cond, start, _) in enumerate(buf.program.autoroutines):
            value = bool(cond(G, L))
            rising = value and not buf.edges[k]
            buf.edges[k] = value
            if rising and not any(r == k for r, _ in buf.in_routine):
                buf.in_routine.append((k, buf.pc if buf.running else -1))
                buf.pc = start
                buf.running = True
                buf.wake_ms, buf.till_deadline_ms, buf.waiting_motion = -math.inf, None, None

    def _line(self, index: int, buf: BufferState, now_ms: float) -> None:
        code = buf.program.instructions
        if buf.wake_ms > now_ms:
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
                if ins.fn(G, L):
                    buf.till_deadline_ms = None
                    buf.pc += 1
                    continue
                if ins.fn2 is not None:
                    if buf.till_deadline_ms is None:
                        buf.till_deadline_ms = now_ms + float(ins.fn2(G, L))
                    if now_ms >= buf.till_deadline_ms:
                        buf.till_deadline_ms = None
                        buf.pc += 1
                        continue
                return
            elif kind == "CALL":
                buf.stack.append(buf.pc + 1)
                buf.pc = ins.target
                return
            elif kind == "RET":
                if buf.in_routine and (not buf.stack or buf.in_routine[-1][1] >= 0 and ins is code[-1]
                                       or self._routine_end(buf, ins)):
                    _, resume = buf.in_routine.pop()
                    if resume < 0:
                        buf.running = False
                        return
                    buf.pc = resume
                    return
                if not buf.stack:
                    raise RuntimeFault(codes.RETURN_WITHOUT_CALL, "RET without CALL")
                buf.pc = buf.stack.pop()
                return
            elif kind == "STOP":
                buf.running = False
                if buf.in_routine:
                    buf.in_routine = []
                return
            elif kind == "STOPBUFFER":
                self.stop(int(ins.fn(G, L)))
                buf.pc += 1
            elif kind == "START":
                self.start(int(ins.fn(G, L)), ins.data)
                buf.pc += 1
            elif kind == "CONNECT":
                axis = int(ins.fn(G, L))
                formula = ins.fn2
                self.controller.connect_formula(axis, lambda apos, f=formula, L=L: f(self.globals, L))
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
                self.dc = {"array": store[array], "n": int(ins.fn(G, L)), "period_ms": float(ins.fn2(G, L)),
                           "variables": variables, "count": 0, "next_ms": now_ms, "L": L}
                buf.pc += 1
            elif kind == "STOPDC":
                self.dc = None
                buf.pc += 1
            else:
                raise RuntimeFault(codes.SYNTAX, f"unknown instruction {kind}")
        raise RuntimeFault(codes.COMMAND_REFUSED, f"more than {MAX_INSTRUCTIONS_PER_CYCLE} instructions in one cycle")

    @staticmethod
    def _routine_end(buf: BufferState, ins: Instr) -> bool:
        start = buf.program.autoroutines[buf.in_routine[-1][0]][1]
        return buf.pc >= start

    def _motion(self, ins: Instr, G: dict, L: dict) -> list[int] | None:
        command, switches, axis_fns, arg_fns = ins.data
        axes = [int(f(G, L)) for f in axis_fns]
        args = [float(f(G, L)) for f in arg_fns]
        ctl = self.controller
        if command == "ENABLE":
            ctl.enable(axes)
        elif command == "DISABLE":
            ctl.disable(axes)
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
            ctl.jog(axes, velocity)
        elif command == "HALT":
            ctl.halt()
        elif command == "KILL":
            ctl.kill()
        return None

    def _sample_dc(self) -> None:
        dc = self.dc
        if dc is None:
            return
        now_ms = self.controller.time * 1000.0
        if now_ms + 1e-9 < dc["next_ms"]:
            return
        k = dc["count"]
        for row, f in enumerate(dc["variables"]):
            dc["array"][row, k] = f(self.globals, dc["L"])
        dc["count"] = k + 1
        dc["next_ms"] = now_ms + dc["period_ms"]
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
    return RuntimeFault(int(code) if isinstance(code, int) else codes.COMMAND_REFUSED, str(exc))
