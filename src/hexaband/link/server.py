"""The digital twin as a TCP server speaking the controller's text protocol (see :mod:`.protocol`).

One twin (a :class:`~hexaband.sim.controller.SimController`) runs in a background thread: in real
time it is paced to the wall clock (a client's one-second sleep is one second of controller time),
in fast mode it runs as fast as the machine allows. The twin and every client command share one lock
and the twin advances in short chunks of cycles, so commands execute between controller cycles.
The clients are served by one event loop (:mod:`.serving`), each with its own
:class:`~.session.Session`; a client that goes away mid-command leaves the twin as the last complete
command left it.

No client can starve the others of connections: a line or binary frame begun and not ended within
``PARTIAL_TIMEOUT_S`` (a lying frame length included) closes its connection, one peer address holds
at most ``max_per_peer`` of the ``max_connections``, and ``idle_timeout`` (off by default: an EPICS
IOC keeps an idle link open) closes a connection that has sent nothing for that long.
"""

from __future__ import annotations

import contextlib
import datetime
import ipaddress
import math
import socket
import sys
import threading
import time
from typing import TYPE_CHECKING

from ..control.codes import PROTECTED_VARIABLES, STARTING, code_text
from ..errors import ControllerRefused, HexabandError, InputError
from .binary import Frame
from .protocol import DEFAULT_PORT, LinkError
from .serving import ConnectionLoop
from .trial import TrialCompiler

if TYPE_CHECKING:
    from ..robot import Robot

__all__ = ["TwinHost", "StartingHost", "TwinServer", "bind_warning"]

