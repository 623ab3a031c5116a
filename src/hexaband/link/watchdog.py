"""A watchdog on the controller: motion stops when the host's heartbeat stops.

Host-side stall detection over TCP is too slow to beat the position-error fault (DOMAIN.md §4), so
the controller itself watches a global variable the host changes regularly. The program checks it
every few controller cycles against TIME; when it has not changed for ``timeout_ms`` the program

1. stores the TIME of the trip (ms) in ``<heartbeat>_TRIP`` (0 until then),
2. ``KILL ALL``: every axis stops along its path with its KDEC profile (motors stay enabled, so the
   bands stay in tension while the platform decelerates),
3. with ``disable=True`` (the default) waits until no axis moves (at most ``settle_ms``) and then
   ``DISABLE ALL``: the drives switch off and the brakes hold the drums,
4. ends. The host restarts it after it has recovered (``start_watchdog`` again).
"""

from __future__ import annotations

import math
import re
import threading
from typing import Callable

from ..errors import InputError

__all__ = ["watchdog_program", "Heartbeat", "WATCHDOG_BUFFER", "trip_variable"]

WATCHDOG_BUFFER = 9
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def trip_variable(heartbeat: str) -> str:
    """The global that holds the TIME (ms) of a trip: ``<heartbeat>_TRIP``."""
    return f"{heartbeat.upper()}_TRIP"


def watchdog_program(timeout_ms: float, heartbeat: str = "WDOG_BEAT", disable: bool = True,
                     settle_ms: float = 2000.0, axes: int = 8) -> str:
    """ACSPL+ text of the watchdog program (for a program buffer, by default buffer 9).

    Parameters
    ----------
    timeout_ms : float
        ms without a change of the heartbeat after which all motion is killed; ≥ 10.
    heartbeat : str
        Name of the GLOBAL INT the host changes (declared by the program).
    disable : bool
        After the kill, disable all motors once no axis moves (brakes on).
    settle_ms : float
        ms to wait for the axes to stop before disabling anyway.
    axes : int
        Number of controller axes (0..axes-1) whose MST.#MOVE the program waits on.
    """
    if not (isinstance(timeout_ms, (int, float)) and math.isfinite(timeout_ms) and timeout_ms >= 10):
        raise InputError(f"watchdog timeout_ms {timeout_ms!r}: give a finite time ≥ 10 ms")
    if not (math.isfinite(settle_ms) and settle_ms > 0):
        raise InputError(f"watchdog settle_ms {settle_ms!r}: give a finite time > 0")
    if not isinstance(heartbeat, str) or not _NAME.match(heartbeat) or len(heartbeat) > 26:
        raise InputError(f"watchdog heartbeat {heartbeat!r}: give an ACSPL+ name (letters, digits, _; "
                         "not starting with a digit; at most 26 characters)")
    beat, trip = heartbeat.upper(), trip_variable(heartbeat)
    moving = " | ".join(f"MST({a}).#MOVE" for a in range(axes))
    lines = [
        f"! hexaband watchdog: all motion stops when {beat} has not changed for {timeout_ms:g} ms.",
        f"! On a trip: {trip} = TIME, KILL ALL"
        + (f", DISABLE ALL once still (at most {settle_ms:g} ms later)" if disable else "") + ", then the end.",
        f"GLOBAL INT {beat}",
        f"GLOBAL REAL {trip}",
        "INT LAST_BEAT",
        "REAL SEEN",
        "BLOCK",
        f"  LAST_BEAT = {beat}",
        "  SEEN = TIME",
        f"  {trip} = 0",
        "END",
        f"WHILE TIME - SEEN < {timeout_ms:g}",
        "  BLOCK",
        f"    IF {beat} <> LAST_BEAT",
        f"      LAST_BEAT = {beat}",
        "      SEEN = TIME",
        "    END",
        "  END",
        "END",
        f"{trip} = TIME",
        "KILL ALL",
    ]
    if disable:
        lines += [f"TILL ^({moving}), {settle_ms:g}", "DISABLE ALL"]
    lines.append("STOP")
    return "\n".join(lines) + "\n"


class Heartbeat:
    """A daemon thread that changes the heartbeat variable every ``period`` s.

    Parameters
    ----------
    send : callable(str)
        Sends one immediate command (``WDOG_BEAT=17``); a failure stops the thread (see ``error``).
    heartbeat : str
        The variable's name.
    period : float
        s between beats.
    on_stop : callable, optional
        Called once the thread has stopped beating (e.g. to close the heartbeat's connection).
    """

    def __init__(self, send: Callable[[str], object], heartbeat: str, period: float,
                 on_stop: Callable[[], object] | None = None):
        if not (math.isfinite(period) and period > 0):
            raise InputError(f"heartbeat period {period!r} s: give a finite time > 0")
        self._send, self.heartbeat, self.period = send, heartbeat.upper(), float(period)
        self.beats = 0
        self.error: Exception | None = None
        self._on_stop = on_stop
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="hexaband-heartbeat", daemon=True)

    def start(self) -> "Heartbeat":
        self._thread.start()
        return self

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def stop(self) -> None:
        """Stop beating (the watchdog on the controller then trips after its timeout)."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=5.0)

    def beat(self) -> None:
        """Send one beat now."""
        self.beats += 1
        self._send(f"{self.heartbeat}={self.beats % 1_000_000}")

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                try:
                    self.beat()
                except Exception as exc:     # the link failed: stop, and let the watchdog do its job
                    self.error = exc
                    return
                self._stop.wait(self.period)
        finally:
            if self._on_stop is not None:
                self._on_stop()
