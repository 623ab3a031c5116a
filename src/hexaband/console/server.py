"""ConsoleServer: the controller, the console and uvicorn on one bound socket.

The socket is bound first (so port 0 gives a free port whose number the access policy and the
printed URL can use), then uvicorn serves the application on it, in the foreground
(:meth:`ConsoleServer.serve_forever`) or in a background thread (:meth:`ConsoleServer.start`, for
tests and benchmarks).
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from pathlib import Path

from ..errors import HexabandError, InputError
from ..robot import Robot
from .app import DEFAULT_RATE_HZ, create_app
from .core import Console
from .host import open_host
from .security import AccessPolicy

__all__ = ["ConsoleServer", "DEFAULT_PORT"]

DEFAULT_PORT = 8765
START_TIMEOUT_S = 10.0


def _bind(host: str, port: int) -> socket.socket:
    if not 0 <= int(port) <= 65535:
        raise InputError(f"port {port}: give 0..65535 (0 picks a free port)")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    try:
        sock = socket.create_server((host, int(port)), family=family, reuse_port=False)
    except OSError as exc:
        raise HexabandError(f"cannot listen on {host}:{port}: {exc}") from exc
    sock.set_inheritable(True)
    return sock


class ConsoleServer:
    """The operator console for one controller.

    Parameters
    ----------
    robot : Robot
    controller : str
        Controller URL: ``"sim"`` (the twin, paced to the wall clock) or ``"acs://host[:port]"``.
    host : str
        Address to bind; loopback unless told otherwise.
    port : int
        TCP port; 0 picks a free one (see :attr:`url`).
    token : str, optional
        Token every request must bring (generated when not given; :attr:`url` carries it).
    rate_hz : float
        State frames per second to each page.
    record_dir : Path
        Folder for scope recordings (HDF5).
    realtime : bool
        Pace the twin to the wall clock (False: as fast as possible, for tests).
    twin : dict, optional
        The twin's settings (``plant``, ``temperature``; see ``connect("sim", ...)``).
    no_token : bool
        Require no token (loopback only).
    """

    def __init__(self, robot: Robot, controller: str = "sim", host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 token: str | None = None, rate_hz: float = DEFAULT_RATE_HZ, record_dir: Path = Path("out/console"),
                 realtime: bool = True, twin: dict | None = None, no_token: bool = False):
        import uvicorn

        self._socket = _bind(host, port)
        bound_port = self._socket.getsockname()[1]
        try:
            self.policy = AccessPolicy(host, bound_port, token, no_token=no_token)
        except InputError:
            self._socket.close()
            raise
        self.host = open_host(controller, robot, realtime=realtime, twin=twin)
        self.console = Console(self.host, robot, controller, Path(record_dir))
        self.app = create_app(self.console, self.policy, rate_hz)
        config = uvicorn.Config(self.app, log_level="warning", lifespan="on", ws="websockets-sansio",
                                ws_ping_interval=5.0, ws_ping_timeout=10.0)
        self._server = uvicorn.Server(config)
        self._thread: threading.Thread | None = None
        self._closed = False
        self.host.start()

    @property
    def port(self) -> int:
        return self.policy.port

    @property
    def url(self) -> str:
        """The page's URL, with the token when one is required."""
        return self.policy.url()

    @property
    def origin(self) -> str:
        """The console's own origin (what its page sends as ``Origin``)."""
        return self.policy.url("").split("?")[0].rstrip("/")

    def ws_url(self) -> str:
        """The websocket URL, with the token when one is required."""
        return self.policy.url("/ws").replace("http://", "ws://", 1)

    def start(self) -> "ConsoleServer":
        """Serve in a background thread; returns once the server accepts connections."""
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [self._socket]},
                                        name="hexaband-console", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + START_TIMEOUT_S
        while not self._server.started:
            if time.monotonic() > deadline or not self._thread.is_alive():
                raise HexabandError("the console's web server did not start")
            time.sleep(0.01)
        return self

    def serve_forever(self) -> None:
        """Serve in the foreground until Ctrl-C."""
        try:
            with contextlib.suppress(KeyboardInterrupt):     # uvicorn re-raises the Ctrl-C it handled: a normal end
                self._server.run(sockets=[self._socket])
        finally:
            self.close()

    def close(self) -> None:
        """Stop the web server, the program, the recording and the controller (once)."""
        if self._closed:
            return
        self._closed = True
        self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self.console.close()
        with contextlib.suppress(OSError):                   # already closed by uvicorn
            self._socket.close()

    def __enter__(self) -> "ConsoleServer":
        return self.start() if self._thread is None else self

    def __exit__(self, *exc: object) -> None:
        self.close()
