"""The console's core: carry out validated commands on the controller and build state frames.

Everything here runs in worker threads and holds the host's lock while it touches the controller.

E-stop is what an operator expects of the red button: a latched emergency stop. Where the back end
can raise its emergency-stop input (``capabilities.fault_injection``, the twin) it raises it (``inject_fault("estop")``): every axis latches its ES fault, the
robot stops as one (all profiles decelerate together along the path) and the motors are disabled
with their brakes on; nothing moves again until *clear faults* and *enable*. A controller on a link
cannot have its E-stop input raised by software, so there the console sends ``KILL`` for all axes
and latches its own emergency stop, which refuses motion until *clear faults*.

A continuous jog is hold-to-run, per client: the page sends ``jog_hold`` while the button is held;
when none arrives from that client for ``DEADMAN_S``, or its socket closes, that client's jog axes
are halted (``HALT`` of those axes), while another client's jog goes on. While an E-stop is latched
every command that could move the robot is refused with that reason (enable, home, jog, move_to,
program_run, buffer_start, teach_goto, reference).

Every command, refusal, fault and clear goes to the event log (:mod:`.events`); the pivot point, the
work frame, the teach points and the feed override are the operator's session (:mod:`.workframes`),
saved in the record folder and read back on start.
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import HexabandError, UnreachablePoseError
from ..control import codes as B
from ..control.codes import code_text, error_of
from ..robot import Robot
from ..robot.reachability import require_reachable, require_reachable_line
from . import commands as C
from .commands import CommandRefusedError, Jog, ProgramText, Scope as ScopeCommand, Simple, Target, parse_command
from .events import EventLog
from .frames import frame_message, mm_deg, si_pose
from .host import ControllerHost
from .limits import LimitView, workspace_boundary
from .override import FeedOverride
from .reference import Referencing
from .runner import ProgramRunner
from .scope import DEFAULT_CHANNELS, Scope
from .teach import export_program
from .workframes import Session, from_work, jog_target, summary

__all__ = ["Console", "DEADMAN_S", "HOME_TOLERANCE"]

DEADMAN_S = 0.5          # s a continuous jog runs without a jog_hold from its client
HOME_TOLERANCE = 1e-6    # m and rad: how close to the home pose a finished home move must end
BOUNDARY_PERIOD_S = 1.0  # s between recomputations of the workspace boundary
_MOTION_COMMANDS = {"home", "jog", "move_to", "enable", "program_run", "buffer_start", "teach_goto", "reference"}
# Commands the event log leaves out: the page sends them many times a second or only reads.
_QUIET = {"jog_hold", "preview", "buffer_list", "teach_list", "events", "scope_capture"}
_LINE_COLUMN = re.compile(r"line (\d+), column (\d+)")
_ERROR_REPLY = re.compile(r"^\s*\?(\d{3,5})\s*$")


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
        # The in-process twin: its motion tables can be re-timed (feed override) and it models the
        # encoders' index pulses (referencing); over a link neither can be reached.
        capabilities = host.controller.capabilities
        self.twin = capabilities.motion_tables
        self.referencing = Referencing(host, robot, Path(record_dir)) if capabilities.index_pulses else None
        self.scope = Scope(record_dir)
        self.runner = ProgramRunner(host, robot)
        self.estop_latched = False     # the console's latch: set by its E-stop, cleared by clear faults
        self.estop_at: float | None = None   # perf_counter of the last E-stop, for the latency benchmark
        self._homing = False
        self._homed = False
        self._jogs: dict[str, tuple[list[int], float]] = {}    # client → (its jog axes, dead-man deadline)
        self.events = EventLog(Path(record_dir) / "events.jsonl")
        self.session_path = Path(record_dir) / "session.json"
        self.session = Session.load(self.session_path)
        self.override = FeedOverride(self.session.override_percent, robot)
        self._faults_seen: set[str] = set()
        self._limits = LimitView(robot)
        self._boundary: tuple[float, np.ndarray, list[list[float]]] = (-np.inf, np.zeros(6), [])
        self._time = 0.0
        with host.locked():
            ctl = host.controller
            self.scope.choose(ctl, ctl.state(), list(DEFAULT_CHANNELS))
        self.events.add("info", f"console started on {url} for robot {robot.config.name}")

    @property
    def ctl(self) -> Any:
        return self.host.controller

    # ----- commands -------------------------------------------------------------------------------
    def handle(self, message: Any, client: str = "") -> dict[str, Any]:
        """Carry out one message from a client; the reply says ``ok`` or gives the ``reason``."""
        ident = message.get("id") if isinstance(message, dict) else None
        if not isinstance(ident, (int, str)) or isinstance(ident, bool) or len(str(ident)) > 64:
            ident = None
        result = None
        try:
            command = parse_command(message)
            result = self._dispatch(command, client)
            if command.cmd not in _QUIET:
                self.events.add("command", _summary(command), self._time, client, command.cmd)
            return {"type": "reply", "id": ident, "cmd": command.cmd, "ok": True, "reason": None, "result": result}
        except CommandRefusedError as exc:
            reason, result = exc.reason, exc.result
        except HexabandError as exc:
            reason = str(exc)
        except RecursionError:
            reason = "message nested too deeply"
        except Exception as exc:     # noqa: BLE001 - a failing command must not take the console down
            first = str(exc).strip().splitlines()[:1]
            reason = f"internal error: {type(exc).__name__}: {first[0] if first else ''}"
        cmd = message.get("cmd") if isinstance(message, dict) else None
        cmd = cmd if isinstance(cmd, str) and len(cmd) <= 40 else None
        if cmd not in _QUIET:
            self.events.add("refusal", reason, self._time, client, cmd)
        return {"type": "reply", "id": ident, "cmd": cmd, "ok": False, "reason": reason, "result": result}

    def refuse(self, reason: str, client: str = "") -> dict[str, Any]:
        """The reply to a message that is not a command at all (not JSON, nested too deeply)."""
        self.events.add("refusal", reason, self._time, client, None)
        return {"type": "reply", "id": None, "cmd": None, "ok": False, "reason": reason, "result": None}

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
        if isinstance(command, Simple):
            return self._simple(command, client)
        return getattr(self, "_" + command.cmd)(command)

    def _refuse_motion(self, what: str) -> None:
        if self.estop_latched:
            raise CommandRefusedError(f"{what} refused: emergency stop latched; clear faults first")
        if self.runner.running:
            raise CommandRefusedError(f"{what} refused: a program is running; halt or E-stop stops it")
        if self.referencing is not None and self.referencing.running:
            raise CommandRefusedError(f"{what} refused: referencing is running; halt stops it")

    def _save_session(self) -> None:
        self.session.override_percent = self.override.percent
        self.session.save(self.session_path)

    # ----- terminal and buffers -------------------------------------------------------------------
    def _terminal(self, command: C.Terminal) -> dict[str, Any]:
        """One line to the controller; an error reply is a refusal carrying ``?NNNN`` and its text."""
        with self.host.locked():
            reply = self.ctl.terminal(command.line)
            m = _ERROR_REPLY.match(reply)
            text = self._explain(int(m.group(1))) if m else None
        if m:
            code = int(m.group(1))
            raise CommandRefusedError(f"?{code} {text}", {"line": command.line, "reply": reply, "code": code,
                                                          "text": text})
        return {"line": command.line, "reply": reply, "code": None, "text": None}

    def _explain(self, code: int) -> str:
        """The text of an error code: over the link the controller's own message for its last error
        (``??NNNN``), else the code's generic text."""
        if not self.twin:
            detail = self.ctl.terminal(f"??{code}")
            if not _ERROR_REPLY.match(detail):
                return detail
        return code_text(code)

    def _buffer_list(self) -> list[dict[str, Any]]:
        out = []
        with self.host.locked():
            ctl = self.ctl
            for b in range(C.BUFFER_COUNT):
                text = ctl.program_listing(b) if hasattr(ctl, "program_listing") else ctl.programs.listing(b)
                out.append({"buffer": b, "text": text, **ctl.program_status(b)})
        return out

    def _buffer_load(self, command: C.BufferLoad) -> dict[str, Any]:
        """Compile into a buffer; a compile error is refused with its line and column."""
        try:
            with self.host.locked():
                self.ctl.load_program(command.buffer, command.text)
        except HexabandError as exc:
            code, text = error_of(exc)
            line, column = getattr(exc, "line", 0), getattr(exc, "column", 0)
            if not line and (m := _LINE_COLUMN.search(text)):
                line, column = int(m.group(1)), int(m.group(2))
            raise CommandRefusedError(f"buffer {command.buffer}: ?{code} {text}",
                                      {"buffer": command.buffer, "code": code, "text": text, "line": line,
                                       "column": column}) from None
        return {"buffer": command.buffer, "compiled": True}

    def _buffer_start(self, command: C.Buffer) -> dict[str, Any]:
        with self.host.locked():
            self.ctl.start(command.buffer, command.label)
            return self.ctl.program_status(command.buffer)

    def _buffer_stop(self, command: C.Buffer) -> dict[str, Any]:
        with self.host.locked():
            self.ctl.stop(command.buffer)
            return self.ctl.program_status(command.buffer)

    # ----- override, frames, teach points, scope trigger -----------------------------------------
    def _override(self, command: C.Override) -> dict[str, Any]:
        if not self.twin and command.percent == 0:
            raise CommandRefusedError("override 0 %: over the link the console cannot hold a running move; "
                                      "give 1..150 % (it applies to the moves started from now on) or halt")
        with self.host.locked():
            self.override.set(self.ctl, command.percent, self.twin)
        self._save_session()
        return {"percent": self.override.percent, "running_move": self.twin}

    def _set_frames(self, command: C.Frames) -> dict[str, Any]:
        self.session.pivot_mm, self.session.work_mm_deg = list(command.pivot_mm), list(command.work_mm_deg)
        self._save_session()
        return {"pivot_mm": self.session.pivot_mm, "work_mm_deg": self.session.work_mm_deg}

    def _teach(self, command: C.Teach) -> Any:
        teach = self.session.teach
        if command.cmd != "teach_store" and command.name not in teach:
            raise CommandRefusedError(f"teach point {command.name!r} not stored; stored: "
                                      f"{', '.join(teach) or 'none'}")
        if command.cmd == "teach_store":
            with self.host.locked():
                teach[command.name] = mm_deg(np.asarray(self.ctl.state().pose_command))
        elif command.cmd == "teach_delete":
            del teach[command.name]
        else:
            target = Target(cmd="move_to", pose_mm_deg=teach[command.name], frame="absolute")
            return self._target(target)
        self._save_session()
        return dict(teach)

    _teach_store = _teach_delete = _teach_goto = _teach

    def _teach_export(self, command: C.TeachExport) -> dict[str, Any]:
        names = command.names if command.names is not None else list(self.session.teach)
        missing = [n for n in names if n not in self.session.teach]
        if missing or not names:
            raise CommandRefusedError(f"teach_export: {'not stored: ' + ', '.join(missing) if missing else 'no teach points'}")
        return {"toml": export_program(command.program, [(n, self.session.teach[n]) for n in names]),
                "name": command.program}

    def _scope_trigger(self, command: C.ScopeTrigger) -> dict[str, Any]:
        return self.scope.arm(command.channel, command.level, command.edge, command.pre_s, command.post_s)

    def _simple(self, command: Simple, client: str) -> Any:
        cmd, ctl = command.cmd, self.ctl
        if cmd == "jog_hold":
            if client in self._jogs:
                self._jogs[client] = (self._jogs[client][0], time.monotonic() + DEADMAN_S)
            return None
        if cmd == "jog_stop":
            self._halt_jog(client)
            return None
        if cmd in ("halt", "program_stop"):
            self.runner.abort()
            if self.referencing is not None:
                self.referencing.abort()
            self._jogs.clear()
            with self.host.locked():
                ctl.halt()
            return None
        if cmd == "buffer_list":
            return self._buffer_list()
        if cmd == "teach_list":
            return dict(self.session.teach)
        if cmd == "events":
            return list(self.events.recent)
        if cmd == "scope_disarm":
            self.scope.disarm()
            return None
        if cmd == "scope_capture":
            return self.scope.require_capture()
        if cmd == "reference":
            if self.referencing is None:
                raise CommandRefusedError("reference: the referencing procedure runs on the twin; a controller "
                                          "on a link references with its own homing program")
            return self.referencing.start()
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
        and the straight line to it (``move_to``) and refuses with the reasons. Over the link the feed
        override scales the move's profile (on the twin it re-times the running table)."""
        with self.host.locked():
            limits = None if self.twin else self.override.limits(self.ctl)
            return float(self.ctl.move_to(target, limits=limits))

    def estop(self) -> dict[str, Any]:
        """Emergency stop: latched on the twin's E-stop input, KILL plus a console latch on a link."""
        self.runner.abort()
        if self.referencing is not None:
            self.referencing.abort()
        self._jogs.clear()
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
        if jog.mode == "continuous" and jog.frame != "base":
            raise CommandRefusedError(f"jog {jog.axis}: a continuous jog runs in the base frame; jog the "
                                      f"{jog.frame} frame by steps")
        speed = jog.speed if self.twin else jog.speed * max(self.override.factor, 1e-3)
        with self.host.locked():
            vel = float(self.ctl.variable("VEL", axis))
            if jog.speed > vel:
                raise CommandRefusedError(f"jog {jog.axis}: speed {jog.speed:g} {unit} is above the axis's "
                                          f"VEL {vel:g} {unit}")
            if jog.mode == "continuous":
                for other, (axes, deadline) in list(self._jogs.items()):
                    if axis in axes and other != client:
                        del self._jogs[other]      # this client's jog of the axis replaces the other's
                duration = self.ctl.jog([axis], velocity=jog.direction * speed)
                axes = sorted(set(self._jogs.get(client, ([], 0.0))[0]) | {axis})
                self._jogs[client] = (axes, time.monotonic() + DEADMAN_S)
                return {"max_duration_s": duration}
            start = np.asarray(self.ctl.state().pose_command, dtype=np.float64)
        amount = jog.signed_step * (np.pi / 180.0 if jog.rotation else 1e-3)
        goal = jog_target(start, jog.index, amount, jog.frame, self.session)
        require_reachable(self.robot, goal, f"jog {jog.axis}")
        require_reachable_line(self.robot, start, goal, f"jog {jog.axis}")
        if jog.frame != "base":
            # A turn about the pivot or along the work frame moves several pose axes: a pose move
            # (the controller checks the target and the line from its present command).
            return {"duration_s": self._move_pose(goal, f"jog {jog.axis}")}
        with self.host.locked():
            if np.any(np.abs(np.asarray(self.ctl.state().pose_command) - start) > 1e-9):
                raise CommandRefusedError(f"jog {jog.axis} refused: the pose command changed while it was checked")
            duration = self.ctl.move_axes([axis], [jog.signed_step], relative=True, velocity=speed)
        return {"duration_s": duration}

    def preview(self, target: Target) -> dict[str, Any]:
        """Whether ``target`` can be moved to from the present command, and every reason why not."""
        pose = si_pose(target.pose_mm_deg)
        with self.host.locked():
            start = np.asarray(self.ctl.state().pose_command, dtype=np.float64)
        if target.frame == "home":
            pose = self.robot.home_pose + pose
        elif target.frame == "work":
            pose = from_work(pose, self.session, start)
        at = self.robot.check(pose)
        reasons = list(at.reasons()) if not bool(at.ok) else []
        if self.estop_latched:
            reasons.insert(0, "emergency stop latched: clear faults and enable before moving")
        elif self.runner.running:
            reasons.insert(0, "a program is running: the move would be refused until it ends")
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
        self._halt_jog(client)

    def _halt_jog(self, client: str) -> None:
        """Halt the axes of ``client``'s continuous jog (``HALT`` of those axes only)."""
        axes, _ = self._jogs.pop(client, ([], 0.0))
        if axes:
            letters = ",".join(B.AXIS_LETTERS[a] for a in axes)
            with self.host.locked():
                self.ctl.terminal(f"HALT ({letters})")
            if self.twin:
                self._jogs.clear()     # the twin stops every axis together, along the path: all jogs end

    def _note_faults(self, state: Any) -> None:
        """Fault history: each fault when it latches, and when it clears."""
        now = {f"axis {f.axis} band {f.band}: {', '.join(f.names)} (MERR {f.code} {f.text})".strip()
               for f in state.faults}
        for text in sorted(now - self._faults_seen):
            self.events.add("fault", text, self._time)
        for text in sorted(self._faults_seen - now):
            self.events.add("clear", text, self._time)
        self._faults_seen = now

    def _workspace(self, pose: np.ndarray) -> list[list[float]]:
        at, last, boundary = self._boundary
        if time.monotonic() - at > BOUNDARY_PERIOD_S and (not boundary or np.any(np.abs(pose[2:] - last[2:]) > 1e-4)):
            self._boundary = (time.monotonic(), pose.copy(), workspace_boundary(self.robot, pose))
        return self._boundary[2]

    def frame(self) -> dict[str, Any]:
        """The present state as a frame; also enforces the jog dead-man, the feed override and notes
        when homing ends and which faults latched or cleared."""
        lapsed = [c for c, (_, deadline) in self._jogs.items() if time.monotonic() > deadline]
        for client in lapsed:
            self._halt_jog(client)
        ctl = self.ctl
        with self.host.locked():
            if self.twin:
                self.override.update(ctl)
            state = ctl.state()
            mst = [int(ctl.variable("MST", int(a))) for a in self.robot.axes]
            faults = [int(ctl.variable("FAULT", int(a))) for a in self.robot.axes]
            # Each motor's reference, feedback and velocity (mm, mm/s of band), for the per-motor readouts.
            motors = {key: [float(ctl.variable(name, int(a))) for a in self.robot.axes]
                      for key, name in (("rpos_mm", "RPOS"), ("fpos_mm", "FPOS"), ("fvel_mm_s", "FVEL"))}
            scope = self.scope.sample(ctl, state)
        self._time = float(state.time)
        self._note_faults(state)
        if any("ES" in f.names for f in state.faults):
            self.estop_latched = True
        if self._homing and not state.moving:
            self._homing = False
            self._homed = not state.faults and bool(
                np.all(np.abs(state.pose_command - self.robot.home_pose) < HOME_TOLERANCE))
        # One snapshot of the referencing status per frame: its thread may finish while the frame is built.
        reference = None if self.referencing is None else self.referencing.status
        homed = self._homed or bool(getattr(ctl, "homed", False)) or bool(reference is not None and reference["ok"])
        pose = np.asarray(state.pose_feedback, dtype=np.float64)
        extra = {"scope": scope, "motors": motors, "program": self.runner.status, "estop": self.estop_latched,
                 "jogging": bool(self._jogs), "jog_clients": sorted(self._jogs), "homing": self._homing,
                 "override": {"percent": self.override.percent, "effective_percent": 100 * self.override.effective,
                              "held": self.override.held, "running_move": self.twin},
                 "limits": self._limits(pose, np.asarray(state.band_force, dtype=np.float64)),
                 "workspace_xy_m": self._workspace(np.asarray(state.pose_command, dtype=np.float64)),
                 "frames": summary(self.session, np.asarray(state.pose_command, dtype=np.float64)),
                 "teach": self.session.teach,
                 "reference": reference}
        return frame_message(state, mst, faults, homed, extra)

    def close(self) -> None:
        """Stop the program, the referencing, the recording and the host."""
        self.runner.abort()
        self.runner.join()
        if self.referencing is not None:
            self.referencing.abort()
            self.referencing.join()
        self.events.add("info", "console stopped", self._time)
        with self.host.locked():
            self.scope.stop_recording()
        self.host.stop()


def _summary(command: Any) -> str:
    """A command as one line for the event log (long texts are shortened)."""
    fields = command.model_dump(exclude={"id", "cmd"}, exclude_defaults=False)
    parts = []
    for key, value in fields.items():
        text = repr(value)
        parts.append(f"{key}={text if len(text) <= 80 else text[:77] + '...'}")
    return f"{command.cmd} " + " ".join(parts) if parts else command.cmd
