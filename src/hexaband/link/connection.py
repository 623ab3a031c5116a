"""The host's end of the text protocol: send a line, read its reply, turn ``?NNNN`` into LinkError.

One request is on the wire at a time (a lock), so the heartbeat thread and the caller can share a
connection. A reply that does not come within the timeout closes the connection: a late reply would
otherwise be taken for the answer to the next line.
"""

from __future__ import annotations

import re
import socket
import threading
import time

import numpy as np

from ..control.codes import code_text
from .binary import SLICE_AVAILABLE, read_request
from .protocol import CR, MAX_LINE, PROMPT, LinkError, LinkRefused

__all__ = ["Connection"]

_ERROR = re.compile(r"^\?(\d+)$")
_END = (CR + PROMPT).encode()


class Connection:
    """A TCP connection to a controller speaking the text protocol.

    Parameters
    ----------
    host : str
    port : int
    timeout : float
        s to wait for each reply (and for the connection to open).
    """

    def __init__(self, host: str, port: int, timeout: float = 10.0):
        if not timeout > 0:
            raise LinkError(f"timeout {timeout} s: give a time > 0")
        self.host, self.port, self.timeout = host, int(port), float(timeout)
        self._lock = threading.RLock()
        self._buffer = b""
        try:
            self._sock: socket.socket | None = socket.create_connection((host, self.port), timeout=self.timeout)
        except OSError as exc:
            raise LinkError(f"cannot connect to {host}:{port}: {exc}") from exc
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    @property
    def closed(self) -> bool:
        return self._sock is None

    def request(self, line: str, timeout: float | None = None) -> str:
        """Send one line and return the reply text (rows joined by CR).

        Raises
        ------
        LinkError
            With the controller's code and message (fetched with ``??NNNN``) for an error reply;
            without a code when the link fails or no reply comes within the timeout.
        """
        with self._lock:
            reply = self.exchange([line], timeout)
            m = _ERROR.match(reply) if reply[:1] == "?" else None
            if m is None:
                return reply
            code = int(m.group(1))
            try:
                text = self.exchange([f"??{code}"], timeout)
            except LinkError:
                text = "(no text: the explanation could not be read)"
            raise LinkRefused(code, text, line)

    def exchange(self, lines: list[str], timeout: float | None = None) -> str:
        """Send lines that together get one reply (a command, or a ``#nW`` … ``#`` write); return it raw."""
        for line in lines:
            if "\r" in line or "\n" in line or len(line) > MAX_LINE:
                raise LinkError(f"line {line[:60]!r}… cannot be sent: it must hold no CR or LF and at most "
                                f"{MAX_LINE} characters (it has {len(line)})")
        with self._lock:
            sock = self._open()
            try:
                sock.sendall("".join(line + CR for line in lines).encode("utf-8"))
                return self._read_reply(sock, timeout if timeout is not None else self.timeout, lines[0])
            except OSError as exc:
                self.close()
                raise LinkError(f"link to {self.host}:{self.port} failed: {exc}", command=lines[0]) from exc

    def read_array(self, name: str, first: int, last: int, real: bool = True,
                   timeout: float | None = None) -> "np.ndarray":
        """``name(first..last)`` with the binary array protocol (slices joined); values as float.

        Raises LinkRefused for an error frame (``?NNNN``), LinkError when the link fails.
        """
        chunks: list[bytes] = []
        slice_no = 0
        with self._lock:
            sock = self._open()
            try:
                while True:
                    sock.sendall(read_request(name, first, last, real=real, slice_no=slice_no or None))
                    head, data = self._read_frame(sock, timeout if timeout is not None else self.timeout, name)
                    if len(data) == 6 and data[:1] == b"?" and data.endswith(b"\r"):
                        code = int(data[1:5])
                        raise LinkRefused(code, code_text(code), f"<binary read {name}({first},{last})>")
                    chunks.append(data)
                    if not head[3] & SLICE_AVAILABLE:
                        break
                    slice_no += 1
            except OSError as exc:
                self.close()
                raise LinkError(f"link to {self.host}:{self.port} failed: {exc}", command=name) from exc
        return np.frombuffer(b"".join(chunks), dtype="<f8" if real else "<i4").astype(np.float64)

    def _read_frame(self, sock: socket.socket, timeout: float, what: str) -> tuple[bytes, bytes]:
        """(4-byte head, data) of the next binary reply."""
        deadline = time.monotonic() + timeout
        while True:
            if len(self._buffer) >= 4:
                n = self._buffer[2] | (self._buffer[3] & 0x7F) << 8
                if len(self._buffer) >= n + 5:
                    head, data = self._buffer[:4], self._buffer[4:4 + n]
                    self._buffer = self._buffer[n + 5:]
                    return head, data
            self._receive(sock, deadline, timeout, "binary reply", what)

    def _open(self) -> socket.socket:
        if self._sock is None:
            raise LinkError(f"the link to {self.host}:{self.port} is closed")
        return self._sock

    def _read_reply(self, sock: socket.socket, timeout: float, line: str) -> str:
        deadline = time.monotonic() + timeout
        while True:
            if self._buffer.startswith(PROMPT.encode()):       # a bare prompt: an empty reply
                self._buffer = self._buffer[1:]
                return ""
            end = self._buffer.find(_END)
            if end >= 0:
                reply, self._buffer = self._buffer[:end], self._buffer[end + len(_END):]
                return reply.decode("utf-8", errors="replace")
            self._receive(sock, deadline, timeout, "reply", line)

    def _receive(self, sock: socket.socket, deadline: float, timeout: float, what: str, command: str) -> None:
        """Append what the socket brings before ``deadline`` (monotonic s) to the buffer; a timeout or a
        closed link closes this end and raises LinkError naming ``what`` was awaited for ``command``."""
        left = deadline - time.monotonic()
        if left <= 0:
            self.close()
            raise LinkError(f"no {what} within {timeout:g} s; the link is closed", command=command)
        sock.settimeout(left)
        try:
            data = sock.recv(1 << 16)
        except TimeoutError:
            return
        if not data:
            self.close()
            raise LinkError(f"the controller at {self.host}:{self.port} closed the link", command=command)
        self._buffer += data

    def close(self) -> None:
        with self._lock:
            if self._sock is not None:
                try:
                    self._sock.close()
                finally:
                    self._sock = None
