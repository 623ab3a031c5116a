"""SimController: the digital twin behind the Controller API (``hexaband.connect("sim")``).

It owns the engine's arrays, plans PTP motion with ruckig, plugs CONNECT formulas into axes, injects
faults and records data; simulated time runs as fast as it can unless ``realtime`` is set.
"""

from __future__ import annotations

import math
import time as wallclock
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..control.api import ALL_CHANNELS, FAULT_KINDS as FAULT_KIND_NAMES, Capabilities
from ..control.codes import error_of, merr_text
from ..control.recording import Recording
from ..control.state import ControllerState, Fault
from ..errors import ArgumentRefused, ControllerRefused, InputError, UnreachablePoseError
from ..motion.feasibility import statically_feasible
from ..motion.plan import Samples, require_feasible_poses, resolve
from ..motion.profile import jerk_limited
from ..robot import Robot
from ..robot.arrays import as_batch
from ..robot.kernels import AUX_SIZE
from ..robot.reachability import require_reachable, require_reachable_line, static_band_forces
from . import bits as B
from . import engine as E
from ..robot.drive import drive_parameters
from .plant import initial_body, pack_geometry, plant_of
from ..units import counts_from_lengths, pose_from_user, user_from_pose
from .programs.api import ProgramAPI
from .recording import resolve_channels

if TYPE_CHECKING:
    from .programs import ProgramManager

__all__ = ["SimController", "ControllerError"]

# Default profiles of the pose axes, user units: mm for X Y Z, degrees for A B C.
TRANSLATION_PROFILE = {"VEL": 100.0, "ACC": 1000.0, "DEC": 1000.0, "JERK": 20000.0, "KDEC": 3000.0}
ROTATION_PROFILE = {"VEL": 20.0, "ACC": 200.0, "DEC": 200.0, "JERK": 4000.0, "KDEC": 600.0}
CHUNK_CYCLES = 100          # cycles per engine call in real time (the pacing step)
FAST_CHUNK_CYCLES = 1000    # cycles per engine call otherwise: the call's own cost (≈ 20 µs) is spread thin
JOG_LIMIT_S = 60.0     # s: longest jog of axes without a workspace (a twin setting)
PATH_MAX_POINTS = 1_000_000   # points of one PATH … ENDS
_REAL_VARIABLES = {name: getattr(E, name) for name in
                   ("APOS", "RPOS", "FPOS", "FVEL", "PE", "VEL", "ACC", "DEC", "JERK", "KDEC", "SLLIMIT", "SRLIMIT",
                    "CERRV", "TARGRAD", "RVEL", "RACC")}
_INT_VARIABLES = {"MST": E.MST, "AST": E.MST, "FAULT": E.FAULT, "FMASK": E.FMASK, "MERR": E.MERR}
_WRITABLE = B.WRITABLE_AXIS_VARIABLES
# Settings the engine does not use, kept per axis: maximum velocity and acceleration (user units; not
# enforced on VEL and ACC by the twin) and the default fault responses.
_SETTINGS = {"XVEL": 1e4, "XACC": 1e6, "FDEF": -1.0}


class ControllerError(ControllerRefused):
    """A command the twin refuses, with the controller's error code (``?NNNN``)."""


CAPABILITIES = Capabilities(backend="sim", channels=ALL_CHANNELS, max_channels=None,
                            fault_injection=FAULT_KIND_NAMES, band_forces=True, true_pose=True,
                            planned_duration=True, simulated_time=True)


