"""The twin server's connections, served by one event loop (``selectors``) instead of a thread each.

One thread reads every client's bytes, splits them into lines and frames, runs the quick ones at
once (a query or a command runs between two controller cycles under the twin's lock, in tens of
µs) and writes the replies without blocking, so 32 clients polling in tight loops share one
interpreter without contending for it and the twin's own thread keeps its cycle. A line that may
take long — a ``PTP/e`` (its reply waits for the motion end), the ``#`` that ends a program upload
(compiling takes up to seconds), a long line (compiling it may take ms) — goes to a helper thread
of that connection, which runs it and the lines queued behind it in order; the loop goes on serving
the others meanwhile. Lines of one connection always run in the order they came.

The loop also keeps the connection limits (:class:`~hexaband.link.server.TwinServer`): a line or
frame begun and not ended, or a reply not taken, for ``partial_timeout`` closes its connection, and
so does ``idle_timeout`` of silence when set.
"""

from __future__ import annotations

import collections
import contextlib
import re
import selectors
import socket
import threading
import time
from typing import TYPE_CHECKING, Any

from ..control.codes import TOO_MANY_CONNECTIONS
from .binary import Frame
from .protocol import LineSplitter, frame_error
from .session import Session

if TYPE_CHECKING:
    from .server import TwinServer

__all__ = ["ConnectionLoop"]

SCAN_S = 0.25                  # s between looks at every connection's timeouts
LONG_LINE = 200                # characters from which a line is compiled by the helper thread
# Switches with an "e" wait for the motion end before the reply (PTP/e, PTP/re, MPTP/e, ...).
_WAITS = re.compile(r"/[A-Za-z]*e", re.IGNORECASE)


class _Client:
    """One connection's state: its protocol session, bytes not yet split, replies not yet sent."""

    def __init__(self, sock: socket.socket, peer: str, session: Session):
        self.sock, self.peer, self.session = sock, peer, session
        self.address = peer.rsplit(":", 1)[0]
        self.splitter = LineSplitter()
        self.heard = time.monotonic()          # the last complete line or frame (or the connection)
        self.begun: float | None = None        # when the line or frame now partial began
        self.out = bytearray()                 # replies not yet sent
        self.out_since: float | None = None    # when the oldest unsent reply was queued
        self.queue: collections.deque = collections.deque()   # items waiting behind a slow one
        self.busy = False                      # a helper thread runs this connection's items
        self.closed = False
        self.lock = threading.Lock()


