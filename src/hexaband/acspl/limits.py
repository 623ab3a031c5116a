"""Bounds on compiling a program: its size and the time compilation may take.

A program is refused before any work when it is larger than ``MAX_PROGRAM_CHARS`` characters or
``MAX_PROGRAM_LINES`` lines (``?1024``), and compilation stops with ``?1025`` once it has used
``COMPILE_SECONDS`` of CPU time of its thread. Both make compiling a bounded, pure step: text in,
compiled program or error out, whatever the text.
"""

from __future__ import annotations

import time

from . import errors as codes
from .errors import CompileError

__all__ = ["MAX_PROGRAM_CHARS", "MAX_PROGRAM_LINES", "COMPILE_SECONDS", "Deadline", "check_size"]

MAX_PROGRAM_CHARS = 500_000     # characters of one program (a controller buffer holds less)
MAX_PROGRAM_LINES = 20_000      # lines of one program
COMPILE_SECONDS = 5.0           # s of CPU time to lex, parse and compile one program (20 000 short lines: ≈ 3 s)


def check_size(text: str, buffer: int | None = None) -> None:
    """Refuse a program text over the size limits with ``?1024``."""
    if len(text) > MAX_PROGRAM_CHARS:
        raise CompileError(codes.PROGRAM_TOO_LARGE, f"program of {len(text)} characters; at most "
                           f"{MAX_PROGRAM_CHARS}", buffer)
    lines = text.count("\n") + 1
    if lines > MAX_PROGRAM_LINES:
        raise CompileError(codes.PROGRAM_TOO_LARGE, f"program of {lines} lines; at most {MAX_PROGRAM_LINES}",
                           buffer)


class Deadline:
    """The CPU time left to compile one program (the calling thread's own time, so that a busy
    machine or other threads holding the interpreter do not count against it).

    Parameters
    ----------
    seconds : float, optional
        CPU time allowed, s; default ``COMPILE_SECONDS``.
    buffer : int or None
        Named in the error.
    """

    def __init__(self, seconds: float | None = None, buffer: int | None = None):
        self.seconds = COMPILE_SECONDS if seconds is None else seconds
        self.buffer = buffer
        self.end = time.thread_time() + self.seconds

    def check(self, line: int = 0, column: int = 0) -> None:
        """Raise ``?1025`` at (line, column) once the time is spent."""
        if time.thread_time() > self.end:
            raise CompileError(codes.COMPILE_TIME_LIMIT, f"compilation stopped after {self.seconds:g} s of CPU "
                               "time; split the program or simplify its statements", self.buffer, line, column)
