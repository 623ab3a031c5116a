"""One client's conversation with the twin server: a line in, a framed reply out (no sockets here).

The protocol is described in :mod:`hexaband.link.protocol`. A Session holds what belongs to one
connection: the last error's message (for ``??``) and a program buffer being written (``#nW``).
Every command runs under the twin's lock, so it executes between two controller cycles.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from ..control import codes
from ..control.codes import code_text, error_of
from ..control.vocabulary import answer
from ..errors import HexabandError, InputError
from .binary import Frame, error_frame, handle_frame
from .protocol import frame, frame_error
from .trial import TRIAL_CHARS

if TYPE_CHECKING:
    from .server import TwinHost

__all__ = ["Session", "error_of"]

_BUFFER_COMMAND = re.compile(r"^#\s*(\d+)\s*([WLS])$", re.IGNORECASE)
_EXPLAIN = re.compile(r"^\?\?\s*([0-9]*)$")
MAX_PROGRAM_LINES = 20_000
# Bytes of a ``??`` reply with its CR and prompt: EPICS motorAcsMotion reads replies into 256 bytes (with
# its NUL), so a longer explanation is cut (hexaband's choice of where; the limit is the driver's).
MAX_EXPLAIN_REPLY = 255


class Session:
    """The protocol state of one connection.

    Parameters
    ----------
    host : TwinHost
        The twin and its lock.
    """

    def __init__(self, host: "TwinHost"):
        self.host = host
        self.last_error: tuple[int, str] | None = None
        self.last_code = 0                       # code of the last reply (0: not an error), for the log
        self._writing: int | None = None         # buffer being written
        self._lines: list[str] = []
        self._write_problem: tuple[int, str] | None = None
        self._chars = 0                          # characters of the buffer written so far

    @property
    def writing(self) -> bool:
        """True between ``#nW`` and ``#``."""
        return self._writing is not None

    def handle_frame(self, frame: "Frame") -> bytes:
        """The reply to one binary request (a buffer write in progress is not disturbed by it)."""
        if not getattr(self.host, "ready", True):
            self.last_code = codes.STARTING
            self.last_error = (codes.STARTING, code_text(codes.STARTING))
            return error_frame(frame.command, codes.STARTING)
        with self.host.for_client():
            reply, code = handle_frame(self.host.controller, frame, self.host.protect_write)
        self.last_code = code
        if code:
            self.last_error = (code, code_text(code))
        return reply

    def handle(self, line: str | int) -> bytes | None:
        """The framed reply to one received line (None while a buffer is being written).

        ``line`` is the decoded text, or the error code (``LINE_TOO_LONG``, ``NOT_TEXT``) of a line that
        could not be taken.
        """
        self.last_code = 0
        if self._writing is not None:
            return self._write_line(line)
        try:
            if isinstance(line, int):
                raise _LinkProblem(line, code_text(line))
            reply = self._dispatch(line.strip())
            return None if self._writing is not None else frame(reply)
        except Exception as exc:       # every failure is a reply; the server never falls over
            return self._error_reply(*error_of(exc))

    def _error_reply(self, code: int, message: str) -> bytes:
        self.last_error = (code, message)
        self.last_code = code
        return frame_error(code)

    def _dispatch(self, line: str) -> str:
        explain = _EXPLAIN.match(line) if line[:2] == "??" else None
        if explain:
            return self._explain(explain.group(1))
        if not getattr(self.host, "ready", True) and line.replace(" ", "").upper() == "?VR":
            return codes.FIRMWARE_VERSION          # the one reply that needs no twin, while it is made
        if line.startswith("#") and not line[1:].lstrip().upper().startswith("VGV"):
            return self._buffer_command(line)
        # Compiling is pure and a 4 kB line takes tens of ms: outside the lock, so the twin goes on.
        self.host.controller.programs.prepare(line)
        with self.host.for_client():
            reply = answer(self.host.controller, line)
        if reply.wait_axes:
            self.host.wait_motion(reply.wait_axes)
        return reply.text

    def _explain(self, digits: str) -> str:
        """The text of ``??`` / ``??NNNN``, cut to fit ``MAX_EXPLAIN_REPLY`` bytes on the wire."""
        if not digits:
            text = "no error" if self.last_error is None else self.last_error[1]
        elif self.last_error is not None and self.last_error[0] == int(digits):
            text = self.last_error[1]
        else:
            text = code_text(int(digits))
        return _cut(text, MAX_EXPLAIN_REPLY - len(frame("")))

    # ----- program buffers ----------------------------------------------------------------------
    def _buffer_command(self, line: str) -> str:
        m = _BUFFER_COMMAND.match(line)
        if m is None:
            if line == "#":
                raise InputError("# ends a buffer write, but no #nW started one")
            raise InputError(f"buffer command {line!r} not understood; use #nW (write), #nL (list), #nS (status)")
        buffer, what = int(m.group(1)), m.group(2).upper()
        programs = self.host.controller.programs
        if what == "W":
            self._writing, self._lines, self._write_problem, self._chars = buffer, [], None, 0
            return ""
        with self.host.locked():
            if what == "L":
                return "\r".join(programs.listing(buffer).splitlines())
            status = programs.status(buffer)
            error = programs.error(buffer)
        if error is not None:
            self.last_error = error_of(error)
        return f"{int(status['running'])} {status['line']} {status['error_code'] or 0}"

    def _write_line(self, line: str | int) -> bytes | None:
        if isinstance(line, str) and line.strip() == "#":
            return self._finish_write()
        if self._write_problem is not None:
            return None                         # the write has failed; its text is no longer kept
        if isinstance(line, int):
            self._write_problem = (line, f"buffer {self._writing}, line {len(self._lines) + 1}: {code_text(line)}")
        elif len(self._lines) >= MAX_PROGRAM_LINES:
            self._write_problem = (codes.COMMAND_REFUSED, f"buffer {self._writing}: more than "
                                                          f"{MAX_PROGRAM_LINES} lines")
        else:
            self._lines.append(line)
            self._chars += len(line) + 1
            if self._chars >= TRIAL_CHARS > self._chars - len(line) - 1:
                self.host.trial.warm()        # a large upload: its trial compiler starts meanwhile
        return None

    def _finish_write(self) -> bytes:
        buffer, text, problem = self._writing, "\n".join(self._lines) + "\n", self._write_problem
        self.abandon()
        if problem is not None:
            return self._error_reply(*problem)
        try:
            with self.host.locked():
                programs = self.host.controller.programs
                declared = dict(programs.global_symbols)
            # A large program is compiled by a child process first: one that fails costs the server nothing.
            problem = self.host.trial.check(buffer, text, declared)
            if problem is not None:
                raise problem
            # Compiling is pure and may be slow: outside the lock, so the twin and the other clients go on.
            loaded = programs.compile(buffer, text)
            with self.host.for_client():
                programs.install(loaded)
        except Exception as exc:
            return self._error_reply(*error_of(exc))
        return frame("")

    def abandon(self) -> None:
        """Drop a buffer write in progress (the connection closed before its ``#``)."""
        self._writing, self._lines, self._write_problem = None, [], None


def _cut(text: str, limit: int) -> str:
    """``text`` in at most ``limit`` UTF-8 bytes, ending in ``...`` when it had to be cut."""
    raw = text.encode("utf-8")
    if len(raw) <= limit:
        return text
    return raw[:limit - 3].decode("utf-8", errors="ignore") + "..."


class _LinkProblem(HexabandError):
    """A line the server could not take (too long, not text)."""

    def __init__(self, code: int, message: str):
        self.code = code
        super().__init__(message)

