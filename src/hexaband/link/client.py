"""LinkController: the Controller API over the text protocol (``hexaband.connect("acs://host:port")``).

It drives an ACS SPiiPlus controller running the robot's CONNECT program, or hexaband's twin server
(``hexaband sim-server``), with plain ACSPL+ lines. What the protocol cannot give is said where it
matters: band forces are not measured (NaN), there is no true pose, a move's duration is not
reported (NaN), faults cannot be injected.

Units as in the twin: SI (m, rad, s) at the API, the controller's user units (mm, deg, ms) on the wire.
"""

from __future__ import annotations

import math
import re
import time as wallclock
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..control import codes as B
from ..control.api import Capabilities
from ..control.channels import AXIS_CHANNELS, parse_channel
from ..control.recording import Recording
from ..control.state import ControllerState, Fault
from ..errors import ControllerRefused, InputError, UnreachablePoseError
from ..motion.plan import require_feasible_poses
from ..motion.ptp import plan_pose_ptp
from ..robot import Robot
from ..robot.arrays import as_batch
from ..robot.reachability import require_reachable, require_reachable_line
from ..units import counts_from_lengths, pose_from_user, user_from_pose
from .connection import Connection
from .protocol import DEFAULT_PORT, LinkError, LinkRefused, format_number
from .watchdog import WATCHDOG_BUFFER, Heartbeat, trip_variable, watchdog_program

__all__ = ["LinkController", "parse_url"]

_URL = re.compile(r"^acs://(?P<host>\[[^\]]+\]|[^:/\s]+)(?::(?P<port>\d+))?/?$", re.IGNORECASE)
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
LIMIT_KEYS = {"translation_velocity": "VEL", "translation_acceleration": "ACC", "translation_jerk": "JERK",
              "rotation_velocity": "VEL", "rotation_acceleration": "ACC", "rotation_jerk": "JERK"}
DC_MAX_VARIABLES = 10          # the controller's limit per DC
DC_ARRAY = "HB_DC"             # prefix of the GLOBAL REAL arrays record() collects into
STATUS_CYCLES = 3              # controller cycles after a motion command before MST shows it
STANDSTILL_MM_S = 0.2          # mm/s: a motor this slow stands still (the twin's engine.STANDSTILL_VEL)
SETTLE_S = 0.2                 # s: longest hold for standstill before disable (the twin's engine.SETTLE_MAX)
DEFAULT_CAPACITY = 10_000     # samples of a recording when record() is given no capacity
CAPABILITIES = Capabilities(backend="acs", channels=("time", *AXIS_CHANNELS), max_channels=DC_MAX_VARIABLES - 1,
                            fault_injection=(), band_forces=False, true_pose=False, planned_duration=False,
                            simulated_time=False)


def parse_url(url: str) -> tuple[str, int]:
    """``acs://host[:port]`` → (host, port); the port defaults to the controller's 701."""
    m = _URL.match(url.strip())
    if m is None:
        raise InputError(f"controller URL {url!r} not understood; write acs://host or acs://host:port")
    port = int(m.group("port") or DEFAULT_PORT)
    if not 0 < port <= 65535:
        raise InputError(f"controller URL {url!r}: port {port} outside 1..65535")
    return m.group("host").strip("[]"), port