class SimController(ProgramAPI):
    """The digital twin: a SPiiPlus-style controller driving a dynamic model of the robot.

    Parameters
    ----------
    robot : Robot
    realtime : bool
        Pace simulated time to the wall clock.
    servo_rate : float, optional
        Hz; default the robot file's ``[controller] servo_rate``.
    cycle_time : float, optional
        s; default the robot file's ``[controller] cycle_time``.
    compensation : str
        Transmission level of the built-in CONNECT (and of the feedback pose): ``ideal``,
        ``winding``, ``full`` (the default) or ``elastic`` (full, with each band's stretch under
        the static tensions of the pose wound in).
    """

    def __init__(self, robot: Robot, realtime: bool = False, servo_rate: float | None = None,
                 cycle_time: float | None = None, compensation: str = E.DEFAULT_COMPENSATION):
        if compensation not in E.COMPENSATION:
            raise InputError(f"compensation {compensation!r} not known; allowed: {', '.join(E.COMPENSATION)}")
        self.compensation = compensation
        self.robot = robot
        self.realtime = realtime
        cfg = robot.config.controller
        self.cycle_time = float(cycle_time or cfg.cycle_time)
        self.servo_rate = float(servo_rate or cfg.servo_rate)
        ticks = self.cycle_time * self.servo_rate
        if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
            raise InputError(f"cycle_time {self.cycle_time} s × servo_rate {self.servo_rate} Hz = {ticks:g} ticks; "
                             "it must be a whole number ≥ 1")
        self.drive = drive_parameters(robot)
        self._formulas: dict[int, Callable[[NDArray[np.float64]], float]] = {}
        self._depends: dict[int, list[int]] = {}
        self.connect_errors: dict[int, str] = {}
        self._path: dict | None = None     # a PATH being collected: axes, cycles per point, points
        self._programs: ProgramManager | None = None
        self._recordings: list[Recording] = []
        self._homed = False
        self._homing = False
        self._settings: dict[tuple[str, int], float] = {}
        self._last_feedback = robot.home_pose.copy()
        self._build_arrays(int(round(ticks)))

    # ----- set-up -------------------------------------------------------------------------------
    def _build_arrays(self, ticks: int) -> None:
        robot, drive = self.robot, self.drive
        self.axr = np.zeros((8, E.AXR_SIZE))
        self.axi = np.zeros((8, E.AXI_SIZE), dtype=np.int64)
        self.axi[:, E.MOTOR] = -1
        self.axi[:, E.FMASK] = -1   # every fault enabled
        self.pose_axes = np.array(B.POSE_AXES, dtype=np.int64)
        for k, a in enumerate(B.POSE_AXES):
            profile = TRANSLATION_PROFILE if k < 3 else ROTATION_PROFILE
            for name, value in profile.items():
                self.axr[a, getattr(E, name)] = value
        for a in (3, 7):
            for name, value in TRANSLATION_PROFILE.items():
                self.axr[a, getattr(E, name)] = value
        home_user = user_from_pose(robot.home_pose)
        self.axr[self.pose_axes, E.APOS] = home_user
        self.tables = np.zeros((8, 3, 2))
        self.mot = np.zeros((6, E.MOT_SIZE))
        tx = robot.transmission("full")
        state = tx.bands(robot.home_pose)
        for i in range(6):
            a = int(robot.axes[i])
            self.axi[a, E.MOTOR] = i
            self.axi[a, E.CONNECT_MODE] = E.CONNECT_TRANSMISSION
            lo, hi = robot.free_length_limits[i] * 1e3
            self.axr[a, E.SLLIMIT], self.axr[a, E.SRLIMIT] = lo, hi
            # Limit switches sit 10 mm beyond the software limits (a setting of the twin).
            self.axr[a, E.LEFT_SWITCH], self.axr[a, E.RIGHT_SWITCH] = lo - 10.0, hi + 10.0
            self.axr[a, E.CERRV] = robot.config.bands[i].critical_position_error * 1e3
            self.axr[a, E.TARGRAD] = 0.02
        m = self.mot
        m[:, E.KP], m[:, E.KV] = drive.position_gain, drive.velocity_gain
        m[:, E.KI], m[:, E.KA] = drive.velocity_integrator, drive.acceleration_feedforward
        m[:, E.TORQUE_LIMIT] = drive.torque_limit
        m[:, E.MPC], m[:, E.ZERO], m[:, E.DIRECTION] = tx.metres_per_count, robot.zero_offset, robot.direction
        m[:, E.MREF], m[:, E.RNOM] = robot.motor_reference, robot.nominal_radius
        m[:, E.FORCE_MIN], m[:, E.FORCE_MAX] = robot.force_limits[:, 0], robot.force_limits[:, 1]
        # The platform starts at home, at rest and in equilibrium: each drum wound past taut by the
        # stretch that carries the static tension. Brakes hold the drums.
        f0 = static_band_forces(robot, robot.home_pose, state.direction, state.joint)
        slope = state.radius + robot.thickness * state.wrap_angle / (2 * np.pi)
        self.theta = state.drum_angle + f0 * state.free_length / drive.band_stiffness_ea / slope
        self.theta_dot = np.zeros(6)
        self.brake = np.ones(6, dtype=np.bool_)
        self.body = initial_body(robot, robot.home_pose)
        fpos = (robot.motor_reference - robot.nominal_radius * self.theta)
        counts = counts_from_lengths(fpos, robot.zero_offset, robot.direction, tx.metres_per_count)
        fpos_q = robot.zero_offset + robot.direction * counts * tx.metres_per_count
        m[:, E.FPOS_PREV] = fpos_q
        m[:, E.EST_POS] = fpos_q
        motor_axes = robot.axes
        self.axr[motor_axes, E.FPOS] = fpos_q * 1e3
        self.axr[motor_axes, E.RPOS] = state.motor_length * 1e3
        m[:, E.REF_PREV] = state.motor_length
        self.glob = np.zeros(E.GLOB_SIZE)
        self.glob[E.CYCLE], self.glob[E.TICKS] = self.cycle_time, ticks
        # Observer bandwidth ω_o (rad/s), critically damped: gains 2ω_o and ω_o².
        self.glob[E.VEL_ALPHA] = 2 * np.pi * robot.config.controller.velocity_filter
        self.glob[E.MODEL_FF] = float(robot.config.controller.model_feedforward)
        self.sensors = np.zeros(E.SENSOR_SIZE)
        self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6] = f0
        self.sensors[E.SENSOR_POSE:E.SENSOR_POSE + 6] = robot.home_pose
        self.dc_spec = np.zeros((1, 3), dtype=np.int64)
        self.dc_buf = np.zeros((1, 1))
        self._plant = plant_of(robot, drive)
        self._geo = pack_geometry(robot.kernel_geometry())
        self._work = E.new_work()
        self.glob[E.LEVEL] = E.COMPENSATION[self.compensation]
        references = self.motor_references(robot.home_pose)
        self.axr[motor_axes, E.RPOS] = references * 1e3
        m[:, E.REF_PREV] = references

    @property
    def capabilities(self) -> Capabilities:
        """The twin measures every channel and band force, knows the true pose, injects faults."""
        return CAPABILITIES

    # ----- time ---------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated controller time, s."""
        return float(self.glob[E.TIME])

    def _run(self, cycles: int, until_idle: bool = False) -> None:
        """Run the engine for up to ``cycles`` cycles (fewer if until_idle and all is still)."""
        remaining = cycles
        while remaining > 0:
            per_cycle = bool(self._formulas) or (self._programs is not None and self._programs.active)
            chunk = 1 if per_cycle else min(remaining, CHUNK_CYCLES if self.realtime else FAST_CHUNK_CYCLES)
            if per_cycle:
                # Each cycle: motion profiles → program buffers (one line each) → CONNECT formulas →
                # servo. The formulas thus see this cycle's APOS and what a BLOCK computed from it.
                E.advance_profiles(self.axr, self.axi, self.tables, self.glob)
                if self._programs is not None:
                    self._programs.cycle()
                self._evaluate_formulas()
            started = wallclock.perf_counter()
            done = E.run_cycles(chunk, until_idle, per_cycle, self.axr, self.axi, self.tables, self.mot,
                                self.glob, self.theta, self.theta_dot, self.brake, self.body, self._geo,
                                self.pose_axes, self._plant, self._work, self.sensors, self.dc_spec, self.dc_buf)
            remaining -= done
            self._after_chunk()
            if self.realtime:
                lag = done * self.cycle_time - (wallclock.perf_counter() - started)
                if lag > 0:
                    wallclock.sleep(lag)
            if until_idle and not self.moving:
                break

    def _evaluate_formulas(self) -> None:
        """RPOS of every axis with a Python/ACSPL+ CONNECT formula, from this cycle's APOS.

        A formula that fails (a math domain error at this pose, an index out of range, ...) leaves
        its axis's RPOS where it was, latches the CONNECT fault (MERR 5103) and stops the robot as
        any fault does; ``connect_errors`` keeps the message, and a formula's ``failed(exc)``, if it
        has one (an ACSPL+ program's), is told.
        """
        apos, rpos = self.axr[:, E.APOS], self.axr[:, E.EXT_RPOS]
        for axis, formula in self._formulas.items():
            try:
                value = float(formula(apos))
                if not math.isfinite(value):      # math, not numpy: a scalar test each cycle per axis
                    raise ValueError(f"RPOS({axis}) = {value}")
            except Exception as exc:     # noqa: BLE001 - any failure of user code is a fault, not a crash
                self.connect_errors[axis] = f"CONNECT RPOS({axis}): {type(exc).__name__}: {exc}"
                failed = getattr(formula, "failed", None)     # a program's formula: its buffer stops too
                if failed is not None:
                    failed(exc)
                if not self.axi[axis, E.FAULT] & B.FAULT_CONNECT:
                    self.axi[axis, E.FAULT] |= B.FAULT_CONNECT
                    if self.axi[axis, E.MERR] == 0:
                        self.axi[axis, E.MERR] = B.MERR_CONNECT_FORMULA
                    self._stop(E.STOP_FAULT)
                continue
            rpos[axis] = value

    def sleep(self, seconds: float) -> None:
        """Let the twin run for ``seconds`` of simulated time."""
        if not np.isfinite(seconds) or seconds < 0:
            raise InputError(f"sleep: {seconds} s; give a finite time ≥ 0")
        self._run(int(round(seconds / self.cycle_time)))

    def wait(self, timeout: float = 60.0) -> None:
        """Run until no axis moves (or ``timeout`` s of simulated time pass)."""
        cycles = int(round(timeout / self.cycle_time))
        start = self.glob[E.TIME]
        while self.moving and (self.glob[E.TIME] - start) < timeout - 1e-12:
            self._run(cycles - int(round((self.glob[E.TIME] - start) / self.cycle_time)), until_idle=True)

    @property
    def moving(self) -> bool:
        """True while any axis runs a motion profile or a stop."""
        return bool(self.glob[E.STOPPING] != 0.0 or self.axi[:, E.ACTIVE].any())

    # ----- enable / disable ---------------------------------------------------------------------
    def _motor_axes(self) -> NDArray[np.int64]:
        return self.robot.axes

    def enable(self, axes: Sequence[int] | None = None) -> None:
        """Enable motors (default all six) and release their brakes.

        The drives take over the load they find: each velocity integrator starts at the torque that
        holds the band's present tension, so releasing the brakes does not drop the platform.

        Parameters
        ----------
        axes : sequence of int, optional
            Controller axes whose motors to enable (ACSPL+ ``ENABLE``); axes without a motor are
            ignored, as the controller ignores axes without a drive.
        """
        self._refuse_if_faulted("enable")
        motors = self._motors_of(axes)
        if self.moving and not np.all(self.enabled[motors]):
            raise ControllerError(B.ERR_MOTION_IN_PROGRESS, "enable refused: motion in progress")
        fresh = motors[~self.enabled[motors]]
        if len(fresh) == 0:
            return
        if not np.any(self.enabled):
            self._sync_references()
        radius = self.robot.core_radius + self.robot.thickness * self.theta / (2 * np.pi)
        holding = -self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6] * radius / self.drive.belt
        # With model feed-forward the feed-forward carries the load; otherwise the integrator does.
        m = self.mot
        m[fresh, E.INTEG] = 0.0 if self.glob[E.MODEL_FF] else holding[fresh] / self.drive.velocity_gain
        m[fresh, E.TORQUE_FF] = holding[fresh] if self.glob[E.MODEL_FF] else 0.0
        self._work.ff_acc[:] = np.nan     # the next cycle solves the feed-forward afresh
        m[fresh, E.VFILT] = 0.0
        m[fresh, E.EST_POS] = m[fresh, E.FPOS_PREV]
        self.axi[self.robot.axes[fresh], E.MST] |= B.MST_ENABLE

    def disable(self, axes: Sequence[int] | None = None, force: bool = False) -> None:
        """Disable motors (default all six); their brakes hold the drums.

        A band robot cannot simply let go in motion: with the drives off and the drums braked at once
        the moving platform swings on its bands, which go slack and snap taut again. So during motion
        the robot first stops as one along its path, the stop planned inside the band force limits
        (as a fault stops it: KDEC and the tension bound of ``engine._start_stop``), the drives hold
        until every motor stands still (|FVEL| ≤ ``engine.STANDSTILL_VEL`` or ``engine.SETTLE_MAX``),
        and only then are the motors disabled. At rest the motors are disabled at once.

        Parameters
        ----------
        axes : sequence of int, optional
            Controller axes whose motors to disable.
        force : bool
            True: disable at once, motion or not, as the controller's ``DISABLE`` does (ACSPL+
            programs and the text protocol); a band that goes slack latches BAND_SLACK.
        """
        motors = self._motors_of(axes)
        if not force and self.moving and np.any(self.enabled):
            self._stop(E.STOP_KILL)
            self.wait()
            self._settle()
        self.axi[:, E.ACTIVE] = 0
        self.glob[E.STOPPING] = 0.0
        self.axi[:, E.MST] &= ~(B.MST_MOVE | B.MST_ACC)
        self.axi[self.robot.axes[motors], E.MST] &= ~B.MST_ENABLE

    def _settle(self) -> None:
        """Hold position until every enabled motor stands still, at most ``engine.SETTLE_MAX`` s."""
        end = self.time + E.SETTLE_MAX
        while self.time < end - 1e-12 and np.any(self.enabled):
            if np.all(np.abs(self.axr[self.robot.axes, E.FVEL]) <= E.STANDSTILL_VEL):
                return
            self._run(1)

    def _motors_of(self, axes: Sequence[int] | None) -> NDArray[np.int64]:
        """Band indices (0..5) of the motors on the given controller axes (all six for None)."""
        if axes is None:
            return np.arange(6)
        checked = [self._axis_number(a, "axis") for a in axes]
        return np.array(sorted({int(self.axi[a, E.MOTOR]) for a in checked if self.axi[a, E.MOTOR] >= 0}),
                        dtype=np.int64)

    @staticmethod
    def _axis_number(axis: int | str, what: str) -> int:
        """0..7 from an axis number or letter; InputError otherwise."""
        if isinstance(axis, str):
            if len(axis) != 1 or axis.upper() not in B.AXIS_LETTERS:
                raise InputError(f"{what} {axis!r}: give 0..7 or one of {B.AXIS_LETTERS}")
            return B.AXIS_LETTERS.index(axis.upper())
        if isinstance(axis, bool) or not isinstance(axis, (int, float, np.integer, np.floating)) \
                or not float(axis).is_integer() or not 0 <= int(axis) <= 7:
            raise InputError(f"{what} {axis!r}: give 0..7 or one of {B.AXIS_LETTERS}")
        return int(axis)

    @property
    def enabled(self) -> NDArray[np.bool_]:
        """Per band: motor enabled."""
        return (self.axi[self._motor_axes(), E.MST] & B.MST_ENABLE) != 0

    def _sync_references(self) -> None:
        """Set APOS of the pose axes to the feedback pose so that enabling makes no jump."""
        fb = self._feedback_pose()
        self.axr[self.pose_axes, E.APOS] = user_from_pose(fb)
        self.axi[:, E.ACTIVE] = 0
        motor_lengths = self.motor_references(fb)
        self.mot[:, E.REF_PREV] = motor_lengths
        self.mot[:, E.VFF_PREV] = 0.0
        self.axr[self._motor_axes(), E.RPOS] = motor_lengths * 1e3
        # A motor axis with #DEFCON set follows its own APOS: it starts on its motor length.
        defcon = [int(a) for a in self._motor_axes() if self.axi[a, E.CONNECT_MODE] == E.CONNECT_NONE]
        self.axr[defcon, E.APOS] = self.axr[defcon, E.RPOS]

    # ----- motion -------------------------------------------------------------------------------
    def _refuse_if_faulted(self, what: str) -> None:
        faults = self.faults
        if faults:
            raise ControllerError(B.ERR_MOTOR_DISABLED, f"{what} refused: faults latched, clear them first: "
                                  + "; ".join(str(f) for f in faults))

    def _require_enabled(self, axes: Sequence[int], what: str) -> None:
        self._refuse_if_faulted(what)
        motors = [a for a in axes if self.axi[a, E.MOTOR] >= 0 or self.axi[a, E.CONNECT_MODE] != E.CONNECT_NONE]
        needed = set(int(x) for x in self._motor_axes()) if any(a in B.POSE_AXES for a in axes) else set(motors)
        off = [a for a in sorted(needed) if not self.axi[a, E.MST] & B.MST_ENABLE]
        if off:
            raise ControllerError(B.ERR_MOTOR_DISABLED, f"{what} refused: motor must be enabled on axes {off}")

    def move_to(self, pose: ArrayLike, limits: dict[str, float] | None = None) -> float:
        """Start a synchronised jerk-limited PTP of the pose axes to ``pose`` and return its duration (s).

        The move is checked in band space at every cycle before it starts and, where it would break a
        limit, slowed down as a whole by the planner's scale (``_feasible_ptp``): the duration returned
        is that of the move that runs.

        Parameters
        ----------
        pose : array-like (6,)
            Target [x, y, z, a, b, c] in m and rad.
        limits : dict, optional
            Overrides of the pose axes' profile for this move, user units: ``translation_velocity``
            (mm/s), ``translation_acceleration`` (mm/s²), ``translation_jerk`` (mm/s³),
            ``rotation_velocity`` (deg/s), ``rotation_acceleration``, ``rotation_jerk``.

        Raises
        ------
        UnreachablePoseError
            If the target or any point of the planned straight line breaks a constraint, or
            (InfeasibleMotionError) no slowing down keeps it inside the band-space limits; nothing moves.
        ControllerError
            If motors are disabled, faults are latched or a motion is in progress.
        """
        target = as_batch(pose, "pose", unit="m and rad")
        if target.shape != (6,):
            raise InputError(f"pose: shape {target.shape}; give one pose of 6 values")
        axes = list(B.POSE_AXES)
        self._require_enabled(axes, "move_to")
        if self.moving:
            raise ControllerError(B.ERR_MOTION_IN_PROGRESS, "move_to refused: motion in progress")
        # The target here (its own message); the straight line to it with the profile (_feasible_ptp).
        require_reachable(self.robot, target, "move_to")
        vel, acc, jerk = self._profile(axes, limits)
        return self._start_ptp(axes, user_from_pose(target), vel, acc, jerk, "move_to")

    def move_axes(self, axes: Sequence[int], positions: Sequence[float], relative: bool = False,
                  velocity: float | None = None) -> float:
        """PTP of any axes to positions in their user units (mm or deg), synchronised; returns the duration (s).

        Moving a pose axis moves the platform through CONNECT (the target pose is checked first).
        ``velocity`` (user units/s) replaces the axes' VEL for this move, as ``PTP/v`` does.
        """
        axes = [int(a) for a in axes]
        if any(a < 0 or a > 7 for a in axes) or len(set(axes)) != len(axes) or len(axes) != len(positions):
            raise InputError(f"move_axes: axes {axes} must be distinct axes 0..7, one position each "
                             f"(got {len(positions)} positions)")
        goal = np.array(positions, dtype=float) + (self.axr[axes, E.APOS] if relative else 0.0)
        if not np.all(np.isfinite(goal)):
            raise InputError(f"move_axes: positions {list(positions)} must be finite")
        if any(a in B.POSE_AXES for a in axes):
            user = self.axr[self.pose_axes, E.APOS].copy()
            for a, v in zip(axes, goal):
                if a in B.POSE_AXES:
                    user[B.POSE_AXES.index(a)] = v
            target = pose_from_user(user)
            require_reachable(self.robot, target, "move_axes")
        self._require_enabled(axes, "move_axes")
        if np.any(self.axi[axes, E.ACTIVE]) or self.glob[E.STOPPING]:
            raise ControllerError(B.ERR_MOTION_IN_PROGRESS, f"move_axes refused: motion in progress on {axes}")
        vel, acc, jerk = self._profile(axes, None)
        if velocity is not None:
            if not np.isfinite(velocity) or velocity <= 0:
                raise InputError(f"move_axes: velocity {velocity}; give a finite velocity > 0")
            vel[:] = velocity
        return self._start_ptp(axes, goal, vel, acc, jerk, "move_axes")

    def jog(self, axes: Sequence[int], velocity: float | None = None) -> float:
        """Move axes at constant velocity until HALT or KILL (ACSPL+ ``JOG``); returns the time (s) it may run.

        ``velocity`` is in user units/s, its sign the direction (default +VEL). A jog of pose axes runs
        along a straight line in pose space and ends, decelerating, at the last reachable pose on it
        (checked in advance, static tensions inside the planner's force margin), so a forgotten jog
        cannot drive the platform out of its workspace; other axes jog for at most JOG_LIMIT_S. The
        jog is checked in band space as ``move_to`` is, and slowed down or refused.
        """
        axes = [self._axis_number(a, "jog axis") for a in axes]
        if not axes:
            raise InputError("jog: give at least one axis")
        speeds = self.axr[axes, E.VEL].copy()
        if velocity is not None:
            if not np.isfinite(velocity) or velocity == 0:
                raise InputError(f"jog: velocity {velocity}; give a finite, non-zero velocity")
            speeds[:] = abs(velocity)
        sign = -1.0 if velocity is not None and velocity < 0 else 1.0
        direction = np.full(len(axes), sign)
        start = self.axr[axes, E.APOS].copy()
        reach = float(speeds.max()) * JOG_LIMIT_S
        pose_axes = [k for k, a in enumerate(axes) if a in B.POSE_AXES]
        if pose_axes:
            reach = self._jog_reach(axes, start, direction * speeds / speeds.max(), reach)
            if reach <= 0:
                raise UnreachablePoseError("jog refused: the first step leaves the workspace",
                                           ["no reachable pose in the jog direction"])
        return self.move_axes(axes, list(start + direction * speeds / speeds.max() * reach),
                              velocity=None if velocity is None else abs(velocity))

    def _jog_reach(self, axes: list[int], start: NDArray, unit: NDArray, reach: float) -> float:
        """Longest travel (user units along ``unit``) up to ``reach`` over which the pose stays reachable."""
        user = self.axr[self.pose_axes, E.APOS].copy()
        index = [B.POSE_AXES.index(a) if a in B.POSE_AXES else -1 for a in axes]
        steps = np.linspace(0.0, reach, 2001)
        poses = np.tile(user, (len(steps), 1))
        for k, j in enumerate(index):
            if j >= 0:
                poses[:, j] = start[k] + unit[k] * steps
        # The planner keeps the static tensions inside its force margin: a jog ends where they leave it.
        ok = statically_feasible(self.robot, pose_from_user(poses))
        bad = np.flatnonzero(~ok)
        return float(reach if len(bad) == 0 else steps[max(bad[0] - 1, 0)])

    def path_begin(self, axes: Sequence[int], interval: float) -> None:
        """ACSPL+ ``PATH/t axes, ms``: begin a path of points ``interval`` s apart (a whole number of cycles).

        The twin collects the POINTs and starts the path at ENDS, from the present reference, with
        the points linearly interpolated at the controller cycle (a controller starts at once and
        consumes points as they arrive; the motion is the same when they arrive in time).
        """
        axes = [self._axis_number(a, "PATH axis") for a in axes]
        cycles = interval / self.cycle_time
        if not np.isfinite(cycles) or cycles < 1 - 1e-9 or abs(cycles - round(cycles)) > 1e-6:
            raise InputError(f"PATH: point interval {interval * 1e3:g} ms; give a whole number of "
                             f"{self.cycle_time * 1e3:g} ms cycles")
        if len(set(axes)) != len(axes):
            raise InputError(f"PATH: axes {axes} must be distinct")
        self._path = {"axes": axes, "cycles": int(round(cycles)), "points": []}

    def path_point(self, axes: Sequence[int], values: Sequence[float]) -> None:
        """ACSPL+ ``POINT axes, values``: the next point (user units) of the path begun by PATH."""
        path = self._open_path(axes, "POINT")
        point = np.array(values, dtype=np.float64)
        if point.shape != (len(path["axes"]),) or not np.all(np.isfinite(point)):
            raise InputError(f"POINT: {list(values)}; give {len(path['axes'])} finite positions")
        if len(path["points"]) >= PATH_MAX_POINTS:
            raise InputError(f"POINT: more than {PATH_MAX_POINTS} points in one path")
        path["points"].append(point)

    def path_end(self, axes: Sequence[int]) -> float:
        """ACSPL+ ``ENDS axes``: close the path and start it; returns its duration (s).

        Checked as ``move_axes_along`` checks its samples (speed, software limits, reachability of
        the pose axes); a refused path is dropped and nothing moves.
        """
        path = self._open_path(axes, "ENDS")
        self._path = None
        if not path["points"]:
            raise InputError("ENDS: the path has no POINT")
        axes, every = path["axes"], path["cycles"]
        defcon = (self.axi[axes, E.CONNECT_MODE] == E.CONNECT_NONE) & (self.axi[axes, E.MOTOR] >= 0)
        start = np.where(defcon, self.axr[axes, E.RPOS], self.axr[axes, E.APOS])
        knots = np.vstack([start, np.array(path["points"])])
        t_knots = np.arange(len(knots)) * every
        t = np.arange(1, t_knots[-1] + 1)
        samples = np.column_stack([np.interp(t, t_knots, knots[:, j]) for j in range(len(axes))])
        if len(samples) < 2:
            samples = np.vstack([samples, samples])
        if any(a in B.POSE_AXES for a in axes) and not np.all(defcon):
            user = np.tile(self.axr[self.pose_axes, E.APOS], (len(samples), 1))
            for j, a in enumerate(axes):
                if a in B.POSE_AXES:
                    user[:, B.POSE_AXES.index(a)] = samples[:, j]
            verdict = self.robot.check(pose_from_user(user))
            if not np.all(verdict.ok):
                k = int(np.flatnonzero(~verdict.ok)[0])
                raise UnreachablePoseError(f"ENDS refused: the path leaves the workspace {k + 1} cycles in",
                                           verdict.reasons(k))
        return self.move_axes_along(axes, samples)

    def _open_path(self, axes: Sequence[int], what: str) -> dict:
        if self._path is None:
            raise ControllerError(B.ERR_COMMAND_REFUSED, f"{what} without PATH")
        if [self._axis_number(a, f"{what} axis") for a in axes] != self._path["axes"]:
            raise InputError(f"{what}: axes {list(axes)} differ from the PATH's {self._path['axes']}")
        return self._path

    def axis_moving(self, axis: int) -> bool:
        """True while the axis, or an axis it DEPENDS on, runs a profile, or a stop is in progress."""
        if self.glob[E.STOPPING]:
            return True
        return any(self.axi[a, E.ACTIVE] for a in [axis] + self._depends.get(axis, []))

    def _profile(self, axes: list[int], limits: dict[str, float] | None):
        vel = self.axr[axes, E.VEL].copy()
        acc = self.axr[axes, E.ACC].copy()
        jerk = self.axr[axes, E.JERK].copy()
        if limits:
            allowed = {f"{kind}_{what}" for kind in ("translation", "rotation")
                       for what in ("velocity", "acceleration", "jerk")}
            for key, value in limits.items():
                if key not in allowed:
                    raise InputError(f"limits: {key!r} not known; allowed: {', '.join(sorted(allowed))}")
                if not np.isfinite(value) or value <= 0:
                    raise InputError(f"limits: {key} = {value}; give a positive number")
                kind, what = key.split("_")
                cols = [k for k, a in enumerate(axes) if (B.POSE_AXES.index(a) < 3) == (kind == "translation")]
                {"velocity": vel, "acceleration": acc, "jerk": jerk}[what][cols] = value
        return vel, acc, jerk

    def _start_ptp(self, axes: list[int], goal: NDArray[np.float64], vel, acc, jerk, what: str) -> float:
        """Plan, check and start a synchronised PTP of ``axes`` to ``goal`` (user units); its duration, s."""
        profile = self._feasible_ptp(axes, self.axr[axes, E.APOS].copy(), goal, vel, acc, jerk, what)
        self._load_tables(axes, profile.poses.T, profile.rates.T, profile.accelerations.T)
        return float(profile.times[-1])

    def _pose_drives_motors(self) -> bool:
        """True if a motor follows the pose axes (not every motor axis has #DEFCON set)."""
        return bool(np.any(self.axi[self.robot.axes, E.CONNECT_MODE] != E.CONNECT_NONE))

    def _feasible_ptp(self, axes: list[int], start: NDArray[np.float64], goal: NDArray[np.float64], vel, acc,
                      jerk, what: str) -> Samples:
        """The jerk-limited profile (user units) of ``axes`` from ``start`` to ``goal``, checked in band space.

        Where pose axes move the platform, the pose trajectory the profile commands is checked at every
        cycle as the planner checks its plans (``motion.plan.resolve``: band forces with acceleration and
        velocity terms, band speed and acceleration, motor speed and torque; the workspace geometry
        along the straight line, ``require_reachable_line``) and the whole profile is slowed down
        (VEL·s, ACC·s², JERK·s³) until it passes, or refused.

        Raises
        ------
        InfeasibleMotionError
            No slowing down helps; the violations name limit, value and time. Nothing moves.
        """
        dt = self.cycle_time
        profiles: dict[float, Samples] = {}

        def profile(scale: float) -> Samples:
            if scale not in profiles:
                profiles[scale] = jerk_limited(start, goal, vel * scale, acc * scale**2, jerk * scale**3, dt)
            return profiles[scale]

        columns = [(k, B.POSE_AXES.index(a)) for k, a in enumerate(axes) if a in B.POSE_AXES]
        if not columns or not self._pose_drives_motors():
            return profile(1.0)
        base = self.axr[self.pose_axes, E.APOS].copy()

        def pose_samples(scale: float) -> Samples:
            p = profile(scale)
            user = np.tile(base, (len(p.times), 1))
            rates, accelerations = np.zeros_like(user), np.zeros_like(user)
            for k, j in columns:
                user[:, j], rates[:, j], accelerations[:, j] = p.poses[:, k], p.rates[:, k], p.accelerations[:, k]
            # The user → SI map is linear: rates and accelerations convert as positions do.
            return Samples(p.times, pose_from_user(user), pose_from_user(rates), pose_from_user(accelerations))

        # The profile is phase-synchronised: a straight line in pose space, whose geometry is checked
        # once along the line rather than at every cycle (a long jog has tens of thousands of samples).
        require_reachable_line(self.robot, pose_from_user(base), pose_samples(1.0).poses[-1], what)
        plan = resolve("ptp", self.robot, pose_samples, dt, None, None, "scale", reachability=False).require(what)
        return profile(plan.scale)

    def move_along(self, poses: ArrayLike) -> float:
        """Follow a pose trajectory sampled at the controller cycle; returns its duration (s).

        Parameters
        ----------
        poses : array-like, shape (n, 6)
            Commanded pose (m, rad) at each of the next n cycles. It must start within one cycle's
            travel of the present command, keep every pose axis within its VEL, pass ``check`` at
            every sample and the band-space check of the whole stream (``require_feasible_poses``:
            band forces under its accelerations, band and motor speeds, torques); the pose axes
            then follow it through CONNECT, as a PATH would.

        Raises
        ------
        UnreachablePoseError
            Naming the first sample that breaks a constraint (InfeasibleMotionError, a subclass: the
            band-space limits broken, with value and time); nothing moves.
        InputError
            For a jump or a speed above the axes' VEL.
        """
        path = as_batch(poses, "poses", unit="m and rad")
        if path.ndim != 2 or len(path) < 2:
            raise InputError(f"poses: shape {path.shape}; give (n, 6) samples with n ≥ 2")
        axes = list(B.POSE_AXES)
        self._require_enabled(axes, "move_along")
        if self.moving:
            raise ControllerError(B.ERR_MOTION_IN_PROGRESS, "move_along refused: motion in progress")
        user = user_from_pose(path)
        current = self.axr[self.pose_axes, E.APOS]
        steps = np.abs(np.diff(np.vstack([current, user]), axis=0))
        limit = self.axr[self.pose_axes, E.VEL] * self.cycle_time * 1.000001
        if np.any(steps > limit):
            k, j = np.argwhere(steps > limit)[0]
            raise InputError(f"poses[{k}]: axis {B.AXIS_LETTERS[B.POSE_AXES[j]]} moves {steps[k, j]:.4g} in one cycle, "
                             f"above VEL·CTIME = {limit[j]:.4g} (a jump from the present command or too fast)")
        samples = np.vstack([current, user])
        # The present command and every sample, in one pass along the trajectory.
        verdict = self.robot.check(pose_from_user(samples), along=True)
        if not np.all(verdict.ok):
            k = int(np.flatnonzero(~verdict.ok)[0])
            where = "the present command" if k == 0 else f"sample {k - 1}"
            raise UnreachablePoseError(f"move_along refused: {where} is not reachable", verdict.reasons(k))
        if self._pose_drives_motors():
            # Every sample's reachability was checked just above.
            require_feasible_poses(self.robot, pose_from_user(samples), self.cycle_time, "move_along",
                                   reachability=False)
        vel = np.gradient(samples, self.cycle_time, axis=0)
        acc = np.gradient(vel, self.cycle_time, axis=0)
        self._load_tables(axes, samples.T, vel.T, acc.T)
        return float((len(samples) - 1) * self.cycle_time)

    def move_axes_along(self, axes: Sequence[int], positions: ArrayLike) -> float:
        """Follow a path of any axes sampled at the controller cycle, in user units; returns its duration (s).

        The host-side counterpart of ``move_along``: with #DEFCON set on the motor axes (``set_defcon(axis,
        1)``) their APOS is the motor length in mm and RPOS follows it, so a host that runs the inverse
        kinematics itself streams motor lengths here, as PATH/POINT would.

        Parameters
        ----------
        axes : sequence of int
            Distinct controller axes 0..7.
        positions : array-like, shape (n, len(axes))
            Position of each axis (mm or deg) at each of the next n cycles. It must start within one
            cycle's travel of the present reference (APOS; RPOS for a motor axis with #DEFCON set,
            which is what its motor follows), keep each axis within its VEL, and keep each motor
            axis with #DEFCON set within its software limits.

        Raises
        ------
        InputError
            For a jump, a speed above VEL or a sample beyond a software limit; nothing moves.
        ControllerError
            If motors are disabled, faults are latched or the axes are moving.
        """
        axes = [self._axis_number(a, "move_axes_along axis") for a in axes]
        path = np.asarray(positions, dtype=np.float64)
        if len(set(axes)) != len(axes) or path.ndim != 2 or path.shape[1] != len(axes) or len(path) < 2:
            raise InputError(f"move_axes_along: positions of shape {path.shape} for axes {axes}; give (n ≥ 2, "
                             f"{len(axes)}) samples for distinct axes")
        if not np.all(np.isfinite(path)):
            raise InputError("move_axes_along: positions must be finite")
        self._require_enabled(axes, "move_axes_along")
        if np.any(self.axi[axes, E.ACTIVE]) or self.glob[E.STOPPING]:
            raise ControllerError(B.ERR_MOTION_IN_PROGRESS, f"move_axes_along refused: motion in progress on {axes}")
        defcon = (self.axi[axes, E.CONNECT_MODE] == E.CONNECT_NONE) & (self.axi[axes, E.MOTOR] >= 0)
        current = np.where(defcon, self.axr[axes, E.RPOS], self.axr[axes, E.APOS])
        samples = np.vstack([current, path])
        steps = np.abs(np.diff(samples, axis=0))
        limit = self.axr[axes, E.VEL] * self.cycle_time * 1.000001
        if np.any(steps > limit):
            k, j = np.argwhere(steps > limit)[0]
            raise InputError(f"positions[{k}]: axis {B.AXIS_LETTERS[axes[j]]} moves {steps[k, j]:.4g} in one cycle, "
                             f"above VEL·CTIME = {limit[j]:.4g} (a jump from the present reference or too fast)")
        low, high = self.axr[axes, E.SLLIMIT], self.axr[axes, E.SRLIMIT]
        outside = defcon & ((path < low) | (path > high))
        if np.any(outside):
            k, j = np.argwhere(outside)[0]
            raise InputError(f"positions[{k}]: axis {B.AXIS_LETTERS[axes[j]]} at {path[k, j]:.4f} is outside its "
                             f"software limits [{low[j]:.4f}, {high[j]:.4f}]")
        columns = [(k, B.POSE_AXES.index(a)) for k, a in enumerate(axes) if a in B.POSE_AXES]
        if columns and self._pose_drives_motors():
            user = np.tile(self.axr[self.pose_axes, E.APOS], (len(samples), 1))
            for k, j in columns:
                user[:, j] = samples[:, k]
            require_feasible_poses(self.robot, pose_from_user(user), self.cycle_time, "move_axes_along")
        vel = np.gradient(samples, self.cycle_time, axis=0)
        acc = np.gradient(vel, self.cycle_time, axis=0)
        self._load_tables(axes, samples.T, vel.T, acc.T)
        return float((len(samples) - 1) * self.cycle_time)

    def _load_tables(self, axes: list[int], pos: NDArray, vel: NDArray, acc: NDArray) -> None:
        """Profiles (len(axes), n) per cycle into the engine's tables and start them."""
        samples = pos.shape[1]
        if samples > self.tables.shape[2]:
            grown = np.zeros((8, 3, samples))
            grown[:, :, :self.tables.shape[2]] = self.tables
            self.tables = grown
        self.tables[axes, 0, :samples], self.tables[axes, 1, :samples], self.tables[axes, 2, :samples] = pos, vel, acc
        self.tables[axes, :, samples:] = self.tables[axes, :, samples - 1:samples]
        self.axi[axes, E.TABLE_LEN] = samples
        self.axr[axes, E.CURSOR] = 0.0
        self.axi[axes, E.ACTIVE] = 1
        self.axi[axes, E.MST] |= B.MST_MOVE     # moving from the command on, as MST reads on the controller

    def home(self) -> None:
        """Move to the home pose and wait; the twin's encoders are referenced from the start."""
        self.move_to(self.robot.home_pose)
        self.wait()
        self._homed = True

    def start_home(self) -> None:
        """Start the move to the home pose without waiting (the terminal's ``HOME``); ``homed`` turns
        True once it has ended."""
        self.move_to(self.robot.home_pose)
        self._homing = True

    @property
    def homed(self) -> bool:
        """True after home() (or a HOME command) reached the home pose."""
        if self._homing and not self.moving:
            self._homing = False
            self._homed = not self.faults
        return self._homed

    def halt(self) -> None:
        """Stop all motion along the path with each axis's DEC; motors stay enabled."""
        self._stop(E.STOP_HALT)

    def kill(self) -> None:
        """Stop all motion along the path with each axis's KDEC; motors stay enabled."""
        self._stop(E.STOP_KILL)

    def _stop(self, kind: int) -> None:
        E.start_stop(self.axr, self.axi, self.tables, self.glob, kind, self._geo, self.pose_axes, self.mot,
                     self._plant)

    # ----- faults -------------------------------------------------------------------------------
    def inject_fault(self, kind: str, band: int | None = None) -> None:
        """Inject a fault: ``drive``, ``encoder``, ``left_limit``, ``right_limit`` on a band (1..6), or ``estop``."""
        if kind == "estop":
            self.glob[E.ESTOP] = 1.0
            return
        if kind not in E.INJECT_BITS:
            raise InputError(f"inject_fault: kind {kind!r} not known; allowed: estop, {', '.join(E.INJECT_BITS)}")
        if band is None or not isinstance(band, (int, np.integer)) or not 1 <= int(band) <= 6:
            raise InputError(f"inject_fault: band {band!r}; give a band 1..6 for a {kind} fault")
        self.axi[self.robot.axes[int(band) - 1], E.INJECT] |= E.INJECT_BITS[kind]

    def clear_faults(self) -> None:
        """Remove injected causes and clear latched FAULT bits and MERR codes (motors stay disabled).

        Refused, changing nothing, while the cause of a latched fault is still present: a band's
        tension outside its limits (BAND_SLACK, BAND_OVERLOAD), a motor beyond its limit switch or
        software limit, a CONNECT formula that still fails. Cleared, such a fault would latch again
        a cycle later (or at the next ENABLE).

        Raises
        ------
        ControllerError
            ?3100 naming each fault whose cause persists, with the value and the limit.
        """
        causes = self._persisting_causes()
        if causes:
            raise ControllerError(B.ERR_COMMAND_REFUSED, "FCLEAR refused: the cause is still present: "
                                  + "; ".join(causes))
        self.glob[E.ESTOP] = 0.0
        self.axi[:, E.INJECT] = 0
        self.axi[:, E.FAULT] = 0
        self.axi[:, E.MERR] = 0
        self.connect_errors.clear()
        # A repaired encoder reads the motor again at once.
        self.axr[self.robot.axes, E.FPOS] = self.mot[:, E.FPOS_PREV] * 1e3

    def _persisting_causes(self) -> list[str]:
        """Latched faults whose cause is present once the injected ones are removed, one sentence each."""
        out = []
        force = self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6]
        for i, a in enumerate(int(x) for x in self.robot.axes):
            bits = int(self.axi[a, E.FAULT])
            fpos = self.mot[i, E.FPOS_PREV] * 1e3      # mm: the motor's true encoder reading
            lo, hi = self.mot[i, E.FORCE_MIN], self.mot[i, E.FORCE_MAX]
            checks = [
                (B.FAULT_BAND_SLACK, force[i] < lo, f"band {i + 1} tension {force[i]:.3g} N below f_min {lo:g} N"),
                (B.FAULT_BAND_OVERLOAD, force[i] > hi, f"band {i + 1} tension {force[i]:.3g} N above f_max {hi:g} N"),
                (B.FAULT_RL, fpos > self.axr[a, E.RIGHT_SWITCH],
                 f"axis {a} FPOS {fpos:.3f} mm beyond its right limit switch at {self.axr[a, E.RIGHT_SWITCH]:.3f} mm"),
                (B.FAULT_LL, fpos < self.axr[a, E.LEFT_SWITCH],
                 f"axis {a} FPOS {fpos:.3f} mm beyond its left limit switch at {self.axr[a, E.LEFT_SWITCH]:.3f} mm"),
                (B.FAULT_SRL, fpos > self.axr[a, E.SRLIMIT],
                 f"axis {a} at {fpos:.3f} mm beyond SRLIMIT {self.axr[a, E.SRLIMIT]:.3f} mm"),
                (B.FAULT_SLL, fpos < self.axr[a, E.SLLIMIT],
                 f"axis {a} at {fpos:.3f} mm below SLLIMIT {self.axr[a, E.SLLIMIT]:.3f} mm"),
            ]
            out += [text for bit, present, text in checks if bits & bit and present]
        apos = self.axr[:, E.APOS]
        for axis, formula in self._formulas.items():
            if self.axi[axis, E.FAULT] & B.FAULT_CONNECT:
                try:
                    value = float(formula(apos))
                    if not np.isfinite(value):
                        raise ValueError(f"RPOS({axis}) = {value}")
                except Exception as exc:     # noqa: BLE001 - the formula is user code; its failure is the cause
                    out.append(f"CONNECT RPOS({axis}) still fails: {type(exc).__name__}: {exc}")
        return out

    @property
    def faults(self) -> list[Fault]:
        """Latched faults, one entry per faulted axis."""
        out = []
        for a in range(8):
            bits = int(self.axi[a, E.FAULT])
            if bits:
                code = int(self.axi[a, E.MERR])
                band = int(self.axi[a, E.MOTOR]) + 1 if self.axi[a, E.MOTOR] >= 0 else None
                out.append(Fault(a, band, B.fault_names(bits), code, merr_text(code)))
        return out

    # ----- controller variables -----------------------------------------------------------------
    def variable(self, name: str, axis: int | str) -> float:
        """Read a per-axis controller variable in user units (APOS, RPOS, FPOS, FVEL, PE, VEL, ACC, DEC,
        JERK, KDEC, SLLIMIT, SRLIMIT, CERRV, TARGRAD, EFAC) or bits (MST, FAULT, FMASK, MERR, MFLAGS)."""
        key, axis = self._variable_key(name, axis)
        motor = int(self.axi[axis, E.MOTOR])
        if key in ("EFAC", "E2FAC", "STEPF"):
            # mm per encoder count of a motor axis; 1 on an axis without encoder. STEPF: the same
            # (a client that scales by STEPF then counts encoder steps).
            return float(self.mot[motor, E.MPC] * 1e3) if motor >= 0 else 1.0
        if key == "MFLAGS":
            # Bit 17 (#DEFCON) is 1 while RPOS simply follows APOS; bit 3 (#HOME) once homed.
            defcon = (1 << 17) if self.axi[axis, E.CONNECT_MODE] == E.CONNECT_NONE else 0
            return float(defcon | ((1 << 3) if self.homed else 0))
        if key == "E_TYPE":
            return 1.0 if motor >= 0 else 0.0       # hexaband: 1 = incremental encoder; 0 = none
        if key in ("E2_TYPE", "MFLAGSX", "F2POS", "ROFFS", "EOFFS", "E2OFFS", "E_AOFFS"):
            return 0.0                              # no second encoder, no offsets: FPOS = counts·EFAC
        if key == "EPOS":
            return float(self._counts()[motor]) if motor >= 0 else 0.0
        if key in _SETTINGS:
            return float(self._settings.get((key, axis), _SETTINGS[key]))
        if key in _INT_VARIABLES:
            return float(self.axi[axis, _INT_VARIABLES[key]])
        return float(self.axr[axis, _REAL_VARIABLES[key]])

    def set_variable(self, name: str, axis: int | str, value: float) -> None:
        """Write a per-axis setting: VEL, ACC, DEC, JERK, KDEC (> 0), SLLIMIT < SRLIMIT, CERRV and TARGRAD (> 0),
        FMASK (bits). Positions and states change only through motion and the controller itself."""
        key, axis = self._variable_key(name, axis)
        if key not in _WRITABLE:
            raise ArgumentRefused(f"{key}({axis}) is read-only here; writable: {', '.join(sorted(_WRITABLE))}",
                                  B.READ_ONLY)
        value = float(value)
        if not np.isfinite(value):
            raise ArgumentRefused(f"{key}({axis}) = {value}: give a finite value")
        if key == "FMASK":
            self.axi[axis, E.FMASK] = int(value)
            return
        if key in _SETTINGS:
            if key != "FDEF" and value <= 0:
                raise ArgumentRefused(f"{key}({axis}) = {value}: must be > 0")
            self._settings[(key, axis)] = int(value) if key == "FDEF" else value
            return
        if key in ("VEL", "ACC", "DEC", "JERK", "KDEC", "CERRV", "TARGRAD") and value <= 0:
            raise ArgumentRefused(f"{key}({axis}) = {value}: must be > 0")
        if key == "SLLIMIT" and value >= self.axr[axis, E.SRLIMIT]:
            raise ArgumentRefused(f"SLLIMIT({axis}) = {value} must stay below SRLIMIT({axis}) = {self.axr[axis, E.SRLIMIT]}")
        if key == "SRLIMIT" and value <= self.axr[axis, E.SLLIMIT]:
            raise ArgumentRefused(f"SRLIMIT({axis}) = {value} must stay above SLLIMIT({axis}) = {self.axr[axis, E.SLLIMIT]}")
        self.axr[axis, _REAL_VARIABLES[key]] = value

    @staticmethod
    def _variable_key(name: str, axis: int) -> tuple[str, int]:
        key = name.upper()
        known = B.AXIS_VARIABLES
        if key not in known:
            raise InputError(f"variable {name!r} not known; known: {', '.join(sorted(known))}")
        try:
            return key, SimController._axis_number(axis, f"{key} axis")
        except InputError:
            raise InputError(f"{key}({axis!r}): axis must be 0..7 or one of {B.AXIS_LETTERS}") from None

    # ----- CONNECT ------------------------------------------------------------------------------
    def set_connect(self, axis: int, formula: Callable[[NDArray[np.float64]], float] | None) -> None:
        """Plug a CONNECT formula into an axis: RPOS(axis) = formula(APOS of all 8 axes), user units.

        ``None`` restores the default: the band transmission for a motor axis, RPOS = APOS otherwise.
        As on the controller, the mapping cannot change while the axis's motor is enabled (?1078).
        """
        axis = self._axis_number(axis, "set_connect axis")
        if self.axi[axis, E.MST] & B.MST_ENABLE:
            raise ControllerError(B.ERR_MFLAGS_WHILE_ENABLED, f"MFLAGS({axis}) cannot change while the motor is enabled")
        if formula is None:
            self._formulas.pop(axis, None)
            self.axi[axis, E.CONNECT_MODE] = E.CONNECT_TRANSMISSION if self.axi[axis, E.MOTOR] >= 0 else E.CONNECT_NONE
        else:
            self._formulas[axis] = formula
            self.axi[axis, E.CONNECT_MODE] = E.CONNECT_EXTERNAL

    def connect_formula(self, axis: int, formula: Callable[[NDArray[np.float64]], float]) -> None:
        """ACSPL+ ``CONNECT RPOS(axis) = formula``: allowed once MFLAGS(axis).#DEFCON is 0, also while
        enabled (the program's formula replaces the default connect in the next cycle)."""
        axis = self._axis_number(axis, "CONNECT axis")
        if self.axi[axis, E.CONNECT_MODE] == E.CONNECT_NONE:
            raise ControllerError(B.ERR_CONNECT_DEFCON, f"CONNECT RPOS({axis}) refused: MFLAGS({axis}).#DEFCON is 1; "
                                  "clear it (with the motor disabled) first")
        self._formulas[axis] = formula
        self.axi[axis, E.CONNECT_MODE] = E.CONNECT_EXTERNAL

    def set_depends(self, axis: int, axes: Sequence[int]) -> None:
        """ACSPL+ ``DEPENDS axis, (axes)``: the axes whose motion the connected axis follows (its
        ``MST.#MOVE`` and ``PTP/e`` waits include them)."""
        axis = self._axis_number(axis, "DEPENDS axis")
        self._depends[axis] = [self._axis_number(a, "DEPENDS axis") for a in axes]

    def set_defcon(self, axis: int, value: float) -> None:
        """Write MFLAGS(axis).#DEFCON: 1 makes RPOS follow APOS, 0 lets CONNECT drive RPOS.

        Refused (?1078) while the axis's motor is enabled. With 0 and no CONNECT yet, a motor axis
        keeps the default band-transmission connect and other axes hold their RPOS.
        """
        axis = self._axis_number(axis, "MFLAGS axis")
        if self.axi[axis, E.MST] & B.MST_ENABLE:
            raise ControllerError(B.ERR_MFLAGS_WHILE_ENABLED, f"MFLAGS({axis}) cannot change while the motor is enabled")
        if value:
            self._formulas.pop(axis, None)
            self.axi[axis, E.CONNECT_MODE] = E.CONNECT_NONE
        elif self.axi[axis, E.CONNECT_MODE] == E.CONNECT_NONE:
            if self.axi[axis, E.MOTOR] >= 0:
                self.axi[axis, E.CONNECT_MODE] = E.CONNECT_TRANSMISSION
            else:
                self.axr[axis, E.EXT_RPOS] = self.axr[axis, E.RPOS]
                self.axi[axis, E.CONNECT_MODE] = E.CONNECT_EXTERNAL

    def set_position(self, name: str, axis: int, value: float) -> None:
        """ACSPL+ ``SET APOS(axis) = value``: redefine an idle axis's reference position (user units).

        Only APOS is supported in the twin, on an axis that is not moving and that no enabled motor
        follows through the default connect (that would make the platform jump).
        """
        axis = self._axis_number(axis, "SET axis")
        if name.upper() != "APOS":
            raise ControllerError(B.ERR_COMMAND_REFUSED, f"SET {name.upper()}({axis}) is not supported by the twin; "
                                  "SET APOS only")
        if not np.isfinite(value):
            raise InputError(f"SET APOS({axis}) = {value}: give a finite value")
        if self.axis_moving(axis):
            raise ControllerError(B.ERR_MOTION_IN_PROGRESS, f"SET APOS({axis}) refused: axis is moving")
        if axis in B.POSE_AXES and np.any(self.enabled):
            raise ControllerError(B.ERR_COMMAND_REFUSED, f"SET APOS({axis}) refused: the pose axes carry the "
                                  "platform pose while motors are enabled")
        self.axr[axis, E.APOS] = float(value)

    # ----- state and recording ------------------------------------------------------------------
    def motor_references(self, pose: NDArray[np.float64]) -> NDArray[np.float64]:
        """Motor lengths (m) the built-in CONNECT commands at a pose (m, rad), at the compensation level.

        The engine's own band model (``engine.band_lengths``), so what the cycle commands and what
        the Python side expects agree to the last bit.
        """
        values = np.empty(6)
        aux = np.full((6, AUX_SIZE), np.nan)
        if not E.band_lengths(np.asarray(pose, dtype=np.float64), self._geo, int(self.glob[E.LEVEL]), self._plant,
                              np.empty((3, 3)), values, aux):
            raise UnreachablePoseError(f"pose {np.asarray(pose).tolist()}: the band model has no solution",
                                       ["geometry"])
        return values

    def _feedback_pose(self) -> NDArray[np.float64]:
        """Forward kinematics of the encoders at the compensation level."""
        counts = self._counts()
        result = self.robot.transmission(self.compensation).pose_from_counts(counts, guess=self._last_feedback)
        if result.converged:
            self._last_feedback = result.pose
        return self._last_feedback

    def _counts(self) -> NDArray[np.int64]:
        r = self.robot
        fpos = self.axr[r.axes, E.FPOS] * 1e-3
        return counts_from_lengths(fpos, r.zero_offset, r.direction, self.mot[:, E.MPC])

    def state(self) -> ControllerState:
        """A snapshot: commanded and feedback pose, motor lengths and counts, band forces, faults."""
        axes = self.robot.axes
        feedback = self._feedback_pose()
        return ControllerState(
            time=self.time,
            pose_command=pose_from_user(self.axr[self.pose_axes, E.APOS]),
            pose_feedback=feedback.copy(),
            motor_lengths_command=self.axr[axes, E.RPOS] * 1e-3,
            motor_lengths_feedback=self.axr[axes, E.FPOS] * 1e-3,
            following_error=self.axr[axes, E.PE] * 1e-3,
            motor_counts=self._counts(),
            band_lengths=self.robot.transmission("full").bands(feedback).free_length,
            band_force=self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6].copy(),
            enabled=self.enabled,
            moving=self.moving,
            faults=self.faults,
            pose_true=self.sensors[E.SENSOR_POSE:E.SENSOR_POSE + 6].copy(),
        )

    def record(self, channels: Sequence[str], period: float | None = None, path: str | None = None,
               capacity: int | None = None, flush_every: int = 1000) -> Recording:
        """Start data collection of named channels every ``period`` s (default every cycle).

        Channels: ``time``, ``APOS(i)``, ``RPOS(i)``, ``FPOS(i)``, ``FVEL(i)``, ``PE(i)``, ``MST(i)``,
        ``FAULT(i)`` for axes i = 0..7 (or letters, ``X_FPOS``), ``band_force(k)`` for bands 1..6,
        ``accel(x|y|z)``, ``pose(x|y|z|a|b|c)``, ``velocity(vx|vy|vz|wx|wy|wz)``. Values are in the
        controller's user units (mm, deg) for axis variables and SI for sensors. With ``path`` the
        samples also go to an HDF5 file, written and flushed every ``flush_every`` samples. With
        ``capacity`` the collection ends after that many samples (default: unbounded). Stop with
        ``recording.stop()``.
        """
        if self._recordings:
            raise ControllerError(B.ERR_MOTION_IN_PROGRESS, "data collection already running; stop it first")
        if period is None:
            period = self.cycle_time
        cycles = period / self.cycle_time
        if not np.isfinite(cycles) or cycles < 1 - 1e-9 or abs(cycles - round(cycles)) > 1e-6:
            raise InputError(f"record: period {period} s must be a whole number of cycles of {self.cycle_time} s")
        spec = resolve_channels(channels)
        recording = Recording(list(channels), period, path, self._stop_recording, flush_every, capacity)
        self.dc_spec = spec
        # The engine fills dc_buf within one call of at most FAST_CHUNK_CYCLES cycles; _after_chunk drains it.
        self.dc_buf = np.zeros((len(spec), max(CHUNK_CYCLES, FAST_CHUNK_CYCLES)))
        self.glob[E.DC_PERIOD] = round(cycles)
        self.glob[E.DC_COUNT] = 0
        self.glob[E.DC_PHASE] = 0
        self._recordings.append(recording)
        return recording

    def _after_chunk(self) -> None:
        if not self._recordings:
            return
        n = int(self.glob[E.DC_COUNT])
        if n:
            self._recordings[0].append(self.dc_buf[:, :n])
            self.glob[E.DC_COUNT] = 0

    def _stop_recording(self, recording: Recording) -> None:
        self._after_chunk()
        self.glob[E.DC_PERIOD] = 0
        self._recordings.remove(recording)

    def close(self, disable: bool = True) -> None:
        """Stop recordings, and motion and motors unless ``disable`` is False (the twin holds no other
        resources)."""
        for recording in list(self._recordings):
            recording.stop()
        if disable:
            self.disable()

    # ----- terminal -----------------------------------------------------------------------------
    def terminal(self, line: str) -> str:
        """One ACSPL+ line as a terminal sends it: ``?expr`` gives the value's text, a command gives
        "" once done (``PTP/e`` after its axes stop), an error gives ``?NNNN``."""
        from ..control.vocabulary import answer

        try:
            reply = answer(self, line)
        except Exception as exc:      # noqa: BLE001 - every failure of a terminal line is a ?NNNN reply
            return f"?{error_of(exc)[0]}"
        for axis in reply.wait_axes:
            while self.axis_moving(axis):
                self._run(1)
        return reply.text

    def __enter__(self) -> "SimController":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