REALTIME_CHUNK_CYCLES = 5     # cycles per wake-up of the stepper in real time (5 ms at the 1 ms cycle)
FAST_CHUNK_CYCLES = 20        # cycles per wake-up in fast mode
# The lock is held for one cycle at a time, so a command waits at most one cycle's work.
MAX_CONNECTIONS = 32          # clients served at once by default; more are refused with ?3104
PEER_RESERVE = 8              # one peer address may hold all but 1/PEER_RESERVE of the slots by default
PARTIAL_TIMEOUT_S = 10.0      # s a begun line or frame may wait for its end before its connection closes
MAX_LAG_S = 0.25              # s: a real-time twin further behind the wall clock drops the backlog
GIL_HANDOFF_S = 0.0001        # s the stepper sleeps after each chunk so client threads get the GIL
YIELD_S = 0.001               # s the stepper leaves the lock free at most when commands wait
SWITCH_INTERVAL_S = 0.0005    # s a thread holds the interpreter while others wait (Python's default: 5 ms)
MOTION_POLL_S = 0.001         # s between checks while a PTP/e waits for its axes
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
        # Protect mode is checked where variables are written (the twin's WriteGuard): whatever
        # expression, label or program names the variable, and for programs loaded from the network
        # whenever they run. Sessions hold the twin with ``for_client``.
        controller.write_guard.protected = PROTECTED_VARIABLES if protect else frozenset()
        controller.programs        # create the program buffers now, not lazily from a client thread
        self.trial = TrialCompiler(controller.robot)     # large uploads compile in a child process first
        self._lock = threading.Lock()
        self._waiting = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.overruns = 0          # times a real-time twin fell MAX_LAG_S behind and dropped the backlog
        self.error: str | None = None

    def protect_write(self, name: str) -> None:
        """Refuse (?3103) a network write to a protected variable before a binary write begins."""
        self.controller.write_guard.check(name.upper())

    def locked(self) -> "_Held":
        """Hold the twin between two controller cycles (``with host.locked(): ...``)."""
        return _Held(self)

    def for_client(self) -> "_Held":
        """Hold the twin for a network client's command: its writes, and the programs it installs,
        are the network's (checked by the twin's ``WriteGuard`` in protect mode)."""
        return _Held(self, client=True)

    def start(self) -> None:
        self._thread = threading.Thread(target=self._advance, name="hexaband-twin", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self.trial.close()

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


class StartingHost:
    """The twin's place while the server makes it (``TwinServer(factory=...)``), then the twin's host.

    Until :meth:`attach` every request that needs the twin is refused at once with ``?3106``
    (``codes.STARTING``) and ``?VR`` is answered, so no client waits while kernels compile elsewhere;
    afterwards every attribute is the attached :class:`TwinHost`'s.
    """

    def __init__(self) -> None:
        self._host: TwinHost | None = None
        self._stop = threading.Event()
        self.error: str | None = None

    @property
    def ready(self) -> bool:
        """True once the twin is attached."""
        return self._host is not None

    def attach(self, host: TwinHost) -> None:
        """Serve ``host`` from now on (started by the caller)."""
        self._host = host

    @property
    def stopped(self) -> bool:
        return self._host.stopped if self._host is not None else self._stop.is_set()

    def stop(self) -> None:
        self._stop.set()
        if self._host is not None:
            self._host.stop()

    def __getattr__(self, name: str):
        host = self.__dict__.get("_host")
        if host is None:
            raise ControllerRefused(STARTING, code_text(STARTING))
        return getattr(host, name)


class TwinServer:
    """The twin behind a TCP listener; its clients served by one event loop (:mod:`.serving`).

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
    max_per_peer : int, optional
        Connections one peer address may hold at once; default ``max_connections`` less one in
        ``PEER_RESERVE`` (28 of 32), so other peers keep slots. One more gets ``?3104`` and is disconnected.
    idle_timeout : float, optional
        s after which a connection that has sent nothing is closed; None (default) keeps idle
        connections open.
    partial_timeout : float
        s a begun line or binary frame may wait for its end; then the connection closes.
    factory : callable, optional
        Makes the twin in a background thread once the server listens (``sim-server`` on a cold
        kernel cache, where the kernels compile in another process first); meanwhile clients get
        ``?3106`` at once (:class:`StartingHost`). The twin it returns must have ``realtime=False``.

    Examples
    --------
    >>> with TwinServer(port=0, realtime=False) as server:      # doctest: +SKIP
    ...     ctl = hexaband.connect(server.url)
    """

    def __init__(self, robot: "Robot | None" = None, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 realtime: bool = True, controller=None, max_connections: int = MAX_CONNECTIONS,
                 protect: bool = False, log: str | None = None, max_per_peer: int | None = None,
                 idle_timeout: float | None = None, partial_timeout: float = PARTIAL_TIMEOUT_S,
                 factory=None):
        if factory is not None:
            if controller is not None:
                raise InputError("controller and factory: give one, the twin or how to make it")
        elif controller is None:
            from ..robot import load_robot
            from ..sim.controller import SimController

            controller = SimController(robot if robot is not None else load_robot(), realtime=False)
        elif controller.realtime:
            raise InputError("controller: give a twin with realtime=False; the server paces it")
        self._factory, self._realtime, self._protect = factory, realtime, protect
        if not 0 <= int(port) <= 65535:
            raise InputError(f"port {port}: give 0..65535 (0 picks a free port)")
        if isinstance(max_connections, bool) or not 1 <= int(max_connections) <= 1024:
            raise InputError(f"max_connections {max_connections}: give 1..1024")
        self.max_connections = int(max_connections)
        if max_per_peer is None:
            max_per_peer = self.max_connections - self.max_connections // PEER_RESERVE
        if isinstance(max_per_peer, bool) or not 1 <= int(max_per_peer) <= self.max_connections:
            raise InputError(f"max_per_peer {max_per_peer}: give 1..max_connections ({self.max_connections})")
        self.max_per_peer = int(max_per_peer)
        for what, value in (("idle_timeout", idle_timeout), ("partial_timeout", partial_timeout)):
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"{what} {value!r} s: give a finite time > 0" + (" or None" if what == "idle_timeout"
                                                                                else ""))
        self.idle_timeout = None if idle_timeout is None else float(idle_timeout)
        self.partial_timeout = float(partial_timeout)
        self.twin = StartingHost() if factory is not None else TwinHost(controller, realtime, protect)
        self.log = CommandLog(log) if log is not None else None
        self.warning = bind_warning(host)
        try:
            family = socket.AF_INET6 if ":" in host else socket.AF_INET
            self._listener = socket.create_server((host, int(port)), family=family)
        except OSError as exc:
            hint = "; ports below 1024 need privileges: try --port 0 (a free port)" if 0 < int(port) < 1024 else ""
            raise LinkError(f"cannot listen on {host}:{port}: {exc}{hint}") from exc
        self._loop: ConnectionLoop | None = None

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
        # A thread that computes (a compile, a long reply) hands the interpreter over after this long,
        # not Python's default 5 ms: a waiting client's query then runs within a fraction of a ms.
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL_S))
        if self._factory is None:
            self.twin.start()
        else:
            threading.Thread(target=self._make_twin, name="hexaband-twin-maker", daemon=True).start()
        self._loop = ConnectionLoop(self)
        self._loop.start()
        return self

    def _make_twin(self) -> None:
        """Make the twin with the factory, then serve it; a failure stops the server with its reason."""
        starting = self.twin
        try:
            controller = self._factory()
            if controller.realtime:
                raise InputError("factory: it must make a twin with realtime=False; the server paces it")
            host = TwinHost(controller, self._realtime, self._protect)
        except Exception as exc:    # noqa: BLE001 - the thread's boundary: the server stops with the reason
            starting.error = str(exc) if isinstance(exc, HexabandError) else f"{type(exc).__name__}: {exc}"
            starting.stop()
            return
        host.start()
        starting.attach(host)

    def serve_forever(self) -> None:
        """Serve until interrupted (Ctrl-C) or closed from another thread."""
        if self._loop is None:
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
        if self._loop is not None:
            self._loop.stop()
        with contextlib.suppress(OSError):                   # already closed
            self._listener.close()
        if self.log is not None:
            self.log.close()

    def __enter__(self) -> "TwinServer":
        return self.start() if self._loop is None else self

    def __exit__(self, *exc) -> None:
        self.close()

    def _overdue(self, now: float, heard: float, begun: float | None) -> str:
        """Why a connection is closed now ("" while it may stay): a partial line or frame too old, or
        nothing heard for the idle timeout."""
        if begun is not None and now - begun > self.partial_timeout:
            return f"a line or binary frame begun {now - begun:.0f} s ago did not end"
        if self.idle_timeout is not None and now - heard > self.idle_timeout:
            return f"idle for {now - heard:.0f} s"
        return ""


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
    """The twin's lock as a context manager that counts who waits for it (the stepper steps aside for
    them); held for a client, it marks what runs meanwhile as a network command (``WriteGuard``)."""

    __slots__ = ("_host", "_client")

    def __init__(self, host: TwinHost, client: bool = False):
        self._host = host
        self._client = client

    def __enter__(self) -> None:
        host = self._host
        host._waiting += 1
        host._lock.acquire()
        host._waiting -= 1
        if self._client:
            host.controller.write_guard.network = True

    def __exit__(self, *exc: object) -> None:
        if self._client:
            self._host.controller.write_guard.network = False
        self._host._lock.release()
