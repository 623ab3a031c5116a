"""Program buffers: load, compile, start and stop ACSPL+ programs and run them with the controller's timing.

Each controller cycle every running buffer executes one source line — all statements that start on
it — and a BLOCK…END runs whole within one cycle. A backward jump ends the cycle. A line that waits
(WAIT n, TILL, PTP/e) resumes with the next line in the cycle where its wait ends: ``T0 = TIME;
WAIT 10`` then ``T1 = TIME`` gives T1 − T0 = 10; a TILL already true costs its line's cycle only.

Autoroutines (ON cond … RET) of a compiled buffer are checked every cycle, also while it does not
run, and fire on the condition's rising edge (the condition counts as false at load), one at a time
per buffer; RET restores what they interrupted, waits included.

Each buffer has an instruction budget per cycle (``compiler.CYCLE_BUDGET`` operations, its lines,
BLOCK bodies and loop turns together); a buffer that spends it stops with
``?3045`` and the cycle goes on; a CALL nested deeper than ``MAX_CALL_DEPTH`` stops it with ``?3046``.
So no program can hold the controller: STOP, KILL, queries and the
other buffers are served in the same cycle.

Loading is two steps so that the slow one may run outside the twin's lock: :meth:`ProgramManager.compile`
(pure: text → :class:`LoadedProgram`, bounded in size and CPU time) and :meth:`ProgramManager.install`
(quick: checks the globals still agree, then replaces the buffer). :meth:`ProgramManager.load` does both.

A runtime error — in a line, a BLOCK (reported at the statement inside it), an autoroutine
condition, a CONNECT formula or a DC variable — stops its buffer with a code and line; the
controller and the other buffers go on. A failing CONNECT formula also latches the twin's CONNECT
fault on its axis (RPOS holds, the robot stops), as any fault does.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ...acspl import ast as A
from ...acspl import errors as codes
from ...acspl.commands import COMMANDS
from ...acspl.errors import AcsplError, CompileError, RuntimeFault
from ...acspl.format import format_value
from ...acspl.limits import Deadline, no_collection
from ...acspl.parser import RULES, STATEMENTS, parse, parse_expression
from ...control import codes as B
from ...errors import HexabandError, InputError, UnreachablePoseError
from .compiler import CYCLE_BUDGET, CompiledProgram, Instr, Symbols, _over_budget, compile_expression, compile_program
from .memory import TwinMemory
from .native import NativeBlock, compile_now
from .variables import Slots, Variables

if TYPE_CHECKING:
    from ..controller import SimController

__all__ = ["ProgramManager", "BufferState", "ImmediateResult", "LoadedProgram"]


BUFFERS = 10
MAX_CALL_DEPTH = 100         # hexaband: CALLs one buffer may nest (its return stack); one more stops it with ?3046
# A statement's keyword by its node, for the messages (terminal lines may not hold every kind).
_KEYWORD = {entry.node: word for word, entry in STATEMENTS.items()}

QUERY_CACHE_SIZE = 1024      # compiled terminal queries (and lines) kept by their text
DISPLAY_LINES = 1000         # DISP lines kept (hexaband)


@dataclass
class BufferState:
    """One program buffer."""

    text: str = ""
    program: CompiledProgram | None = None
    locals_: Variables = field(default_factory=Variables)
    running: bool = False
    pc: int = 0
    stack: list[int] = field(default_factory=list)
    wake_ms: float = -math.inf
    till_deadline_ms: float | None = None
    tilling: bool = False                 # a TILL is waiting (it was false at least once)
    waiting_motion: list[int] | None = None
    network: bool = False                 # loaded from the network: its writes pass the WriteGuard as such
    in_routine: list["_Interrupted"] = field(default_factory=list)   # the autoroutine running, if any
    edges: list[bool] = field(default_factory=list)
    error: AcsplError | None = None
    line: int = 0
    cycle_line: int = 0                   # the source line this cycle runs
    block: int = 0                        # BLOCK depth of the present instruction


@dataclass(frozen=True)
class LoadedProgram:
    """A compiled program ready to be installed in its buffer (see :meth:`ProgramManager.compile`)."""

    buffer: int
    program: CompiledProgram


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


def _locals(program: CompiledProgram) -> Variables:
    """A fresh set of a program's local variables, all zero."""
    variables = Variables(program.local_slots)
    for name, (kind, dims) in program.locals_.items():
        variables.declare(name, kind, dims)
    return variables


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
        self.memory = TwinMemory(controller)
        self.buffers = [BufferState() for _ in range(buffers)]
        self._loaded: list[tuple[int, BufferState]] = []     # (index, buffer) of those holding a program
        self.global_symbols: dict[str, tuple[str, tuple[int, ...]]] = {}
        self.globals = Variables(Slots())
        # Running data collections by key: the axis of a DC/s, -1 for a plain DC (several at once,
        # each with its own array, as the controller runs one per axis).
        self.dcs: dict[int, dict[str, Any]] = {}
        # Lines of DISP, oldest first (the controller's display channel; the last DISPLAY_LINES kept).
        self.display: deque[str] = deque(maxlen=DISPLAY_LINES)
        self._compiled: dict[str, tuple[dict, Any]] = {}       # queries by their text
        self._immediate: dict[str, tuple[dict, Any]] = {}      # terminal lines by their text

    # ----- buffers ------------------------------------------------------------------------------
    def _buffer(self, index: int) -> BufferState:
        if not isinstance(index, (int, np.integer)) or not 0 <= int(index) < len(self.buffers):
            raise InputError(f"buffer {index!r} not known; buffers are 0..{len(self.buffers) - 1}")
        return self.buffers[int(index)]

    def compile(self, index: int, text: str, deadline: Deadline | None = None) -> LoadedProgram:
        """Compile a program for a buffer without touching the controller: a pure, bounded step.

        It reads a copy of the declared globals and nothing else that changes, so a server calls it
        outside the twin's lock (the twin and other clients go on meanwhile) and then
        :meth:`install` under the lock::

            loaded = programs.compile(buffer, text)      # slow: no lock held
            with lock:
                programs.install(loaded)                 # quick

        Raises
        ------
        CompileError
            With code, buffer, line and column; ``?1024`` for a text over the size limits and
            ``?1025`` for one that takes more than ``COMPILE_SECONDS`` of CPU time
            (``hexaband.acspl.limits``).
        """
        self._buffer(index)
        deadline = deadline or Deadline(buffer=index)
        failure = None
        with no_collection():
            try:
                program = compile_program(parse(text, index, deadline), self._symbols(), self.memory, index,
                                          text, deadline)
            except AcsplError as exc:
                # A copy without the traceback, so the tokens and the tree go now, still uncollected.
                failure = exc.located()
        if failure is not None:
            raise failure
        return LoadedProgram(int(index), program)

    def install(self, loaded: LoadedProgram) -> None:
        """Put a compiled program into its buffer and declare its globals.

        Refused (``?3100``) while the buffer runs; ``?1022`` if another program declared one of its
        globals differently since it was compiled. Nothing changes on a refusal.
        """
        index, program = loaded.buffer, loaded.program
        buf = self._buffer(index)
        if buf.running:
            raise AcsplError(codes.COMMAND_REFUSED, "buffer is running; stop it first", index)
        for name, kind_dims in program.new_globals.items():
            known = self.global_symbols.get(name)
            if known is not None and known != kind_dims:
                raise CompileError(codes.DUPLICATE_NAME, f"{name} was declared meanwhile as {known[0]}"
                                   f"{''.join(f'({d})' for d in known[1])}; load the program again", index)
        self._declare(program.new_globals)
        # A program installed while a network command runs came from the network (``WriteGuard``).
        self.buffers[index] = BufferState(text=program.text, program=program, locals_=_locals(program),
                                          edges=[False] * len(program.autoroutines),
                                          network=self.controller.write_guard.network)
        self._loaded = [(k, b) for k, b in enumerate(self.buffers) if b.program is not None]

    def load(self, index: int, text: str) -> None:
        """Replace a buffer's program and compile it (its globals are declared on success); the
        same as :meth:`compile` then :meth:`install`."""
        buf = self._buffer(index)
        if buf.running:
            raise AcsplError(codes.COMMAND_REFUSED, "buffer is running; stop it first", index)
        self.install(self.compile(index, text))

    def _symbols(self) -> Symbols:
        """What compiling needs of the globals: a copy of their declarations and their slot table."""
        return Symbols(dict(self.global_symbols), global_slots=self.globals.slots)

    def _declare(self, new_globals: dict[str, tuple[str, tuple[int, ...]]]) -> None:
        for name, (kind, dims) in new_globals.items():
            self.globals.declare(name, kind, dims)
        self.global_symbols.update(new_globals)

    def native_blocks(self, index: int) -> list[NativeBlock]:
        """The BLOCKs of a buffer's program that have a native function (:mod:`.native`)."""
        program = self._buffer(index).program
        return [ins.native for ins in program.instructions if ins.native is not None] if program else []

    def compile_native(self, index: int, timeout: float | None = None) -> bool:
        """Build (or load from the cache) the native functions of a buffer's BLOCKs now, not after
        ``native.HOT_CALLS`` runs, and wait up to ``timeout`` s; True when all of them run natively."""
        return compile_now(self.native_blocks(index), timeout)

    def listing(self, index: int) -> str:
        """The program text of a buffer."""
        return self._buffer(index).text

    def start(self, index: int, label: str | None = None) -> None:
        """Start a compiled buffer at its first line or at a label."""
        buf = self._buffer(index)
        if buf.program is None:
            raise AcsplError(codes.COMMAND_REFUSED, "buffer holds no compiled program", index)
        pc = 0
        if label is not None and label.isdigit():
            pc = self._line_start(buf.program, int(label), index)
        elif label is not None:
            label = label.upper()
            if label not in buf.program.labels:
                raise AcsplError(codes.UNKNOWN_LABEL, f"label {label} is not defined", index)
            pc = buf.program.labels[label]
        buf.running, buf.pc, buf.stack, buf.error = True, pc, [], None
        buf.wake_ms, buf.till_deadline_ms, buf.tilling, buf.waiting_motion = -math.inf, None, False, None
        buf.in_routine = []

    @staticmethod
    def _line_start(program: CompiledProgram, line: int, index: int) -> int:
        """The first instruction at or after source line ``line`` (``START buffer, line``)."""
        for pc, ins in enumerate(program.instructions):
            if ins.line >= line:
                return pc
        raise AcsplError(codes.UNKNOWN_LABEL, f"line {line} is beyond the program's last line", index)

    def stop(self, index: int) -> None:
        """Stop a buffer (its autoroutines stay armed while it is compiled)."""
        buf = self._buffer(index)
        buf.running = False
        buf.in_routine = []

    def running(self, index: int) -> bool:
        return self._buffer(index).running

    def state_bits(self, index: int) -> int:
        """PST(index): #COMPILED while the buffer holds a program, #RUN while it runs, #AUTO while one
        of its autoroutines runs (bits of ACSC.h)."""
        buf = self._buffer(index)
        return ((B.PST_COMPILED if buf.program is not None else 0) | (B.PST_RUN if buf.running else 0)
                | (B.PST_AUTO if buf.in_routine else 0))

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
        """True while any buffer runs, has armed autoroutines, or a DC from a program runs (asked every
        cycle: a plain loop, quicker than a generator)."""
        if self.dcs:
            return True
        for b in self.buffers:
            if b.running or (b.program is not None and b.program.autoroutines):
                return True
        return False

    # ----- terminal commands --------------------------------------------------------------------
    def query(self, text: str) -> str:
        """The value of a terminal query ``?expr`` (text without the ``?``), formatted as the reply.

        A bare array name gives all its elements, one row per line.
        """
        return format_value(self.read(text))

    def read(self, text: str) -> "int | float | np.ndarray":
        """The value of an ACSPL+ expression: a variable (``RPOS(0)``, ``X_APOS``, ``MST(0).#MOVE``,
        a global or one of its elements) in user units, an int where the expression is INT; a bare
        array name gives a copy of the array."""
        fn = self._query_function(text)
        if fn is None:
            return self.globals[text.strip().upper()].copy()
        try:
            value = fn(self.globals, {})
        except _RUNTIME_ERRORS as exc:
            raise _runtime_error(exc) from exc
        # An INT (a GLOBAL INT, an integer expression) stays an int, as the terminal shows it.
        return int(value) if isinstance(value, (int, np.integer)) and not isinstance(value, bool) else float(value)

    def _query_function(self, text: str) -> Any:
        """The compiled function of a query's expression (None for a bare array name: its copy is the
        value). Compiled queries are kept by their text (a poll repeats the same few), valid while the
        declared globals stay as they were."""
        cached = self._compiled.get(text)
        if cached is not None and cached[0] == self.global_symbols:
            return cached[1]
        symbols = dict(self.global_symbols)
        expr = parse_expression(text)
        if isinstance(expr, A.Name) and not expr.indices:
            kind_dims = symbols.get(expr.name)
            if kind_dims is not None and kind_dims[1]:
                return None
        fn = compile_expression(expr, self._symbols(), self.memory)
        if len(self._compiled) >= QUERY_CACHE_SIZE:
            self._compiled.clear()
        self._compiled[text] = (symbols, fn)
        return fn

    def prepare(self, line: str) -> None:
        """Compile a terminal line (``?expr`` or a command) into the caches without running it, so that
        its run under the twin's lock finds it compiled: the server calls this outside the lock. Pure
        apart from the caches; a line that declares globals is left to its run, and one that does
        not compile is kept with its error, which the run raises without compiling it again."""
        text = line.strip()
        try:
            if text.startswith("?"):
                self._query_function(text[1:])
            elif text and text not in self._immediate:
                self._compile_line(text, declare=False)
        except HexabandError:
            return       # a query's error (not kept: queries are short) comes again from its run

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
        cached = self._immediate.get(text)
        program = cached[1] if cached is not None and cached[0] == self.global_symbols else self._compile_line(text)
        if isinstance(program, AcsplError):
            raise program.located()         # a fresh copy: the kept one gathers no tracebacks
        buf = BufferState(text=text, program=program, running=True, locals_=_locals(program))
        now_ms = self.memory.now_ms()
        self.memory.budget[0] = CYCLE_BUDGET
        try:
            # Only forward jumps: every line runs once, and the last instruction ends the program.
            while buf.running and buf.waiting_motion is None:
                self._line(-1, buf, now_ms)
        except _RUNTIME_ERRORS as exc:
            raise _runtime_error(exc) from exc
        return ImmediateResult(buf.waiting_motion or [])

    def _compile_line(self, text: str, declare: bool = True) -> Any:
        """Compile and check a terminal line, declare its globals; a line that declares nothing is
        kept by its text (a client repeats the same few commands), valid while the globals stay, and
        so is a line that does not compile, with its error. ``declare=False`` (:meth:`prepare`) leaves
        a line that declares globals uncompiled."""
        symbols = dict(self.global_symbols)
        try:
            with no_collection():
                return self._checked_line(text, declare)
        except AcsplError as exc:
            if len(self._immediate) >= QUERY_CACHE_SIZE:
                self._immediate.clear()
            self._immediate[text] = (symbols, exc)
            raise

    def _checked_line(self, text: str, declare: bool) -> Any:
        tree = parse(text, None)
        if not declare and any(isinstance(stmt, A.Declare) for stmt in A.statements(tree.statements)):
            return None                      # declarations take effect when the line runs, under the lock
        refused = _first_refused(tree)
        if refused is not None:
            what, node = refused
            raise AcsplError(codes.COMMAND_REFUSED, f"{what} cannot run as an immediate command; "
                             "load it into a program buffer", None, node.line, node.column)
        program = compile_program(tree, self._symbols(), self.memory, None, text)
        for k, ins in enumerate(program.instructions):
            if ins.kind == "JUMP" and ins.target <= k:
                raise AcsplError(codes.COMMAND_REFUSED, "a backward GOTO cannot run as an immediate command; "
                                 "load it into a program buffer", None, ins.line, ins.column)
            waits = ins.kind == "MOTION" and "E" in ins.data[1]
            if waits and any(later.kind not in ("NOP", "STOP") for later in program.instructions[k + 1:]):
                raise AcsplError(codes.COMMAND_REFUSED, "PTP/e waits for the motion end: it must end a terminal "
                                 "line", None, ins.line, ins.column)
        self._declare(program.new_globals)
        if not program.new_globals:
            if len(self._immediate) >= QUERY_CACHE_SIZE:
                self._immediate.clear()
            self._immediate[text] = (dict(self.global_symbols), program)
        return program

    # ----- one controller cycle -----------------------------------------------------------------
    def cycle(self) -> None:
        """Run one line of every running buffer, fire autoroutines, sample program DC."""
        now_ms = self.memory.now_ms()
        budget = self.memory.budget
        guard = self.controller.write_guard
        outer = guard.network               # a network command may run cycles (it stays one)
        for index, buf in self._loaded:
            budget[0] = CYCLE_BUDGET        # each buffer its own budget, spent by all it runs this cycle
            guard.network = buf.network     # its writes are checked as their origin's
            try:
                if buf.program.autoroutines:
                    self._autoroutines(index, buf)
                if buf.running:
                    self._line(index, buf, now_ms)
            except _RUNTIME_ERRORS as exc:
                self._fail(index, buf, _runtime_error(exc), *_where_in_block(buf, exc))
        guard.network = outer
        if self.dcs:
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
        """Run the buffer's present line (a BLOCK whole) or go on waiting, within its budget.

        The core kinds — straight code, conditional and plain jumps, BLOCK bounds — run inline (this
        is the hot path: a ``WHILE 1; BLOCK … END; END`` cycle is five of them); every other kind is
        one entry of ``_STEP``.
        """
        code = buf.program.instructions
        if buf.wake_ms > now_ms + _TIME_EPS_MS:
            return
        if buf.waiting_motion is not None:
            if any(self.controller.axis_moving(a) for a in buf.waiting_motion):
                return
            buf.waiting_motion = None
        budget, G, L = self.memory.budget, self.globals, buf.locals_
        pc, left = buf.pc, budget[0]           # the budget as a local count, shared with BLOCK functions
        line, block, executed = code[pc].line, 0, buf.line
        try:
            while True:
                ins = code[pc]
                if ins.line != line:
                    if block == 0:
                        return
                    line = ins.line
                executed = ins.line
                left -= ins.cost
                if left < 0:
                    _over_budget()
                kind = ins.kind
                if kind == "EXEC":
                    budget[0] = left
                    ins.fn(G, L)
                    left = budget[0]
                    pc += 1
                elif kind == "JUMPF":
                    pc = pc + 1 if ins.fn(G, L) else ins.target
                elif kind == "JUMP":
                    backward = ins.target <= pc
                    pc = ins.target
                    if backward and block == 0:       # a backward jump ends the cycle, except inside BLOCK
                        return
                elif kind == "BLOCK":
                    block += 1
                    pc += 1
                elif kind == "ENDBLOCK":
                    block -= 1
                    line = ins.line
                    pc += 1
                else:
                    buf.pc, buf.cycle_line, buf.block, budget[0] = pc, line, block, left
                    done = _STEP[kind](self, index, buf, ins, now_ms)
                    pc, line, block, left = buf.pc, buf.cycle_line, buf.block, budget[0]
                    if done:
                        return
        finally:
            budget[0] = left
            buf.line = executed
            if buf.program is not None and buf.program.instructions is code:
                buf.pc = pc

    # ----- one step per instruction kind (the table _STEP below); True ends the buffer's cycle ----------
    def _nop(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        buf.pc += 1
        return False

    def _wait(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        buf.wake_ms = now_ms + float(ins.fn(self.globals, buf.locals_))
        buf.pc += 1
        return True

    def _till(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        resumed = buf.tilling
        done = bool(ins.fn(self.globals, buf.locals_))
        if not done and ins.fn2 is not None:
            if buf.till_deadline_ms is None:
                buf.till_deadline_ms = now_ms + float(ins.fn2(self.globals, buf.locals_))
            done = now_ms >= buf.till_deadline_ms - _TIME_EPS_MS
        if not done:
            buf.tilling = True
            return True
        buf.tilling, buf.till_deadline_ms = False, None
        buf.pc += 1
        if resumed:
            buf.cycle_line = buf.program.instructions[buf.pc].line   # the wait ended: the next line runs now
        return False

    def _call(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        if len(buf.stack) >= MAX_CALL_DEPTH:
            raise RuntimeFault(codes.CALL_TOO_DEEP, f"CALL nested deeper than {MAX_CALL_DEPTH} (a routine that "
                               "calls itself without returning?)")
        buf.stack.append(buf.pc + 1)
        buf.pc = ins.target
        return True

    def _ret(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        if buf.in_routine and len(buf.stack) <= buf.in_routine[-1].depth:
            self._return_from_routine(buf)
            return True
        if not buf.stack:
            raise RuntimeFault(codes.RETURN_WITHOUT_CALL, "RET without CALL")
        buf.pc = buf.stack.pop()
        return True

    def _end(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        buf.running = False
        buf.in_routine = []
        return True

    def _stop_buffer(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        self.stop(int(ins.fn(self.globals, buf.locals_)))
        buf.pc += 1
        return not buf.running

    def _start_buffer(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        number = int(ins.fn(self.globals, buf.locals_))
        self.start(number, ins.data)
        if self._buffer(number) is buf:          # START of its own buffer: it begins again next cycle
            return True
        buf.pc += 1
        return False

    def _connect(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        axis = int(ins.fn(self.globals, buf.locals_))
        self.controller.connect_formula(axis, self._formula(index, buf, ins, axis))
        buf.pc += 1
        return False

    def _depends(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        G, L = self.globals, buf.locals_
        self.controller.set_depends(int(ins.fn(G, L)), [int(f(G, L)) for f in ins.data])
        buf.pc += 1
        return False

    def _motion_step(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        wait = self._motion(ins, self.globals, buf.locals_)
        buf.pc += 1
        if wait:
            buf.waiting_motion = wait
            return True
        return False

    def _dc(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        G, L = self.globals, buf.locals_
        where, array, variables, axis_fn, held = ins.data
        store = G if where == "G" else L
        n, period = int(ins.fn(G, L)), float(ins.fn2(G, L))
        if n < 1 or not period >= 1.0:
            raise RuntimeFault(codes.BAD_ARGUMENT, f"DC needs n ≥ 1 samples and a period ≥ 1 ms, got {n} and {period:g}")
        key = -1 if axis_fn is None else _dc_axis(axis_fn(G, L))
        self.dcs[key] = {"array": store[array], "n": n, "period_ms": period, "variables": variables, "count": 0,
                         "next_ms": math.inf if held else now_ms, "L": L, "buffer": (index, buf, ins.line)}
        buf.pc += 1
        return False

    def _stop_dc(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        if ins.fn is None:
            self.dcs.clear()
        else:
            self.dcs.pop(_dc_axis(ins.fn(self.globals, buf.locals_)), None)
        buf.pc += 1
        return False

    def release_dcs(self, axes: list[int]) -> None:
        """``GO axes``: the held (DC/sw) data collections of these axes start now."""
        now_ms = self.memory.now_ms()
        for axis in axes:
            dc = self.dcs.get(axis)
            if dc is not None and dc["next_ms"] == math.inf:
                dc["next_ms"] = now_ms

    def _disp(self, index: int, buf: BufferState, ins: Instr, now_ms: float) -> bool:
        G, L = self.globals, buf.locals_
        self.display.append(" ".join(item if isinstance(item, str) else format_value(float(item(G, L)))
                                     for item in ins.data))
        buf.pc += 1
        return False

    def _formula(self, index: int, buf: BufferState, ins: Instr, axis: int):
        """The controller's CONNECT callback: the compiled formula bound to the globals and the buffer's locals.

        A formula that fails (or gives a value that is not finite) makes the controller hold the axis's
        RPOS and latch its CONNECT fault, which stops the robot; it then calls ``formula.failed``, which
        stops the buffer that issued the CONNECT with the error and code.
        """
        formula = ins.fn2(self.globals, buf.locals_)

        def failed(exc: Exception) -> None:
            if buf.error is None and isinstance(exc, _RUNTIME_ERRORS):
                self._fail(index, buf, _runtime_error(exc), ins.line)

        formula.failed = failed
        return formula

    def _motion(self, ins: Instr, G: dict, L: dict) -> list[int] | None:
        """A command statement: its entry of ``acspl.commands.COMMANDS`` on this controller."""
        command, switches, axis_fns, arg_fns = ins.data
        axes = [int(f(G, L)) for f in axis_fns]
        args = [float(f(G, L)) for f in arg_fns]
        return COMMANDS[command].execute(self.controller, axes, args, switches)

    def _sample_dc(self, now_ms: float) -> None:
        for key, dc in list(self.dcs.items()):
            if now_ms + _TIME_EPS_MS < dc["next_ms"]:
                continue
            k = dc["count"]
            try:
                for row, f in enumerate(dc["variables"]):
                    dc["array"][row, k] = f(self.globals, dc["L"])
            except _RUNTIME_ERRORS as exc:
                del self.dcs[key]
                index, buf, line = dc["buffer"]
                self._fail(index, buf, _runtime_error(exc), line)
                continue
            dc["count"] = k + 1
            dc["next_ms"] = dc["next_ms"] + dc["period_ms"]
            if dc["count"] >= min(dc["n"], dc["array"].shape[1]):
                del self.dcs[key]


# Instruction kind → its step, beside the core kinds that ``_line`` runs inline (EXEC, JUMPF, JUMP,
# BLOCK, ENDBLOCK). A new kind is one entry here and its lowering in the compiler's table.
_STEP = {"NOP": ProgramManager._nop, "WAIT": ProgramManager._wait, "TILL": ProgramManager._till, "CALL": ProgramManager._call,
         "RET": ProgramManager._ret, "STOP": ProgramManager._end, "STOPBUFFER": ProgramManager._stop_buffer,
         "START": ProgramManager._start_buffer, "CONNECT": ProgramManager._connect,
         "DEPENDS": ProgramManager._depends, "MOTION": ProgramManager._motion_step, "DC": ProgramManager._dc,
         "STOPDC": ProgramManager._stop_dc, "DISP": ProgramManager._disp}


@dataclass
class ImmediateResult:
    """What an immediate command left running: axes whose motion end a ``/e`` asks to wait for."""

    wait_axes: list[int]


def _dc_axis(value: float) -> int:
    axis = int(value)
    if not 0 <= axis <= 7:
        raise RuntimeFault(codes.BAD_ARGUMENT, f"DC/s axis {value:g}: give an axis 0..7")
    return axis


def _first_refused(program: A.Program) -> tuple[str, A.Node] | None:
    """The first statement of a terminal line that only a program buffer may run."""
    def walk(statements) -> tuple[str, A.Node] | None:
        for stmt in statements:
            if not RULES[type(stmt)].immediate:
                return _KEYWORD[type(stmt)], stmt
            for body in A.bodies(stmt):
                found = walk(body)
                if found:
                    return found
        return None

    return walk(program.autoroutines) or walk(program.statements)


def _where_in_block(buf: BufferState, exc: BaseException) -> tuple[int, int] | tuple[()]:
    """(line, column) of the statement inside a BLOCK that raised, from the traceback; () elsewhere."""
    if buf.program is None or not 0 <= buf.pc < len(buf.program.instructions):
        return ()
    ins = buf.program.instructions[buf.pc]
    if ins.kind != "EXEC" or not isinstance(ins.data, dict) or ins.fn is None:
        return ()
    code = (ins.native.python if ins.native is not None else ins.fn).__code__
    tb, found = exc.__traceback__, None
    while tb is not None:
        if tb.tb_frame.f_code is code:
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
