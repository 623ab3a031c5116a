"""A large program upload is compiled first in a child process, so a hostile one costs the server nothing.

Compiling is pure and bounded (``hexaband.acspl.limits``), but it runs on the interpreter that also
serves the other clients and paces the twin: a 400 kB program of deep sums takes seconds of it.
A program of ``TRIAL_CHARS`` characters or more is therefore compiled first by a child process with
its own twin of the same robot and the server's declared globals; a program that does not compile
there (a syntax error, ``?1025``, an undeclared variable, …) is refused with that error and never
compiled by the server. One that compiles is compiled again by the server to be installed (the
compiled functions cannot cross processes), so only programs that load pay twice. The child starts
with the first large upload; when it cannot run, or does not answer within the compile's own wall
bound and a margin, the server compiles the program itself as before.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import threading
import time
from typing import Any

from ..acspl import errors as codes
from ..acspl.errors import CompileError
from ..acspl.limits import COMPILE_WALL_SECONDS, Deadline

__all__ = ["TrialCompiler", "TRIAL_CHARS"]

TRIAL_CHARS = 20_000          # characters from which an upload is compiled by the child first
START_S = 60.0                # s the child may take to start (it imports hexaband and builds a twin)
MARGIN_S = 5.0                # s beyond the compile's wall bound before the server stops waiting


def _child(conn: Any, robot: Any) -> None:
    """The child's loop: (buffer, text, globals) in, None or the compile error's fields out."""
    from ..acspl.errors import AcsplError
    from ..sim.controller import SimController

    programs = SimController(robot, realtime=False).programs
    conn.send("ready")
    while True:
        try:
            message = conn.recv()
        except EOFError:
            return
        if message is None:
            return
        buffer, text, declared, wall = message
        programs.global_symbols = dict(declared)
        try:
            programs.compile(buffer, text, Deadline(buffer=buffer, wall_seconds=wall))
            conn.send(None)
        except AcsplError as exc:
            conn.send((exc.code, exc.detail, exc.buffer, exc.line, exc.column))
        except Exception as exc:   # noqa: BLE001 - any other failure: the server compiles itself
            conn.send(("internal", f"{type(exc).__name__}: {exc}"))


class TrialCompiler:
    """The child process that compiles large uploads first (started on first use).

    Parameters
    ----------
    robot : Robot
        The served twin's robot (its memory table decides what a program may name).
    """

    def __init__(self, robot: Any):
        self.robot = robot
        self._lock = threading.Lock()
        self._process: Any = None
        self._conn: Any = None

    def warm(self) -> None:
        """Start the child in the background now (an upload has begun), so that it is ready by its end."""
        threading.Thread(target=self._warm, name="hexaband-trial-start", daemon=True).start()

    def _warm(self) -> None:
        with self._lock:
            self._started()

    def check(self, buffer: int, text: str, declared: dict) -> CompileError | None:
        """The error the program meets when compiled with the globals ``declared``, or None when it
        compiles (or the child cannot tell: then the server compiles it itself). The compile's wall
        bound counts from this call, the child's start included."""
        if len(text) < TRIAL_CHARS:
            return None
        asked = time.monotonic()
        with self._lock:
            if not self._started():
                return None
            try:
                wall = max(COMPILE_WALL_SECONDS - (time.monotonic() - asked), 0.0)
                self._conn.send((buffer, text, declared, wall))
                if not self._conn.poll(COMPILE_WALL_SECONDS + MARGIN_S):
                    self._stop_child()
                    return None
                answer = self._conn.recv()
            except (OSError, EOFError, ValueError):
                self._stop_child()
                return None
        if answer is None or answer[0] == "internal":
            return None
        code, detail, where, line, column = answer
        return CompileError(int(code) if code else codes.COMMAND_REFUSED, detail, where, line, column)

    def close(self) -> None:
        with self._lock:
            self._stop_child()

    def _started(self) -> bool:
        if self._process is not None and self._process.is_alive():
            return True
        self._stop_child()
        context = multiprocessing.get_context("spawn")
        parent, child = context.Pipe()
        process = context.Process(target=_child, args=(child, self.robot), name="hexaband-trial-compile",
                                  daemon=True)
        try:
            process.start()
            child.close()
            if not parent.poll(START_S) or parent.recv() != "ready":
                raise OSError("the trial compiler did not start")
        except (OSError, EOFError):
            process.kill()
            parent.close()
            return False
        self._process, self._conn = process, parent
        return True

    def _stop_child(self) -> None:
        process, conn, self._process, self._conn = self._process, self._conn, None, None
        if conn is not None:
            with contextlib.suppress(OSError, ValueError):    # the child may be gone already: kill below
                conn.send(None)
            conn.close()
        if process is not None:
            process.join(timeout=1.0)
            if process.is_alive():
                process.kill()
                process.join(timeout=1.0)
