"""The console's referencing: :func:`hexaband.sim.homing.reference` in a worker thread, with progress.

Every controller call holds the console's lock (a :class:`~.host.LockedController`), so frames and
an E-stop get through while the search runs; halt, E-stop and the console's close abandon it. On
success the zero-offset setup is written to a copy of the robot file in the record folder
(``robot-referenced.toml``, the original is never changed) and the axes show as homed.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from ..robot import Robot
from ..motion.homing import IndexEncoders, reference, write_zero_offsets
from .commands import CommandRefusedError
from .host import ControllerHost, LockedController

__all__ = ["Referencing"]


class Referencing:
    """At most one referencing run at a time, and its status for the frames.

    Parameters
    ----------
    host : ControllerHost
    robot : Robot
    record_dir : Path
        Where the robot file's copy goes.
    encoders : IndexEncoders, optional
        The index pulses (default: at shaft angle 0).
    """

    def __init__(self, host: ControllerHost, robot: Robot, record_dir: Path, encoders: IndexEncoders | None = None):
        self.host, self.robot, self.record_dir = host, robot, Path(record_dir)
        self.encoders = encoders or IndexEncoders(robot)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.status: dict[str, Any] = {"phase": None, "fraction": 0.0, "latched": [False] * 6, "ok": None,
                                       "message": "", "result": None, "robot_file": None}

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> dict[str, Any]:
        if self.running:
            raise CommandRefusedError("referencing is already running")
        self._stop.clear()
        self.status = {**self.status, "phase": "starting", "fraction": 0.0, "latched": [False] * 6, "ok": None,
                       "message": ""}
        self._thread = threading.Thread(target=self._run, name="hexaband-referencing", daemon=True)
        self._thread.start()
        return {"started": True}

    def abort(self) -> None:
        self._stop.set()

    def join(self, timeout: float = 5.0) -> None:
        if self._thread is not None:
            self._thread.join(timeout)

    def _progress(self, status: dict[str, Any]) -> None:
        self.status = {**self.status, **status}

    def _run(self) -> None:
        ctl = LockedController(self.host, self._stop)
        try:
            result = reference(ctl, self.robot, self.encoders, on_progress=self._progress, stop=self._stop)
            path = write_zero_offsets(Path(self.robot.source), result.zero_offset_m,
                                      self.record_dir / "robot-referenced.toml")
            self.status = {**self.status, "phase": "done", "ok": True, "result": result.__dict__,
                           "robot_file": str(path), "message": f"zero offsets written to {path}"}
        except Exception as exc:     # noqa: BLE001 - whatever stops the procedure is shown to the operator
            self.status = {**self.status, "phase": "failed", "ok": False, "message": f"{type(exc).__name__}: {exc}"}
