"""The text protocol between a host and an ACS SPiiPlus controller (or hexaband's twin server).

What follows the public description (DOMAIN.md §4; EPICS motorAcsMotion, the ACS terminal sample)
----------------------------------------------------------------------------------------------------
- Plain ACSPL+ lines over TCP, port 701 by default, each ended by CR.
- Every line gets exactly one reply: the response text (empty for a command) followed by CR and the
  prompt ``:``. A reply that holds several rows (a whole array) separates them by CR and the values
  in a row by spaces.
- ``?expr`` is a query (``?FPOS(0)``, ``?MST(0).#MOVE``); any other line is an immediate command
  (``ENABLE (0,1)``, ``PTP/e 0, 10``, ``VEL(0)=50``, ``START 3``, ``STOP 3``).
- An error reply is ``?NNNN`` + CR + ``:``; ``??NNNN`` replies with the text of error NNNN.
- ``PTP/e`` replies only once its axes have stopped.

What is hexaband's choice (the public description does not settle it; a real controller may differ)
----------------------------------------------------------------------------------------------------
- Lines may also end with LF or CRLF (CRLF counts as one end of line). A line longer than
  ``MAX_LINE`` (4096) characters gets ``?1098``; bytes that are not UTF-8 text get ``?1099``.
- ``??NNNN`` gives the full message of the last error this connection met if it had that code
  (e.g. ``line 1, column 5: axis 9 outside 0..7``), otherwise the generic text of the code; ``??``
  alone gives the last error's message. Messages are kept on one line (CR/LF become ``; ``).
- Program buffers: ``#nW`` starts writing buffer n; the following lines are the program text,
  without replies, until a line ``#``; then one reply: empty when the program compiled, ``?NNNN``
  otherwise, and ``??`` gives ``buffer n, line l, column c: message``. ``#nL`` lists buffer n (its
  lines separated by CR). ``#nS`` gives a buffer's status as ``running line error_code`` (e.g.
  ``1 12 0``: running, last executed line 12, no error); when error_code is not 0, a following
  ``??`` gives the buffer's error message.
- Lines of one connection run in order; lines of different connections interleave line by line,
  each between two controller cycles. A ``PTP/e`` holds up only its own connection.
- The error codes come from the twin's ACSPL+ interpreter (:mod:`hexaband.acspl.errors`); 1064,
  2033, 3065 and 3254 are public, the others are hexaband's numbering.

Try it with a terminal: ``hexaband sim-server --port 7010`` and ``nc -C 127.0.0.1 7010``, then
``?FPOS(0)``, ``ENABLE (0,1,2,4,5,6)``, ``PTP/e (0,1,2,4,5,6), 20, 0, -600, 0, 0, 0``.
"""

from __future__ import annotations


from ..control.codes import LINE_TOO_LONG, NOT_TEXT, code_text, one_line, strip_code
from ..errors import ControllerRefused, HexabandError

__all__ = ["LinkError", "LinkRefused", "DEFAULT_PORT", "MAX_LINE", "PROMPT", "CR", "LINE_TOO_LONG", "NOT_TEXT", "LINK_CODES",
           "code_text", "one_line", "strip_code", "LineSplitter", "frame", "frame_error", "format_number"]

DEFAULT_PORT = 701
MAX_LINE = 4096          # characters of one line, without its end
CR = "\r"
PROMPT = ":"
LINK_CODES = (LINE_TOO_LONG, NOT_TEXT)     # codes of lines the server could not take


class LinkError(HexabandError):
    """The controller link failed or the controller replied with an error.

    Attributes
    ----------
    code : int or None
        The controller's error code (``?NNNN``); None for a transport failure (timeout, closed link).
    text : str
        What went wrong: the controller's message for the code (from ``??NNNN``) or the transport problem.
    command : str or None
        The line that was sent.
    """

    def __init__(self, text: str, code: int | None = None, command: str | None = None):
        self.code = code
        self.text = text
        self.command = command
        head = f"?{code} " if code is not None else ""
        where = f" (sent {command!r})" if command is not None else ""
        HexabandError.__init__(self, f"{head}{text}{where}")   # not super(): LinkRefused mixes in ControllerRefused


