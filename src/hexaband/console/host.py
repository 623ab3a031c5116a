"""The controller behind the console: one lock that serialises every command, and for the twin the
thread that advances it in real time.

The twin only advances when someone calls ``sleep``/``wait``; the console reuses the TCP server's
:class:`~hexaband.link.server.TwinHost`, which steps a ``realtime=False`` twin in short chunks paced to
the wall clock under a lock, so commands run between controller cycles. A controller on a link
(``acs://``) runs by itself; its host is only the lock (one request on the connection at a time).
"""

from __future__ import annotations

import threading
import time
from contextlib import AbstractContextManager, contextmanager
from typing import Any, Callable, Iterator, Protocol

from ..robot import Robot

__all__ = ["ControllerHost", "LinkHost", "LockedController", "open_host"]

POLL_S = 0.005        # s between checks while the program runner waits for motion to end


class ControllerHost(Protocol):
    """What the console needs from whatever runs the controller."""

    controller: Any

    def locked(self) -> AbstractContextManager[None]: ...

    def start(self) -> None: ...

    def stop(self) -> None: ...


class LinkHost:
    """A controller that runs on its own (over the link): a lock and nothing to advance.

    Parameters
    ----------
    controller : LinkController
    """

    def __init__(self, controller: Any):
        self.controller = controller
        self._lock = threading.RLock()

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the connection for one exchange."""
        with self._lock:
            yield

    def start(self) -> None:
        """Nothing to start: the controller keeps its own time."""

    def stop(self) -> None:
        """Close the connection (motors are disabled by the client's close)."""
        self.controller.close()


def open_host(url: str, robot: Robot, realtime: bool = True, twin: dict | None = None) -> ControllerHost:
    """The host for a controller URL: ``"sim"`` (a twin paced to the wall clock, or as fast as
    possible with ``realtime=False``) or ``"acs://host[:port]"``.

    Parameters
    ----------
    url : str
        Controller URL as for :func:`hexaband.connect`.
    robot : Robot
    realtime : bool
        For the twin: pace it to the wall clock (True, what an operator expects).
    twin : dict, optional
        For the twin: its settings (``plant``, ``temperature``, as ``connect("sim", ...)`` takes them).
    """
    from ..backends import connect
    from ..link.server import TwinHost

    if url == "sim":
        # The host paces the twin; the twin itself must not sleep inside the lock.
        return TwinHost(connect("sim", robot=robot, realtime=False, **(twin or {})), realtime=realtime)
    return LinkHost(connect(url, robot=robot))


class LockedController:
    """The controller seen from a worker thread (the program runner): every call holds the host's
    lock, and time passes on the wall clock while the host advances the twin.

    ``sleep`` and ``wait`` do not run the twin themselves (that would race the host's thread and,
    under the lock, stall every other command); they wait for the host to advance it.

    Parameters
    ----------
    host : ControllerHost
    stop : threading.Event, optional
        Set to make ``sleep`` and ``wait`` return early (the console is closing).
    """

    _WRAPPED_OBJECTS = ("programs",)

    def __init__(self, host: ControllerHost, stop: threading.Event | None = None, target: Any = None):
        self._host = host
        self._target = host.controller if target is None else target
        self._stop = stop or threading.Event()

    def __getattr__(self, name: str) -> Any:
        with self._host.locked():
            value = getattr(self._target, name)
        if name in self._WRAPPED_OBJECTS:
            return LockedController(self._host, self._stop, value)
        if callable(value):
            return self._locked_call(value)
        return value

    def _locked_call(self, method: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            with self._host.locked():
                return method(*args, **kwargs)
        return call

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of controller time (s) while the host advances the twin."""
        end = self.time + float(seconds)
        while not self._stop.is_set() and self.time < end - 1e-9:
            time.sleep(min(POLL_S, max(end - self.time, 0.0)))

    def wait(self, timeout: float = 60.0) -> None:
        """Wait until no axis moves, or ``timeout`` s of controller time pass."""
        end = self.time + float(timeout)
        while not self._stop.is_set() and self.moving and self.time < end:
            time.sleep(POLL_S)
