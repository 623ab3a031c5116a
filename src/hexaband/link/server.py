"""The digital twin as a TCP server speaking the controller's text protocol (see :mod:`.protocol`).

One twin (a :class:`~hexaband.sim.controller.SimController`) runs in a background thread: in real
time it is paced to the wall clock (a client's one-second sleep is one second of controller time),
in fast mode it runs as fast as the machine allows. The twin and every client command share one lock
and the twin advances in short chunks of cycles, so commands execute between controller cycles.
Each client has its own thread and :class:`~.session.Session`; a client that goes away mid-command
leaves the twin as the last complete command left it.
"""

from __future__ import annotations

import contextlib
import datetime
import ipaddress
import re
import socket
import sys
import threading
import time

from ..control.codes import PROTECTED, PROTECTED_VARIABLES, TOO_MANY_CONNECTIONS
from ..errors import ControllerRefused, InputError
from ..robot import Robot
from .binary import Frame
from .protocol import DEFAULT_PORT, LineSplitter, LinkError, frame_error
from .session import Session

__all__ = ["TwinHost", "TwinServer", "bind_warning"]

REALTIME_CHUNK_CYCLES = 5     # cycles per wake-up of the stepper in real time (5 ms at the 1 ms cycle)
FAST_CHUNK_CYCLES = 20        # cycles per wake-up in fast mode
# The lock is held for one cycle at a time, so a command waits at most one cycle's work.
MAX_CONNECTIONS = 32          # clients served at once by default; more are refused with ?3104
MAX_LAG_S = 0.25              # s: a real-time twin further behind the wall clock drops the backlog
GIL_HANDOFF_S = 0.0001        # s the stepper sleeps after each chunk so client threads get the GIL
YIELD_S = 0.001               # s the stepper leaves the lock free at most when commands wait
MOTION_POLL_S = 0.001         # s between checks while a PTP/e waits for its axes
# ``NAME(…)… =``, ``X_NAME… =`` or ``NAME0… =`` / ``NAMEX… =`` (the axis-suffixed form), not ``==``-style
# comparisons inside IF: those have no bare = before them
_PROTECTED_ASSIGNMENT = re.compile(r"(?:^|[\s;])(?:SET\s+)?(?:[XYZTABCD]_)?(" + "|".join(sorted(PROTECTED_VARIABLES))
                                   + r")[0-7XYZTABCD]?\b[^=<>]*=(?!=)", re.IGNORECASE)
_WARNING = ("warning: listening on {where}, reachable from other machines; anyone who can connect can move "
            "the (simulated) robot. Use 127.0.0.1 unless you need remote access.")


def bind_warning(host: str) -> str | None:
    """A warning when ``host`` is not a loopback address (the twin then listens beyond this machine)."""
    if not host:
        return _WARNING.format(where="all interfaces")
    try:
        addresses = {info[4][0] for info in socket.getaddrinfo(host, None, proto=socket.IPPROTO_TCP)}
    except socket.gaierror as exc:
        raise InputError(f"host {host!r} cannot be resolved: {exc}") from exc
    if all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in addresses):
        return None
    return _WARNING.format(where=host)


