"""The program runner: a motion program's dry run, and its run in a worker thread with progress.

The program's TOML text comes from the browser (nothing is read from the server's disk). The dry
run is :func:`~hexaband.motion.program.check_program` from the present pose command; a run checks
again, enables the motors and runs :func:`~hexaband.motion.program.run_program` on a
:class:`~.host.LockedController`, so every call of the program holds the console's lock. Stopping
(halt, E-stop, ``program_stop``) makes the next progress report abort the program.
"""

from __future__ import annotations

import threading
import tomllib
from typing import Any

from ..errors import HexabandError
from ..motion.program import CheckedProgram, ProgramRefusedError, check_program, parse_program, run_program
from ..robot import Robot
from .commands import CommandRefusedError
from .host import ControllerHost, LockedController

__all__ = ["ProgramRunner", "ProgramAbortedError"]


class ProgramAbortedError(HexabandError):
    """The operator stopped a running program (halt, E-stop or stop)."""


def _steps(checked: CheckedProgram) -> list[dict[str, Any]]:
    return [{"index": s.index, "label": s.label, "type": s.step.type, "ok": s.ok, "duration_s": s.duration,
             "problems": list(s.problems)} for s in checked.steps]


class ProgramRunner:
    """At most one program at a time, and what the browser shows of it.

    Parameters
    ----------
    host : ControllerHost
    robot : Robot
    """

    def __init__(self, host: ControllerHost, robot: Robot):
        self.host = host
        self.robot = robot
        self._abort = threading.Event()
        self._thread: threading.Thread | None = None
        self.status: dict[str, Any] = {"name": None, "running": False, "steps": [], "step": None,
                                       "fraction": 0.0, "ok": None, "message": ""}

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _check(self, text: str, name: str) -> CheckedProgram:
        try:
            program = parse_program(tomllib.loads(text), source=name)
        except tomllib.TOMLDecodeError as exc:
            raise CommandRefusedError(f"{name}: not TOML: {exc}") from None
        except HexabandError as exc:
            raise CommandRefusedError(str(exc)) from None
        ctl = LockedController(self.host, self._abort)
        try:
            return check_program(self.robot, program, ctl.state().pose_command, controller=ctl)
        except ProgramRefusedError as exc:
            raise CommandRefusedError(str(exc)) from None

    def dry_run(self, text: str, name: str) -> dict[str, Any]:
        """Plan and check every step; moves nothing. Refused with every failing step's reasons."""
        checked = self._check(text, name)
        return {"name": checked.program.name, "ok": checked.ok, "steps": _steps(checked)}

    def start(self, text: str, name: str) -> dict[str, Any]:
        """Check, enable and start the program in a worker thread; returns its dry-run steps."""
        if self.running:
            raise CommandRefusedError("a program is already running")
        checked = self._check(text, name)
        self._abort.clear()
        self.status = {"name": checked.program.name, "running": True, "steps": _steps(checked), "step": None,
                       "fraction": 0.0, "ok": None, "message": ""}
        self._thread = threading.Thread(target=self._run, args=(checked,), name="hexaband-program", daemon=True)
        self._thread.start()
        return {"name": checked.program.name, "steps": self.status["steps"]}

    def abort(self) -> None:
        """Stop the running program at its next progress report (motion is stopped by the caller)."""
        self._abort.set()

    def join(self, timeout: float = 5.0) -> None:
        if self._thread is not None:
            self._thread.join(timeout)

    def _progress(self, step: Any, fraction: float) -> None:
        if self._abort.is_set():
            raise ProgramAbortedError("program stopped by the operator")
        self.status = {**self.status, "step": step.index, "fraction": float(fraction)}

    def _run(self, checked: CheckedProgram) -> None:
        ctl = LockedController(self.host, self._abort)
        try:
            ctl.enable()
            result = run_program(ctl, checked, on_progress=self._progress)
            failed = [s for s in result.steps if not s.ok]
            message = failed[0].message if failed else ""
            self.status = {**self.status, "running": False, "ok": result.ok, "message": message}
        except Exception as exc:     # noqa: BLE001 - whatever stops the program is shown to the operator
            self.status = {**self.status, "running": False, "ok": False, "message": f"{type(exc).__name__}: {exc}"}