class LinkRefused(LinkError, ControllerRefused):
    """The controller on the link replied ``?NNNN``: a refusal with its code, as the twin's are.

    Attributes as for :class:`LinkError`; ``reason`` is the controller's message (from ``??NNNN``).
    """

    def __init__(self, code: int, reason: str, command: str | None = None):
        LinkError.__init__(self, reason, int(code), command)
        self.reason = self.detail = reason


def frame(text: str) -> bytes:
    """A reply on the wire: text, CR, prompt."""
    return (text + CR + PROMPT).encode("utf-8")


def frame_error(code: int) -> bytes:
    """An error reply on the wire: ``?NNNN``, CR, prompt."""
    return frame(f"?{code}")


def format_number(value: float) -> str:
    """A number as ACSPL+ text with full precision (no exponent for integers)."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


class LineSplitter:
    """Splits received bytes into text lines (ended by CR, LF or CRLF) and binary frames.

    Feed bytes with :meth:`feed`; it returns the complete items so far, in order: a ``str`` for a
    line, an ``int`` error code in place of a line that could not be taken (``LINE_TOO_LONG``,
    ``NOT_TEXT``), or a :class:`~hexaband.link.binary.Frame` for a binary request (a ``D3`` byte where
    a line would start, then the command byte, the 16-bit little-endian body length, the body and
    ``D6``). A frame never joins the text line after it. An overlong line is dropped as it arrives,
    so it never fills memory.

    Parameters
    ----------
    max_line : int
        Characters (bytes before decoding) a line may hold.
    """

    def __init__(self, max_line: int = MAX_LINE):
        self.max_line = max_line
        self._buffer = bytearray()
        self._pending = bytearray()
        self._overlong = False
        self._after_cr = False

    def feed(self, data: bytes) -> list:
        from .binary import FRAME_END, FRAME_START, Frame

        buf = self._buffer
        buf += data
        out: list = []
        pos = 0
        while pos < len(buf):
            if self._after_cr:
                self._after_cr = False
                if buf[pos] == 0x0A:                    # the LF of a CRLF
                    pos += 1
                    continue
            if buf[pos] == FRAME_START and not self._pending and not self._overlong:
                if len(buf) - pos < 4:
                    break
                n = buf[pos + 2] | (buf[pos + 3] & 0x7F) << 8
                if len(buf) - pos < 5 + n:
                    break
                out.append(Frame(buf[pos + 1], bytes(buf[pos + 4:pos + 4 + n]), buf[pos + 4 + n] == FRAME_END))
                pos += 5 + n
                continue
            cr, lf = buf.find(b"\r", pos), buf.find(b"\n", pos)
            end = min(k for k in (cr, lf) if k >= 0) if cr >= 0 or lf >= 0 else -1
            if end < 0:
                self._take(buf[pos:])
                pos = len(buf)
                break
            self._take(buf[pos:end])
            out.append(self._finish())
            self._after_cr = buf[end] == 0x0D
            pos = end + 1
        del buf[:pos]
        return out

    @property
    def partial(self) -> bool:
        """True while a line or a binary frame has begun and not ended (bytes wait for their end)."""
        return bool(self._buffer or self._pending or self._overlong)

    def _take(self, chunk) -> None:
        if self._overlong:
            return
        self._pending += chunk
        if len(self._pending) > self.max_line:
            self._overlong = True
            self._pending.clear()

    def _finish(self) -> str | int:
        if self._overlong:
            self._overlong = False
            return LINE_TOO_LONG
        raw = bytes(self._pending)
        self._pending.clear()
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            return NOT_TEXT
