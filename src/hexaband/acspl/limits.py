"""Bounds on compiling a program: its size, the nesting of its expressions and the time compilation
may take.

A program is refused before any work when it is larger than ``MAX_PROGRAM_CHARS`` characters or
``MAX_PROGRAM_LINES`` lines (``?1024``); blocks and expressions nested deeper than ``MAX_NESTING``
levels (blocks, parentheses, calls, indices and signs together), or an expression whose tree is deeper than ``MAX_EXPRESSION_DEPTH``
operations (a chain of 700 sums is 700 deep), is refused with ``?1026`` where the parser meets it;
and compilation stops with ``?1025`` once it has used ``COMPILE_SECONDS`` of CPU time of its thread,
checked inside lexing, parsing and code generation. Together they make compiling a bounded, pure
step — text in, compiled program or error out, whatever the text — that never reaches Python's own
recursion limit.
"""

from __future__ import annotations

import gc
import sys
import threading
import time
from contextlib import contextmanager
from typing import Iterator

from . import ast as A
from . import errors as codes
from .errors import CompileError

__all__ = ["MAX_PROGRAM_CHARS", "MAX_PROGRAM_LINES", "COMPILE_SECONDS", "MAX_NESTING", "MAX_EXPRESSION_DEPTH",
           "Deadline", "check_size", "check_depth", "nesting_error", "no_collection"]

MAX_PROGRAM_CHARS = 500_000     # characters of one program (a controller buffer holds less)
MAX_PROGRAM_LINES = 20_000      # lines of one program
MAX_NESTING = 50               # levels of blocks, parentheses, calls, indices and signs, together
MAX_EXPRESSION_DEPTH = 1000    # operations from an expression's top to its deepest leaf (a sum of 1000 terms)
COMPILE_WALL_SECONDS = 6.0     # s of wall time however busy the machine: a server's reply within 8 s
YIELD_EVERY_S = 0.001          # s of CPU time between two hand-overs of the interpreter while compiling
COMPILE_SECONDS = 5.0           # s of CPU time to lex, parse and compile one program (20 000 short lines: ≈ 3 s)

# The code generation walks an expression recursively, about two frames per level: the interpreter's
# limit is raised (never lowered) to hold the deepest expression with room to spare, so no statement
# that passes check_depth meets a RecursionError (Python 3.11 frames of Python calls take no C stack).
sys.setrecursionlimit(max(sys.getrecursionlimit(), 3 * MAX_EXPRESSION_DEPTH + 1000))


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
    """The time left to compile one program: CPU time of the calling thread (so that other threads
    holding the interpreter do not count against it), and wall time as a second bound, so that a
    hostile program's reply comes within ``COMPILE_WALL_SECONDS`` however loaded the machine is.

    Parameters
    ----------
    seconds : float, optional
        CPU time allowed, s; default ``COMPILE_SECONDS``.
    buffer : int or None
        Named in the error.
    wall_seconds : float, optional
        Wall time allowed, s; default ``COMPILE_WALL_SECONDS``.
    """

    def __init__(self, seconds: float | None = None, buffer: int | None = None, wall_seconds: float | None = None):
        self.seconds = COMPILE_SECONDS if seconds is None else seconds
        self.wall_seconds = COMPILE_WALL_SECONDS if wall_seconds is None else wall_seconds
        self.buffer = buffer
        self.end = time.thread_time() + self.seconds
        self.next_yield = time.thread_time() + YIELD_EVERY_S
        self.wall_end = time.monotonic() + self.wall_seconds

    def check(self, line: int = 0, column: int = 0) -> None:
        """Raise ``?1025`` at (line, column) once the time is spent; hand the interpreter to the other
        threads now and then (a server's clients and its twin go on while a program compiles)."""
        now = time.thread_time()
        if now > self.next_yield:
            self.next_yield = now + YIELD_EVERY_S
            time.sleep(0)
        if now > self.end:
            spent = f"{self.seconds:g} s of CPU time"
        elif time.monotonic() > self.wall_end:
            spent = f"{self.wall_seconds:g} s"
        else:
            return
        raise CompileError(codes.COMPILE_TIME_LIMIT, f"compilation stopped after {spent}; split the program or "
                           "simplify its statements", self.buffer, line, column)


_EXPRESSIONS = (A.Number, A.Name, A.AxisVariable, A.SystemVariable, A.Bit, A.Unary, A.Binary, A.Call)


def nesting_error(buffer: int | None, line: int, column: int) -> CompileError:
    """``?1026`` for blocks and expressions nested deeper than ``MAX_NESTING`` levels."""
    return CompileError(codes.EXPRESSION_TOO_DEEP, f"nested deeper than {MAX_NESTING} levels of blocks, "
                        "parentheses, calls, indices and signs", buffer, line, column)


def check_depth(stmt: A.Node, buffer: int | None = None) -> None:
    """Refuse with ``?1026`` a statement holding an expression tree deeper than ``MAX_EXPRESSION_DEPTH``.

    The statements of its bodies are not walked (the parser checks each as it ends), so each node
    is walked once. The walk is iterative and linear, so it is itself safe for any tree the parser
    can build; a statement that passes is safe for the recursive code generation after it.
    """
    stack: list[tuple[object, int]] = [(stmt, 0)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, (tuple, list)):
            stack.extend((item, depth) for item in node)
            continue
        if not isinstance(node, A.Node) or (node is not stmt and not isinstance(node, _EXPRESSIONS)):
            continue
        if isinstance(node, _EXPRESSIONS):
            depth += 1
            if depth > MAX_EXPRESSION_DEPTH:
                raise CompileError(codes.EXPRESSION_TOO_DEEP, f"expression more than {MAX_EXPRESSION_DEPTH} "
                                   "operations deep; split it into several assignments", buffer, node.line,
                                   node.column)
        stack.extend((getattr(node, name), depth) for name in node.__dataclass_fields__
                     if name not in ("line", "column"))


_collection_lock = threading.Lock()
_collection = {"compiling": 0, "was_enabled": True}    # compilations running (any thread); the state before


@contextmanager
def no_collection() -> Iterator[None]:
    """Hold Python's cyclic garbage collector off while a program compiles.

    A large program makes hundreds of thousands of tokens and nodes, and each full collection walks
    them all with the interpreter held — up to a second at a time, during which no other thread (a
    server's other clients, its twin) runs. Compiling makes no reference cycles that need the
    collector; it runs again as before once the last compilation ends.
    """
    with _collection_lock:
        if _collection["compiling"] == 0:
            _collection["was_enabled"] = gc.isenabled()
            gc.disable()
        _collection["compiling"] += 1
    try:
        yield
    finally:
        with _collection_lock:
            _collection["compiling"] -= 1
            if _collection["compiling"] == 0 and _collection["was_enabled"]:
                gc.enable()