class TwinHost:
    """The twin, its lock and the thread that advances it.

    Parameters
    ----------
    controller : SimController
        Created with ``realtime=False``: the host does the pacing, outside the lock.
    realtime : bool
        Pace controller time to the wall clock (True) or run as fast as possible (False).
    """

    def __init__(self, controller, realtime: bool = True, protect: bool = False):
        self.controller = controller
        self.realtime = realtime
        self.protect = protect
        controller.programs        # create the program buffers now, not lazily from a client thread
        self._lock = threading.Lock()
        self._waiting = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.overruns = 0          # times a real-time twin fell MAX_LAG_S behind and dropped the backlog
        self.error: str | None = None

    def protect_write(self, name: str) -> None:
        """Refuse (?3103) a network write to a safety mask or configuration variable in protect mode."""
        if self.protect and name.upper() in PROTECTED_VARIABLES:
            raise ControllerRefused(PROTECTED, f"{name.upper()} is protected: the server runs with --protect and "
                                    "refuses network writes to safety masks and configuration "
                                    f"({', '.join(sorted(PROTECTED_VARIABLES))})")

    def protect_text(self, text: str) -> None:
        """Refuse (?3103) a line or program text that assigns a protected variable, in protect mode."""
        if not self.protect:
            return
        for line in text.splitlines():
            m = _PROTECTED_ASSIGNMENT.search(line)
            if m:
                self.protect_write(m.group(1))

    def locked(self) -> "_Held":
        """Hold the twin between two controller cycles (``with host.locked(): ...``)."""
        return _Held(self)

    def start(self) -> None:
        self._thread = threading.Thread(target=self._advance, name="hexaband-twin", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def _advance(self) -> None:
        ctl = self.controller
        cycle = ctl.cycle_time
        wall0, sim0 = time.perf_counter(), ctl.time
        while not self._stop.is_set():
            if self.realtime:
                behind = (time.perf_counter() - wall0) - (ctl.time - sim0)
                if behind > MAX_LAG_S:
                    self.overruns += 1
                    wall0, sim0 = time.perf_counter(), ctl.time
                    continue
                if behind < cycle:
                    time.sleep(max(cycle - behind, 0.0002))
                    continue
                cycles = min(int(behind / cycle), REALTIME_CHUNK_CYCLES)
            else:
                cycles = FAST_CHUNK_CYCLES
            try:
                for _ in range(cycles):
                    with self._lock:
                        ctl.sleep(cycle)
                    if self._waiting:
                        self._let_commands_in()
            except Exception as exc:      # a twin failure must not kill the server; report it once
                message = f"twin stopped advancing for 10 ms: {type(exc).__name__}: {exc}"
                if message != self.error:
                    print(message, file=sys.stderr)
                self.error = message
                time.sleep(0.01)
            if not self.realtime:
                time.sleep(GIL_HANDOFF_S)      # hands the GIL to client threads (the engine holds it while it runs)

    def _let_commands_in(self) -> None:
        # Commands queue for the lock: step aside until they have run (at most YIELD_S).
        time.sleep(GIL_HANDOFF_S)
        deadline = time.perf_counter() + YIELD_S
        while self._waiting and time.perf_counter() < deadline:
            time.sleep(GIL_HANDOFF_S)

    def wait_motion(self, axes: list[int]) -> None:
        """Return once none of ``axes`` moves (``PTP/e``), or when the server stops."""
        while not self._stop.is_set():
            with self.locked():
                if not any(self.controller.axis_moving(a) for a in axes):
                    return
            time.sleep(MOTION_POLL_S)


class TwinServer:
    """The twin behind a TCP listener; one thread per client.

    Parameters
    ----------
    robot : Robot, optional
        The robot; default the packaged robot.
    host : str
        Address to bind; default loopback only.
    port : int
        TCP port; 0 picks a free one (see :attr:`address`). The controller's 701 needs privileges.
    realtime : bool
        Pace the twin to the wall clock (default) or run it as fast as possible.
    controller : SimController, optional
        A twin to serve instead of a new one (it must have ``realtime=False``).
    max_connections : int
        Clients served at once; one more gets ``?3104`` and is disconnected.
    protect : bool
        Refuse network writes to safety masks and configuration (``?3103``; see
        :data:`~hexaband.control.codes.PROTECTED_VARIABLES`).
    log : str, optional
        File that gets one line per connection and per command (see :class:`CommandLog`).

    Examples
    --------
    >>> with TwinServer(port=0, realtime=False) as server:      # doctest: +SKIP
    ...     ctl = hexaband.connect(server.url)
    """

    def __init__(self, robot: Robot | None = None, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 realtime: bool = True, controller=None, max_connections: int = MAX_CONNECTIONS,
                 protect: bool = False, log: str | None = None):
        from ..sim.controller import SimController

        if controller is None:
            from ..robot import load_robot

            controller = SimController(robot if robot is not None else load_robot(), realtime=False)
        elif controller.realtime:
            raise InputError("controller: give a twin with realtime=False; the server paces it")
        if not 0 <= int(port) <= 65535:
            raise InputError(f"port {port}: give 0..65535 (0 picks a free port)")
        if isinstance(max_connections, bool) or not 1 <= int(max_connections) <= 1024:
            raise InputError(f"max_connections {max_connections}: give 1..1024")
        self.max_connections = int(max_connections)
        self.twin = TwinHost(controller, realtime, protect)
        self.log = CommandLog(log) if log is not None else None
        self.warning = bind_warning(host)
        try:
            family = socket.AF_INET6 if ":" in host else socket.AF_INET
            self._listener = socket.create_server((host, int(port)), family=family)
        except OSError as exc:
            hint = "; ports below 1024 need privileges: try --port 0 (a free port)" if 0 < int(port) < 1024 else ""
            raise LinkError(f"cannot listen on {host}:{port}: {exc}{hint}") from exc
        self._listener.settimeout(0.2)      # the accept loop looks for close() this often
        self._clients: set[socket.socket] = set()
        self._clients_lock = threading.Lock()
        self._accepting: threading.Thread | None = None

    @property
    def controller(self):
        """The served twin (hold :meth:`TwinHost.locked` while touching it from outside)."""
        return self.twin.controller

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) actually bound."""
        host, port = self._listener.getsockname()[:2]
        return host, port

    @property
    def url(self) -> str:
        """``acs://host:port`` for :func:`hexaband.connect`."""
        host, port = self.address
        return f"acs://{host}:{port}"

    def start(self) -> "TwinServer":
        """Start the twin and accept clients in background threads; returns self."""
        self.twin.start()
        self._accepting = threading.Thread(target=self._accept, name="hexaband-accept", daemon=True)
        self._accepting.start()
        return self

    def serve_forever(self) -> None:
        """Serve until interrupted (Ctrl-C) or closed from another thread."""
        if self._accepting is None:
            self.start()
        try:
            with contextlib.suppress(KeyboardInterrupt):     # Ctrl-C is the normal way to stop a server
                while not self.twin.stopped:
                    time.sleep(0.2)
        finally:
            self.close()

    def close(self) -> None:
        """Stop accepting, disconnect the clients, stop the twin."""
        self.twin.stop()
        with contextlib.suppress(OSError):                   # already closed
            self._listener.close()
        with self._clients_lock:
            clients = list(self._clients)
        for sock in clients:
            _shut(sock)
        if self._accepting is not None:
            self._accepting.join(timeout=2.0)
        if self.log is not None:
            self.log.close()

    def __enter__(self) -> "TwinServer":
        return self.start() if self._accepting is None else self

    def __exit__(self, *exc) -> None:
        self.close()

    def _accept(self) -> None:
        while not self.twin.stopped:
            try:
                sock, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            sock.settimeout(None)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            peer = _peer(sock)
            with self._clients_lock:
                full = len(self._clients) >= self.max_connections
                if not full:
                    self._clients.add(sock)
            if full:
                # A clear refusal a terminal shows: the code, then the connection closes.
                with contextlib.suppress(OSError):
                    sock.sendall(frame_error(TOO_MANY_CONNECTIONS))
                if self.log is not None:
                    self.log.write(peer, "refused", TOO_MANY_CONNECTIONS, f"{self.max_connections} connections open")
                _shut(sock)
                continue
            if self.log is not None:
                self.log.write(peer, "connect", 0)
            threading.Thread(target=self._serve, args=(sock, peer), name="hexaband-client", daemon=True).start()

    def _serve(self, sock: socket.socket, peer: str) -> None:
        session, splitter = Session(self.twin), LineSplitter()
        try:
            # OSError: the client went away; the twin holds its last complete command.
            with contextlib.suppress(OSError):
                while not self.twin.stopped:
                    data = sock.recv(65536)
                    if not data:
                        break
                    for item in splitter.feed(data):
                        reply = session.handle_frame(item) if isinstance(item, Frame) else session.handle(item)
                        if self.log is not None:
                            self.log.command(peer, item, session.last_code)
                        if reply is not None:
                            sock.sendall(reply)
        finally:
            if self.log is not None:
                self.log.write(peer, "disconnect", 0)
            session.abandon()
            with self._clients_lock:
                self._clients.discard(sock)
            _shut(sock)