class LinkController:
    """A controller on the other end of a TCP link, behind the same API as the twin.

    Parameters
    ----------
    robot : Robot
        The robot the controller drives (its file must match the controller's CONNECT program).
    host : str
    port : int
        Default 701.
    timeout : float
        s to wait for each reply.
    poll : float
        s between status polls in wait() and wait_program().
    """

    realtime = True     # a real controller (and the twin server) runs on the wall clock

    def __init__(self, robot: Robot, host: str, port: int = DEFAULT_PORT, timeout: float = 10.0,
                 poll: float = 0.01):
        self.robot = robot
        self.pose_axes = np.array(B.POSE_AXES, dtype=np.int64)
        self.poll = float(poll)
        self.link = Connection(host, port, timeout)
        self._tx = robot.transmission("full")
        self._last_feedback = robot.home_pose.copy()
        self._homed = False
        self._recording: Recording | None = None
        self.heartbeat: Heartbeat | None = None
        self._watchdog_buffer = WATCHDOG_BUFFER
        self.cycle_time = float(robot.config.controller.cycle_time)
        self._motion_sent = -math.inf

    @property
    def capabilities(self) -> Capabilities:
        """Over the link: axis variables only (no band forces, no true pose, no fault injection)."""
        return CAPABILITIES

    # ----- the wire -----------------------------------------------------------------------------
    def terminal(self, line: str) -> str:
        """Send one ACSPL+ line as a terminal would and return the reply text (``?NNNN`` on error)."""
        return self.link.exchange([line])

    def command(self, line: str) -> str:
        """Send one ACSPL+ line and return the reply text; LinkError for an error reply."""
        return self.link.request(line)

    def query(self, expression: str) -> float:
        """The value of one ACSPL+ expression (``FPOS(0)``) as a float."""
        reply = self.link.request("?" + expression)
        try:
            return float(reply)
        except ValueError:
            raise LinkError(f"reply {reply[:80]!r} to ?{expression} is not a number", command="?" + expression) \
                from None

    def read(self, name: str) -> "float | NDArray[np.float64]":
        """A controller variable by its ACSPL+ name (``"RPOS(0)"``, ``"X_APOS"``, a global or its element),
        user units; a bare array name gives the array (rows by CR, values by spaces in the reply)."""
        reply = self.link.request("?" + name)
        try:
            rows = [[float(v) for v in row.split()] for row in reply.split("\r") if row.strip()]
        except ValueError:
            raise LinkError(f"reply {reply[:80]!r} to ?{name} is not a number", command="?" + name) from None
        if len(rows) == 1 and len(rows[0]) == 1:
            return rows[0][0]
        return np.array(rows)

    def write(self, name: str, value: float) -> None:
        """Assign a writable controller variable or a global (``"VEL(X)"``, ``"MYVAR(2)"``), user units."""
        number = float(value)
        if not math.isfinite(number):
            raise InputError(f"write {name}: value {value!r}; give a finite number")
        if any(ch in name for ch in "\r\n;"):
            raise InputError(f"write: name {name!r} must be one variable, not several statements")
        self.command(f"{name}={format_number(number)}")

    def _values(self, name: str, axes: Sequence[int]) -> NDArray[np.float64]:
        return np.array([self.query(f"{name}({int(a)})") for a in axes])

    # ----- time ---------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Controller time (TIME), s."""
        return self.query("TIME") / 1000.0

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` of controller time pass: wait that long on the wall clock, then on until the
        controller's TIME shows it (a twin server on a busy machine can fall behind the wall clock)."""
        if not np.isfinite(seconds) or seconds < 0:
            raise InputError(f"sleep: {seconds} s; give a finite time ≥ 0")
        end = self.time + seconds
        wallclock.sleep(seconds)
        give_up = wallclock.monotonic() + seconds + self.link.timeout
        while (behind := end - self.time) > 0:
            if wallclock.monotonic() > give_up:
                raise LinkError(f"sleep: the controller's TIME is still {behind:.3f} s short of {seconds} s "
                                f"after {seconds + self.link.timeout:.1f} s of wall time")
            wallclock.sleep(min(behind, 0.01))

    @property
    def moving(self) -> bool:
        """True while any axis has MST.#MOVE set.

        The controller updates MST once per cycle, so right after a motion command this first waits
        ``STATUS_CYCLES`` controller cycles (wall time) for the bits to show the new motion.
        """
        fresh = self._motion_sent + STATUS_CYCLES * self.cycle_time - wallclock.monotonic()
        if fresh > 0:
            wallclock.sleep(fresh)
        return bool(self.query(" | ".join(f"MST({a}).#MOVE" for a in range(8))))

    def _motion(self, line: str) -> str:
        """Send a motion command; the next status poll waits for the controller to show it."""
        try:
            return self.command(line)
        finally:
            self._motion_sent = wallclock.monotonic()

    def axis_moving(self, axis: int) -> bool:
        """MST(axis).#MOVE."""
        return bool(self.query(f"{self._variable('MST', axis)}.#MOVE"))

    def wait(self, timeout: float = 60.0) -> None:
        """Poll until no axis moves or ``timeout`` s of wall time pass (then return, as the twin does)."""
        end = wallclock.monotonic() + timeout
        while self.moving and wallclock.monotonic() < end:
            wallclock.sleep(self.poll)

    # ----- enable / disable ---------------------------------------------------------------------
    def _axes(self, axes: Sequence[int] | None) -> str:
        chosen = [int(a) for a in (self.robot.axes if axes is None else axes)]
        bad = [a for a in chosen if not 0 <= a <= 7]
        if bad or not chosen:
            raise InputError(f"axes {list(chosen)}: give controller axes 0..7")
        return "(" + ",".join(str(a) for a in chosen) + ")"

    def enable(self, axes: Sequence[int] | None = None) -> None:
        """``ENABLE`` the motors of ``axes`` (default the robot's six motor axes)."""
        self.command(f"ENABLE {self._axes(axes)}")

    def disable(self, axes: Sequence[int] | None = None, force: bool = False) -> None:
        """``DISABLE`` the motors of ``axes`` (default the robot's six motor axes); brakes hold the drums.

        As the twin's ``disable``: during motion the robot is first stopped as one (``KILL ALL``: the
        controller's stop along the path), the drives hold until every motor stands still
        (|FVEL| ≤ ``STANDSTILL_MM_S`` or ``SETTLE_S``), then ``DISABLE`` is sent. ``force=True``
        sends ``DISABLE`` at once, which on a moving band robot lets the bands go slack.
        """
        group = self._axes(axes)
        if not force and self.moving:
            self._motion("KILL ALL")
            self.wait()
            end = wallclock.monotonic() + SETTLE_S
            while wallclock.monotonic() < end and np.any(np.abs(self._values("FVEL", self.robot.axes)) > STANDSTILL_MM_S):
                wallclock.sleep(self.poll)
        self.command(f"DISABLE {group}")

    @property
    def enabled(self) -> NDArray[np.bool_]:
        """Per band: MST.#ENABLE of its motor axis."""
        return np.array([bool(self.query(f"MST({a}).#ENABLE")) for a in self.robot.axes])

    # ----- motion -------------------------------------------------------------------------------
    def _pose_command_user(self) -> NDArray[np.float64]:
        return self._values("APOS", self.pose_axes)

    def move_to(self, pose: ArrayLike, limits: dict[str, float] | None = None) -> float:
        """Start a synchronised PTP of the pose axes X Y Z A B C to ``pose`` (m, rad).

        The target is checked with ``robot.check`` before anything is sent, then the straight line
        from the present command, then the PTP the controller will run (its VEL, ACC, JERK) in band
        space as the planner checks it: if it must slow down, the pose axes' VEL, ACC, DEC and JERK
        are scaled for this move (and restored after it); if no slowing down helps it is refused. ``limits`` (user units, keys as for the twin:
        ``translation_velocity`` mm/s, ``rotation_acceleration`` deg/s², ...) set the pose axes' VEL,
        ACC (and DEC), JERK for this move and are restored right after the PTP.

        Returns
        -------
        float
            NaN: the controller does not report a planned duration.

        Raises
        ------
        UnreachablePoseError
            Nothing was sent (or only queries of the present command).
        LinkError
            The controller refused (?3254 motors disabled, ?3065 motion in progress, ...).
        """
        target = as_batch(pose, "pose", unit="m and rad")
        if target.shape != (6,):
            raise InputError(f"pose: shape {target.shape}; give one pose of 6 values")
        require_reachable(self.robot, target, "move_to")
        overrides = self._limit_overrides(limits)
        start = pose_from_user(self._pose_command_user())
        require_reachable_line(self.robot, start, target, "move_to")
        overrides = self._feasible_overrides(start, target, overrides)
        user = user_from_pose(target)
        line = f"PTP {self._axes(self.pose_axes)}, " + ", ".join(format_number(v) for v in user)
        self._with_settings(overrides, lambda: self._motion(line))
        return math.nan

    def _feasible_overrides(self, start: NDArray[np.float64], target: NDArray[np.float64],
                            overrides: dict[tuple[str, int], float]) -> dict[tuple[str, int], float]:
        """The planner's band-space check of the PTP the controller will run (its VEL, ACC, JERK per pose
        axis with ``overrides``); the overrides that slow it down until it passes.

        Raises
        ------
        InfeasibleMotionError
            No slowing down helps; nothing was sent.
        """
        profile = {name: np.array([overrides.get((name, int(a)), self.variable(name, int(a))) for a in self.pose_axes])
                   for name in ("VEL", "ACC", "JERK")}
        # The user → SI map is linear: limits per s, s², s³ convert as positions do.
        plan = plan_pose_ptp(self.robot, start, target, pose_from_user(profile["VEL"]), pose_from_user(profile["ACC"]),
                             pose_from_user(profile["JERK"]), cycle_time=self.cycle_time).require("move_to")
        if plan.scale >= 1.0:
            return overrides
        s = plan.scale
        scaled = dict(overrides)
        for k, a in enumerate(int(x) for x in self.pose_axes):
            scaled[("VEL", a)] = float(profile["VEL"][k] * s)
            scaled[("ACC", a)] = scaled[("DEC", a)] = float(profile["ACC"][k] * s**2)
            scaled[("JERK", a)] = float(profile["JERK"][k] * s**3)
        return scaled

    def _limit_overrides(self, limits: dict[str, float] | None) -> dict[tuple[str, int], float]:
        """{(variable, axis): value} for move_to's ``limits``."""
        out: dict[tuple[str, int], float] = {}
        for key, value in (limits or {}).items():
            if key not in LIMIT_KEYS:
                raise InputError(f"limits: {key!r} not known; allowed: {', '.join(sorted(LIMIT_KEYS))}")
            if not np.isfinite(value) or value <= 0:
                raise InputError(f"limits: {key} = {value}; give a positive number")
            axes = self.pose_axes[:3] if key.startswith("translation") else self.pose_axes[3:]
            names = ("ACC", "DEC") if LIMIT_KEYS[key] == "ACC" else (LIMIT_KEYS[key],)
            for name in names:
                for a in axes:
                    out[(name, int(a))] = float(value)
        return out

    def _with_settings(self, settings: dict[tuple[str, int], float], action) -> None:
        """Run ``action`` with axis variables temporarily set, restoring them afterwards."""
        saved = {key: self.variable(*key) for key in settings}
        try:
            for (name, axis), value in settings.items():
                self.set_variable(name, axis, value)
            action()
        finally:
            for (name, axis), value in saved.items():
                self.set_variable(name, axis, value)

    def move_axes(self, axes: Sequence[int], positions: Sequence[float], relative: bool = False,
                  velocity: float | None = None) -> float:
        """``PTP`` of any axes to positions in user units (mm, deg); ``/r`` relative, ``/v`` with ``velocity``.

        A target that moves pose axes is checked with ``robot.check`` first. Returns NaN (no duration
        is reported).
        """
        axes = [int(a) for a in axes]
        values = np.asarray(positions, dtype=float)
        if any(not 0 <= a <= 7 for a in axes) or len(set(axes)) != len(axes) or len(axes) != len(values):
            raise InputError(f"move_axes: axes {axes} must be distinct axes 0..7, one position each "
                             f"(got {len(values)} positions)")
        if not np.all(np.isfinite(values)):
            raise InputError(f"move_axes: positions {list(positions)} must be finite")
        if velocity is not None and (not np.isfinite(velocity) or velocity <= 0):
            raise InputError(f"move_axes: velocity {velocity}; give a finite velocity > 0")
        if any(a in B.POSE_AXES for a in axes):
            user = self._pose_command_user()
            for a, v in zip(axes, values):
                if a in B.POSE_AXES:
                    k = B.POSE_AXES.index(a)
                    user[k] = user[k] + v if relative else v
            target = pose_from_user(user)
            require_reachable(self.robot, target, "move_axes")
        switches = ("r" if relative else "") + ("v" if velocity is not None else "")
        args = [format_number(v) for v in values] + ([format_number(velocity)] if velocity is not None else [])
        self._motion(f"PTP{'/' + switches if switches else ''} {self._axes(axes)}, " + ", ".join(args))
        return math.nan

    def move_axes_along(self, axes: Sequence[int], positions: ArrayLike) -> float:
        """Stream a path of any axes sampled at the controller cycle (user units) as ``PATH/t`` with one
        ``POINT`` per cycle and ``ENDS``; returns its duration (s). The controller checks speeds and
        limits; a refusal raises LinkError (the twin starts the path at ENDS)."""
        path = np.asarray(positions, dtype=np.float64)
        axes = [int(a) for a in axes]
        if path.ndim != 2 or path.shape[1] != len(axes) or len(path) < 1 or not np.all(np.isfinite(path)):
            raise InputError(f"move_axes_along: positions of shape {path.shape} for axes {axes}; give (n, "
                             f"{len(axes)}) finite samples")
        group = self._axes(axes)
        self.command(f"PATH/t {group}, {format_number(self.cycle_time * 1e3)}")
        for row in path:
            self.command(f"POINT {group}, " + ", ".join(format_number(v) for v in row))
        self._motion(f"ENDS {group}")
        return float(len(path) * self.cycle_time)

    def move_along(self, poses: ArrayLike) -> float:
        """Stream a pose trajectory sampled at the controller cycle (m, rad) to the pose axes; every
        sample is checked with ``robot.check`` and the whole stream in band space
        (``motion.plan.require_feasible_poses``) before anything is sent."""
        path = as_batch(poses, "poses", unit="m and rad")
        if path.ndim != 2 or len(path) < 2:
            raise InputError(f"poses: shape {path.shape}; give (n, 6) samples with n ≥ 2")
        verdict = self.robot.check(path)
        if not np.all(verdict.ok):
            k = int(np.flatnonzero(~verdict.ok)[0])
            raise UnreachablePoseError(f"move_along refused: sample {k} is not reachable", verdict.reasons(k))
        current = pose_from_user(self._pose_command_user())
        require_feasible_poses(self.robot, np.vstack([current, path]), self.cycle_time, "move_along")
        user = np.array([user_from_pose(p) for p in path])
        return self.move_axes_along(self.pose_axes, user)

    def set_defcon(self, axis: int, value: float) -> None:
        """``MFLAGS(axis).#DEFCON = value`` (the controller refuses it while the motor is enabled)."""
        self.command(f"MFLAGS({int(axis)}).#DEFCON={1 if value else 0}")

    def jog(self, axes: Sequence[int], velocity: float | None = None) -> float:
        """``JOG`` axes at ``velocity`` (user units/s, sign = direction; default +VEL) until HALT or KILL."""
        if velocity is not None and (not np.isfinite(velocity) or velocity == 0):
            raise InputError(f"jog: velocity {velocity}; give a finite, non-zero velocity")
        tail = "" if velocity is None else f", {format_number(velocity)}"
        self._motion(f"JOG{'/v' if velocity is not None else ''} {self._axes(axes)}{tail}")
        return math.nan

    def halt(self) -> None:
        """``HALT ALL``: stop with each axis's DEC; motors stay enabled."""
        self._motion("HALT ALL")

    def kill(self) -> None:
        """``KILL ALL``: stop with each axis's KDEC; motors stay enabled."""
        self._motion("KILL ALL")

    def home(self) -> None:
        """Move to the robot's home pose and wait (the encoders must already be referenced)."""
        self.move_to(self.robot.home_pose)
        self.wait()
        self._homed = True

    @property
    def homed(self) -> bool:
        return self._homed

    # ----- faults -------------------------------------------------------------------------------
    @property
    def faults(self) -> list[Fault]:
        """Latched faults from FAULT and MERR of the eight axes (two binary reads)."""
        fault, merr = (self.link.read_array(v, 0, 7, real=False).astype(np.int64) for v in ("FAULT", "MERR"))
        return self._faults_of(fault, merr)

    def clear_faults(self) -> None:
        """``FCLEAR ALL``: clear latched faults whose cause has gone (motors stay disabled)."""
        self.command("FCLEAR ALL")

    def inject_fault(self, kind: str, band: int | None = None) -> None:
        """Not available over the link: faults come from the hardware (ControllerRefused 3105)."""
        raise ControllerRefused(B.NOT_AVAILABLE, f"inject_fault({kind!r}) is a twin feature; a controller on a "
                                "link cannot inject faults (capabilities.fault_injection is empty)")

    # ----- controller variables -----------------------------------------------------------------
    @staticmethod
    def _variable(name: str, axis: int | str) -> str:
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError(f"variable {name!r}: give an ACSPL+ name such as VEL or FPOS")
        if isinstance(axis, str):
            if len(axis) != 1 or axis.upper() not in B.AXIS_LETTERS:
                raise InputError(f"{name}({axis!r}): axis must be 0..7 or one of {B.AXIS_LETTERS}")
            axis = B.AXIS_LETTERS.index(axis.upper())
        if not float(axis).is_integer() or not 0 <= int(axis) <= 7:
            raise InputError(f"{name}({axis}): axis must be 0..7")
        return f"{name.upper()}({int(axis)})"

    def variable(self, name: str, axis: int | str) -> float:
        """A per-axis controller variable (``?VEL(0)``) in user units or bits."""
        return self.query(self._variable(name, axis))

    def set_variable(self, name: str, axis: int | str, value: float) -> None:
        """Write a per-axis setting (``VEL(0)=50``); the controller refuses read-only or bad values."""
        if not np.isfinite(value):
            raise InputError(f"{name}({axis}) = {value}: give a finite value")
        self.command(f"{self._variable(name, axis)}={format_number(value)}")

    # ----- programs -----------------------------------------------------------------------------
    @staticmethod
    def _buffer(buffer: int) -> int:
        if not float(buffer).is_integer() or not 0 <= int(buffer) <= 63:
            raise InputError(f"buffer {buffer!r}: give a buffer number 0..63 (the controller has fewer)")
        return int(buffer)

    def load_program(self, buffer: int, text: str) -> None:
        """Write ACSPL+ ``text`` into a buffer (``#nW`` … ``#``); LinkError names line and column of a
        compile error."""
        lines = text.splitlines()
        if any(line.strip() == "#" for line in lines):
            raise InputError("program text: a line holding only '#' would end the buffer write early")
        reply = self.link.exchange([f"#{self._buffer(buffer)}W", *lines, "#"])
        if reply.startswith("?"):
            code = int(reply[1:]) if reply[1:].isdigit() else None
            if code is None:
                raise LinkError(reply, None, f"#{buffer}W")
            raise LinkRefused(code, self.link.request(f"??{code}"), f"#{buffer}W")

    def program_listing(self, buffer: int) -> str:
        """The program text held in a buffer (``#nL``)."""
        return self.command(f"#{self._buffer(buffer)}L").replace("\r", "\n")

    def start(self, buffer: int, label: str | None = None) -> None:
        """``START n`` (or ``START n, LABEL``)."""
        if label is not None and not _NAME.match(label):
            raise InputError(f"label {label!r}: give an ACSPL+ label name")
        self.command(f"START {self._buffer(buffer)}" + (f", {label}" if label else ""))

    def stop(self, buffer: int) -> None:
        """``STOP n``."""
        self.command(f"STOP {self._buffer(buffer)}")

    def program_status(self, buffer: int) -> dict[str, object]:
        """``running``, ``line`` (last executed, 1-based), ``error`` (text or None), ``error_code`` (int or None)."""
        reply = self.command(f"#{self._buffer(buffer)}S")
        try:
            running, line, code = (int(v) for v in reply.split())
        except ValueError:
            raise LinkError(f"status reply {reply!r} is not 'running line error_code'", command=f"#{buffer}S") \
                from None
        error = self.link.request(f"??{code}") if code else None
        return {"running": bool(running), "line": line, "error": error, "error_code": code or None}

    def wait_program(self, buffer: int, timeout: float = 60.0) -> None:
        """Poll until the buffer's program stops or ``timeout`` s of wall time pass."""
        end = wallclock.monotonic() + timeout
        while self.program_status(buffer)["running"] and wallclock.monotonic() < end:
            wallclock.sleep(self.poll)

    # ----- watchdog -----------------------------------------------------------------------------
    def start_watchdog(self, timeout: float, buffer: int = WATCHDOG_BUFFER, heartbeat: str = "WDOG_BEAT",
                       period: float | None = None, disable: bool = True) -> Heartbeat:
        """Load and start the watchdog program and beat its heartbeat from a daemon thread.

        The heartbeat has a connection of its own, so a command that waits (``PTP/e``) on this
        link does not hold up the beats.

        Parameters
        ----------
        timeout : float
            s without a heartbeat after which the controller kills all motion.
        buffer : int
            Program buffer for the watchdog (default 9).
        heartbeat : str
            Name of the heartbeat variable.
        period : float, optional
            s between beats; default a quarter of the timeout.
        disable : bool
            The watchdog disables the motors after the kill.
        """
        self.stop_watchdog()
        program = watchdog_program(timeout * 1000.0, heartbeat, disable=disable)
        self.stop(buffer)
        self.load_program(buffer, program)
        self.command(f"{trip_variable(heartbeat)}=0")
        beat_link = Connection(self.link.host, self.link.port, self.link.timeout)
        beat = Heartbeat(lambda line: self._beat(beat_link, line), heartbeat,
                         period if period is not None else timeout / 4, on_stop=beat_link.close)
        try:
            beat.beat()
            self.start(buffer)
        except Exception:
            beat_link.close()
            raise
        self.heartbeat = beat.start()
        self._watchdog_buffer = buffer
        return beat

    def _beat(self, beat_link: Connection, line: str) -> None:
        """One heartbeat; refused once the main link has failed, so that the watchdog then trips."""
        if self.link.closed:
            raise LinkError("the main link is closed; heartbeats stop")
        beat_link.request(line)

    def stop_watchdog(self) -> None:
        """Stop the heartbeat and the watchdog program (motion is not touched)."""
        if self.heartbeat is None:
            return
        self.heartbeat.stop()
        self.heartbeat = None
        if not self.link.closed:
            self.stop(self._watchdog_buffer)

    # ----- state and recording ------------------------------------------------------------------
    def state(self) -> ControllerState:
        """A snapshot from four binary array reads of all eight axes (APOS, RPOS, FPOS, PE as reals;
        MST, FAULT, MERR as integers) after TIME.

        The feedback pose is the full band model's forward kinematics of the encoder counts derived
        from FPOS; ``band_force`` is NaN (not measured over the protocol); ``pose_true`` is None.
        The reads follow each other within about a millisecond, not within one controller cycle.
        """
        axes = self.robot.axes
        now = self.time
        fresh = self._motion_sent + STATUS_CYCLES * self.cycle_time - wallclock.monotonic()
        if fresh > 0:
            wallclock.sleep(fresh)
        apos, rpos, fpos_all, pe = (self.link.read_array(v, 0, 7) for v in ("APOS", "RPOS", "FPOS", "PE"))
        mst, fault, merr = (self.link.read_array(v, 0, 7, real=False).astype(np.int64)
                            for v in ("MST", "FAULT", "MERR"))
        fpos = fpos_all[axes] * 1e-3
        counts = counts_from_lengths(fpos, self.robot.zero_offset, self.robot.direction, self._tx.metres_per_count)
        result = self._tx.pose_from_counts(counts, guess=self._last_feedback)
        if result.converged:
            self._last_feedback = result.pose
        feedback = self._last_feedback.copy()
        return ControllerState(
            time=now,
            pose_command=pose_from_user(apos[self.pose_axes]),
            pose_feedback=feedback,
            motor_lengths_command=rpos[axes] * 1e-3,
            motor_lengths_feedback=fpos,
            following_error=pe[axes] * 1e-3,
            motor_counts=counts,
            band_lengths=self._tx.bands(feedback).free_length,
            band_force=np.full(6, np.nan),
            enabled=(mst[axes] & B.MST_ENABLE) != 0,
            moving=bool(np.any(mst & B.MST_MOVE)),
            faults=self._faults_of(fault, merr),
            pose_true=None,
        )

    def _faults_of(self, fault: NDArray[np.int64], merr: NDArray[np.int64]) -> list[Fault]:
        motor_of = {int(a): k for k, a in enumerate(self.robot.axes)}
        return [Fault(a, motor_of[a] + 1 if a in motor_of else None, B.fault_names(int(fault[a])), int(merr[a]),
                      B.merr_text(int(merr[a])))
                for a in range(8) if fault[a]]

    def record(self, channels: Sequence[str], period: float | None = None, path: str | None = None,
               capacity: int | None = None, flush_every: int = 1000) -> Recording:
        """Collect channels with the controller's DC into a GLOBAL REAL array; read back at ``stop()``.

        Parameters
        ----------
        channels : sequence of str
            ``time`` and axis variables ``APOS(i)``, ``RPOS(i)``, ``FPOS(i)``, ``FVEL(i)``, ``PE(i)``,
            ``MST(i)``, ``FAULT(i)`` (or ``X_FPOS``); at most 9 besides ``time`` (DC takes 10
            variables and the link adds TIME). Sensor channels of the twin are not available.
        period : float, optional
            s between samples; default 1 ms.
        path : str, optional
            HDF5 file written when the recording stops.
        capacity : int, optional
            Samples the controller's array holds (default 10 000); collection ends when it is full.
        flush_every : int
            Samples between writes of the HDF5 file (it is written when the recording stops).
        """
        if self._recording is not None and self._recording.active:
            raise ControllerRefused(B.MOTION_IN_PROGRESS, "data collection already running; stop it first")
        names = list(channels)
        if not names:
            raise InputError("record: give at least one channel")
        for name in names:
            parse_channel(name)                      # InputError names a name that is no channel at all
        problem = CAPABILITIES.recording_problem(names)
        if problem is not None:
            raise ControllerRefused(B.NOT_AVAILABLE, problem)
        measured = [name.strip() for name in names if name.strip() != "time"]
        capacity = DEFAULT_CAPACITY if capacity is None else capacity
        if isinstance(capacity, bool) or not float(capacity).is_integer() or not 1 <= capacity <= 1_000_000:
            raise InputError(f"record: capacity {capacity}; give 1..1000000 samples")
        period_ms = 1.0 if period is None else period * 1000.0
        if not (np.isfinite(period_ms) and period_ms >= 1.0 - 1e-9):
            raise InputError(f"record: period {period} s; give at least one controller cycle (0.001 s)")
        rows, array = len(measured) + 1, f"{DC_ARRAY}_{len(measured) + 1}_{int(capacity)}"
        self.command(f"GLOBAL REAL {array}({rows})({int(capacity)})")
        started = self.query("TIME")
        self.command(f"DC {array}, {int(capacity)}, {format_number(period_ms)}, " + ", ".join(["TIME", *measured]))
        recording = Recording(names, period_ms / 1000.0, path,
                              lambda rec: self._collect(rec, array, started, names), flush_every)
        self._recording = recording
        return recording

    def _collect(self, recording: Recording, array: str, started_ms: float, names: list[str]) -> None:
        """Stop DC, read the array back and hand the samples collected since ``started_ms`` to the recording.

        Row 0 of the array is TIME; a column belongs to this collection while TIME grows from
        ``started_ms`` on (later columns are zeros or an older collection's samples).
        """
        self.command("STOPDC")
        reply = self.command(f"?{array}")
        table = np.array([[float(v) for v in row.split()] for row in reply.split("\r") if row.strip()])
        times = table[0]
        count = 0
        while count < len(times) and times[count] >= started_ms and (count == 0 or times[count] > times[count - 1]):
            count += 1
        measured = iter(table[1:, :count])
        out = np.array([times[:count] / 1000.0 if name.strip() == "time" else next(measured) for name in names])
        recording.append(out.reshape(len(names), count))
        self._recording = None

    # ----- closing ------------------------------------------------------------------------------
    def close(self, disable: bool = True) -> None:
        """Stop a recording and the watchdog, disable the motors (as the twin's close does), close the link."""
        try:
            if not self.link.closed:
                if self._recording is not None and self._recording.active:
                    self._recording.stop()
                self.stop_watchdog()
                if disable:
                    self.disable()
        finally:
            if self.heartbeat is not None:
                self.heartbeat.stop()
                self.heartbeat = None
            self.link.close()

    def __enter__(self) -> "LinkController":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
