"""The console's core: carry out validated commands on the controller and build state frames.

Everything here runs in worker threads and holds the host's lock while it touches the controller.

E-stop is what an operator expects of the red button: a latched emergency stop. Where the back end
can raise its emergency-stop input (``capabilities.fault_injection``, the twin) it raises it (``inject_fault("estop")``): every axis latches its ES fault, the
robot stops as one (all profiles decelerate together along the path) and the motors are disabled
with their brakes on; nothing moves again until *clear faults* and *enable*. A controller on a link
cannot have its E-stop input raised by software, so there the console sends ``KILL`` for all axes
and latches its own emergency stop, which refuses motion until *clear faults*.

A continuous jog is hold-to-run: the page sends ``jog_hold`` while the button is held; if none
arrives for ``DEADMAN_S`` or the client that started it goes away, the jog is halted.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import HexabandError, UnreachablePoseError
from ..robot import Robot
from ..robot.reachability import require_reachable, require_reachable_line
from ..control import codes as B
from .commands import CommandRefusedError, Jog, ProgramText, Scope as ScopeCommand, Simple, Target, parse_command
from .frames import frame_message, mm_deg, si_pose
from .host import ControllerHost
from .runner import ProgramRunner
from .scope import DEFAULT_CHANNELS, Scope

__all__ = ["Console", "DEADMAN_S", "HOME_TOLERANCE"]

DEADMAN_S = 0.5          # s a continuous jog runs without a jog_hold from its client
HOME_TOLERANCE = 1e-6    # m and rad: how close to the home pose a finished home move must end
_MOTION_COMMANDS = {"home", "jog", "move_to", "enable", "program_run"}


class Console:
    """Commands and frames for one controller.

    Parameters
    ----------
    host : ControllerHost
        The controller, its lock and (for the twin) the thread that advances it.
    robot : Robot
    url : str
        The controller URL, for display.
    record_dir : Path
        Where scope recordings go.
    """

    def __init__(self, host: ControllerHost, robot: Robot, url: str, record_dir: Path):
        self.host = host
        self.robot = robot
        self.url = url
        self.scope = Scope(record_dir)
        self.runner = ProgramRunner(host, robot)
        self.estop_latched = False     # console-side latch (a controller on a link)
        self.estop_at: float | None = None   # perf_counter of the last E-stop, for the latency benchmark
        self._homing = False
        self._homed = False
        self._jog_client: str | None = None
        self._jog_deadline = 0.0
        with host.locked():
            ctl = host.controller
            self.scope.choose(ctl, ctl.state(), list(DEFAULT_CHANNELS))

    @property
    def ctl(self) -> Any:
        return self.host.controller

    # ----- commands -------------------------------------------------------------------------------
    def handle(self, message: Any, client: str = "") -> dict[str, Any]:
        """Carry out one message from a client; the reply says ``ok`` or gives the ``reason``."""
        ident = message.get("id") if isinstance(message, dict) else None
        try:
            command = parse_command(message)
            result = self._dispatch(command, client)
            return {"type": "reply", "id": ident, "cmd": command.cmd, "ok": True, "reason": None, "result": result}
        except CommandRefusedError as exc:
            reason = exc.reason
        except HexabandError as exc:
            reason = str(exc)
        except Exception as exc:     # noqa: BLE001 - a failing command must not take the console down
            first = str(exc).strip().splitlines()[:1]
            reason = f"internal error: {type(exc).__name__}: {first[0] if first else ''}"
        cmd = message.get("cmd") if isinstance(message, dict) else None
        return {"type": "reply", "id": ident, "cmd": cmd, "ok": False, "reason": reason, "result": None}

    def _dispatch(self, command: Any, client: str) -> Any:
        if command.cmd == "estop":
            return self.estop()
        if command.cmd in _MOTION_COMMANDS:
            self._refuse_motion(command.cmd)
        if isinstance(command, Jog):
            return self._jog(command, client)
        if isinstance(command, Target):
            return self._target(command)
        if isinstance(command, ScopeCommand):
            with self.host.locked():
                self.scope.choose(self.ctl, self.ctl.state(), command.channels)
            return {"channels": self.scope.channels}
        if isinstance(command, ProgramText):
            return (self.runner.dry_run if command.cmd == "program_check" else self.runner.start)(command.text,
                                                                                                 command.name)
        return self._simple(command, client)

    def _refuse_motion(self, what: str) -> None:
        if self.estop_latched:
            raise CommandRefusedError(f"{what} refused: emergency stop latched; clear faults first")
        if self.runner.running:
            raise CommandRefusedError(f"{what} refused: a program is running; halt or E-stop stops it")

    def _simple(self, command: Simple, client: str) -> Any:
        cmd, ctl = command.cmd, self.ctl
        if cmd == "jog_hold":
            if self._jog_client == client:
                self._jog_deadline = time.monotonic() + DEADMAN_S
            return None
        if cmd in ("halt", "jog_stop", "program_stop"):
            self.runner.abort()
            self._jog_client = None
            with self.host.locked():
                ctl.halt()
            return None
        if cmd == "record_start":
            with self.host.locked():
                return {"path": str(self.scope.start_recording(ctl))}
        if cmd == "record_stop":
            with self.host.locked():
                path = self.scope.stop_recording()
            return {"path": None if path is None else str(path)}
        if cmd == "home":
            self._move_pose(self.robot.home_pose, "home")
            self._homing = True
            return None
        with self.host.locked():
            if cmd == "enable":
                ctl.enable()
            elif cmd == "disable":
                self.runner.abort()
                ctl.disable()
            elif cmd == "clear_faults":
                ctl.clear_faults()
                self.estop_latched = False
        return None

    def _move_pose(self, target: np.ndarray, what: str) -> float:
        """A synchronised PTP of the pose axes to ``target`` (m, rad); the controller checks the target
        and the straight line to it (``move_to``) and refuses with the reasons."""
        with self.host.locked():
            return float(self.ctl.move_to(target))

    def estop(self) -> dict[str, Any]:
        """Emergency stop: latched on the twin's E-stop input, KILL plus a console latch on a link."""
        self.runner.abort()
        self._jog_client = None
        self._homing = False
        with self.host.locked():
            self.estop_at = time.perf_counter()
            if "estop" in self.ctl.capabilities.fault_injection:
                self.ctl.inject_fault("estop")
            else:
                self.ctl.kill()
                self.estop_latched = True
        return {"latched": True}

    def _jog(self, jog: Jog, client: str) -> Any:
        jog.check_step()
        axis = B.POSE_AXES[jog.index]
        unit = "deg/s" if jog.rotation else "mm/s"
        with self.host.locked():
            vel = float(self.ctl.variable("VEL", axis))
            if jog.speed > vel:
                raise CommandRefusedError(f"jog {jog.axis}: speed {jog.speed:g} {unit} is above the axis's "
                                          f"VEL {vel:g} {unit}")
            if jog.mode == "continuous":
                duration = self.ctl.jog([axis], velocity=jog.direction * jog.speed)
                self._jog_client, self._jog_deadline = client, time.monotonic() + DEADMAN_S
                return {"max_duration_s": duration}
            start = np.asarray(self.ctl.state().pose_command, dtype=np.float64)
        target = mm_deg(start)
        target[jog.index] += jog.step
        goal = si_pose(target)
        require_reachable(self.robot, goal, f"jog {jog.axis}")
        require_reachable_line(self.robot, start, goal, f"jog {jog.axis}")
        with self.host.locked():
            if np.any(np.abs(np.asarray(self.ctl.state().pose_command) - start) > 1e-9):
                raise CommandRefusedError(f"jog {jog.axis} refused: the pose command changed while it was checked")
            duration = self.ctl.move_axes([axis], [jog.step], relative=True, velocity=jog.speed)
        return {"duration_s": duration}

    def preview(self, target: Target) -> dict[str, Any]:
        """Whether ``target`` can be moved to from the present command, and every reason why not."""
        pose = si_pose(target.pose_mm_deg)
        if target.frame == "home":
            pose = self.robot.home_pose + pose
        with self.host.locked():
            start = np.asarray(self.ctl.state().pose_command, dtype=np.float64)
        at = self.robot.check(pose)
        reasons = list(at.reasons()) if not bool(at.ok) else []
        if not reasons:
            try:
                require_reachable_line(self.robot, start, pose, "move_to")
            except UnreachablePoseError as exc:
                reasons = [str(exc).splitlines()[0], *exc.reasons]
        return {"ok": not reasons, "reasons": reasons, "target_mm_deg": mm_deg(pose), "target_si": pose.tolist()}

    def _target(self, target: Target) -> Any:
        verdict = self.preview(target)
        if target.cmd == "preview":
            return verdict
        if not verdict["ok"]:
            raise CommandRefusedError("move_to refused: " + "; ".join(verdict["reasons"]))
        duration = self._move_pose(np.array(verdict["target_si"]), "move_to")
        return {"duration_s": duration, "target_mm_deg": verdict["target_mm_deg"]}

    # ----- clients and frames ---------------------------------------------------------------------
    def client_left(self, client: str) -> None:
        """A page went away: halt its continuous jog (hold-to-run); any other motion goes on."""
        if self._jog_client == client:
            self._halt_jog()

    def _halt_jog(self) -> None:
        self._jog_client = None
        with self.host.locked():
            self.ctl.halt()

    def frame(self) -> dict[str, Any]:
        """The present state as a frame; also enforces the jog dead-man and notes when homing ends."""
        if self._jog_client is not None and time.monotonic() > self._jog_deadline:
            self._halt_jog()
        ctl = self.ctl
        with self.host.locked():
            state = ctl.state()
            mst = [int(ctl.variable("MST", int(a))) for a in self.robot.axes]
            faults = [int(ctl.variable("FAULT", int(a))) for a in self.robot.axes]
            scope = self.scope.sample(ctl, state)
        if self._homing and not state.moving:
            self._homing = False
            self._homed = not state.faults and bool(
                np.all(np.abs(state.pose_command - self.robot.home_pose) < HOME_TOLERANCE))
        homed = self._homed or bool(getattr(ctl, "homed", False))
        extra = {"scope": scope, "program": self.runner.status, "estop": self.estop_latched or any(
            "ES" in f.names for f in state.faults), "jogging": self._jog_client is not None,
            "homing": self._homing}
        return frame_message(state, mst, faults, homed, extra)

    def close(self) -> None:
        """Stop the program, the recording and the host."""
        self.runner.abort()
        self.runner.join()
        with self.host.locked():
            self.scope.stop_recording()
        self.host.stop()