class ConnectionLoop:
    """Accept and serve a TwinServer's clients in one thread (see the module's text)."""

    def __init__(self, server: "TwinServer"):
        self.server = server
        self._selector = selectors.DefaultSelector()
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._pending: set[_Client] = set()    # replies queued by helper threads, to be sent
        self._pending_lock = threading.Lock()
        self._stop = threading.Event()
        self.clients: dict[socket.socket, _Client] = {}
        self.thread = threading.Thread(target=self._run, name="hexaband-serve", daemon=True)

    def start(self) -> None:
        self.server._listener.setblocking(False)
        self._selector.register(self.server._listener, selectors.EVENT_READ, "accept")
        self._selector.register(self._wake_r, selectors.EVENT_READ, "wake")
        self.thread.start()

    def stop(self) -> None:
        """End the loop and close every connection."""
        self._stop.set()
        self._wake()
        if self.thread.is_alive() and threading.current_thread() is not self.thread:
            self.thread.join(timeout=5.0)
        for client in list(self.clients.values()):
            self._close(client, "the server stopped")
        with contextlib.suppress(OSError):
            self._wake_r.close()
            self._wake_w.close()
        self._selector.close()

    def _empty_wake_pipe(self) -> None:
        """Read every wake-up byte (the pipe is non-blocking): what woke the loop is rescanned after."""
        with contextlib.suppress(BlockingIOError, OSError):
            while len(self._wake_r.recv(4096)) == 4096:
                continue

    def count(self, address: str | None = None) -> int:
        """Connections open (from ``address``, when given)."""
        return sum(1 for c in list(self.clients.values()) if address is None or c.address == address)

    # ----- the loop ----------------------------------------------------------------------------
    def _run(self) -> None:
        next_scan = time.monotonic() + SCAN_S
        while not self._stop.is_set() and not self.server.twin.stopped:
            for key, mask in self._selector.select(timeout=SCAN_S):
                if key.data == "accept":
                    self._accept()
                elif key.data == "wake":
                    self._empty_wake_pipe()
                else:
                    client = key.data
                    if mask & selectors.EVENT_READ and not client.closed:
                        self._read(client)
                    if mask & selectors.EVENT_WRITE and not client.closed:
                        self._flush(client)
            with self._pending_lock:
                pending, self._pending = self._pending, set()
            for client in pending:
                if not client.closed:
                    self._flush(client)
            now = time.monotonic()
            if now >= next_scan:
                next_scan = now + SCAN_S
                for client in list(self.clients.values()):
                    why = self.server._overdue(now, client.heard, client.begun)
                    if not why and client.out_since is not None and now - client.out_since > \
                            self.server.partial_timeout:
                        why = f"a reply was not taken for {now - client.out_since:.0f} s"
                    if why:
                        self._close(client, why)

    def _accept(self) -> None:
        server = self.server
        while True:
            try:
                sock, _ = server._listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            peer = _peer(sock)
            address = peer.rsplit(":", 1)[0]
            if self.count() >= server.max_connections:
                full = f"{server.max_connections} connections open"
            elif self.count(address) >= server.max_per_peer:
                full = f"{server.max_per_peer} connections open from {address}"
            else:
                full = ""
            if full:
                # A clear refusal a terminal shows: the code, then the connection closes.
                with contextlib.suppress(OSError):
                    sock.settimeout(1.0)
                    sock.sendall(frame_error(TOO_MANY_CONNECTIONS))
                if server.log is not None:
                    server.log.write(peer, "refused", TOO_MANY_CONNECTIONS, full)
                _shut(sock)
                continue
            sock.setblocking(False)
            client = _Client(sock, peer, Session(server.twin))
            self.clients[sock] = client
            self._selector.register(sock, selectors.EVENT_READ, client)
            if server.log is not None:
                server.log.write(peer, "connect", 0)

    def _read(self, client: _Client) -> None:
        try:
            data = client.sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            data = b""
        if not data:
            self._close(client, "")
            return
        items = client.splitter.feed(data)
        now = time.monotonic()
        if not client.splitter.partial:
            client.begun = None
        elif items or client.begun is None:
            client.begun = now                 # a new line or frame began with these bytes
        if items:
            client.heard = now
            with client.lock:
                client.queue.extend(items)
                if client.busy:
                    return
            self._drain(client, inline=True)

    def _drain(self, client: _Client, inline: bool) -> None:
        """Run the connection's queued items in order; in the loop (``inline``) hand the rest to a
        helper thread from the first slow one on."""
        while True:
            with client.lock:
                if not client.queue or client.closed:
                    client.busy = False
                    return
                item = client.queue[0]
                if inline and self._slow(client.session, item):
                    client.busy = True
                    threading.Thread(target=self._drain, args=(client, False), name="hexaband-client",
                                     daemon=True).start()
                    return
                client.queue.popleft()
            session = client.session
            reply = session.handle_frame(item) if isinstance(item, Frame) else session.handle(item)
            if self.server.log is not None:
                self.server.log.command(client.peer, item, session.last_code)
            if not inline:
                client.heard = time.monotonic()        # after the reply: a long PTP/e is no idleness
            if reply is not None:
                self._send(client, reply, inline)

    @staticmethod
    def _slow(session: Session, item: Any) -> bool:
        """True for an item that may take long: ``PTP/e``, the end of a program upload, a long line."""
        if not isinstance(item, str):
            return False
        if session.writing:
            return item.strip() == "#"
        return len(item) > LONG_LINE or _WAITS.search(item) is not None

    def _send(self, client: _Client, reply: bytes, inline: bool) -> None:
        with client.lock:
            if client.closed:
                return
            if not client.out:
                client.out_since = time.monotonic()
            client.out += reply
        if inline:
            self._flush(client)
        else:
            with self._pending_lock:
                self._pending.add(client)
            self._wake()

    def _flush(self, client: _Client) -> None:
        """Send what the socket takes now; watch for it to take more when some is left."""
        with client.lock:
            if client.out:
                try:
                    sent = client.sock.send(client.out)
                except (BlockingIOError, InterruptedError):
                    sent = 0
                except OSError:
                    sent, client.out = 0, bytearray()
                    client.closed = True
                del client.out[:sent]
                if sent and client.out:
                    client.out_since = time.monotonic()
            left = bool(client.out)
            if not left:
                client.out_since = None
            closed = client.closed
        if closed:
            self._close(client, "the client went away")
            return
        events = selectors.EVENT_READ | (selectors.EVENT_WRITE if left else 0)
        with contextlib.suppress(KeyError, ValueError):
            if self._selector.get_key(client.sock).events != events:
                self._selector.modify(client.sock, events, client)

    def _close(self, client: _Client, why: str) -> None:
        with client.lock:
            client.closed = True
            client.queue.clear()
        if self.clients.pop(client.sock, None) is None:
            return
        with contextlib.suppress(KeyError, ValueError):
            self._selector.unregister(client.sock)
        if self.server.log is not None:
            self.server.log.write(client.peer, "disconnect", 0, why)
        client.session.abandon()
        _shut(client.sock)

    def _wake(self) -> None:
        with contextlib.suppress(OSError):
            self._wake_w.send(b"\0")


def _peer(sock: socket.socket) -> str:
    try:
        host, port = sock.getpeername()[:2]
    except OSError:
        return "?"
    return f"{host}:{port}"


def _shut(sock: socket.socket) -> None:
    """Shut a client socket down both ways and close it (it may already be disconnected)."""
    with contextlib.suppress(OSError):
        sock.shutdown(socket.SHUT_RDWR)
    sock.close()