class CommandLog:
    """``sim-server --log FILE``: one line per connection event and per command, tab-separated:
    UTC time (ISO 8601, ms), peer ``host:port``, the line (binary requests as ``<frame 0xF0 VAR(…)…>``),
    the reply code (0 when the reply was not an error). Lines are flushed as written.
    """

    def __init__(self, path: str):
        try:
            self._file = open(path, "a", encoding="utf-8")       # noqa: SIM115 - open for the server's life
        except OSError as exc:
            raise InputError(f"--log {path}: cannot open for writing: {exc.strerror}") from exc
        self._lock = threading.Lock()

    def write(self, peer: str, text: str, code: int, detail: str = "") -> None:
        stamp = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="milliseconds")
        line = "\t".join([stamp, peer, text.replace("\t", " ").replace("\r", " ").replace("\n", " "), str(code)]
                         + ([detail] if detail else []))
        with self._lock:
            if not self._file.closed:
                self._file.write(line + "\n")
                self._file.flush()

    def command(self, peer: str, item: object, code: int) -> None:
        if isinstance(item, Frame):
            text = f"<frame 0x{item.command:02X} {item.body[4:].decode('latin-1', 'replace')}>"
        elif isinstance(item, int):
            text = f"<line not taken: {item}>"
        else:
            text = str(item)
        self.write(peer, text, code)

    def close(self) -> None:
        with self._lock:
            self._file.close()


class _Held:
    """The twin's lock as a context manager that counts who waits for it (the stepper steps aside for them)."""

    __slots__ = ("_host",)

    def __init__(self, host: TwinHost):
        self._host = host

    def __enter__(self) -> None:
        host = self._host
        host._waiting += 1
        host._lock.acquire()
        host._waiting -= 1

    def __exit__(self, *exc: object) -> None:
        self._host._lock.release()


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
