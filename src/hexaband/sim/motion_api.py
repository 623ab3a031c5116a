"""The motion side of the twin's Controller API: checked PTP, jog, PATH … ENDS, streamed paths, home.

:class:`MotionAPI` is a base of ``SimController``. It needs from the controller the engine's arrays
(``axr``, ``axi``, ``glob``, ``tables``), ``robot``, ``cycle_time`` (s), ``pose_axes``, the PATH being
collected (``_path``), the DEPENDS table (``_depends``), the homing flags (``_homed``, ``_homing``),
``moving``, ``faults``, the plans checked so far (``_plans``, a ``PlanCache``), ``wait()``, ``_axis_number()``,
``_motor_axes()`` and ``_refuse_if_faulted()``.
Every move is planned and checked in band space before anything moves, then loaded into the engine's
tables (``_load_tables``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, UnreachablePoseError
from ..motion.feasibility import Feasibility, statically_feasible
from ..motion.plan import Samples, require_feasible, require_feasible_poses, resolve, stream_feasibility
from ..motion.profile import jerk_limited
from ..robot.arrays import as_batch
from ..robot.reachability import check, require_reachable, require_reachable_line
from ..units import pose_from_user, user_from_pose
from ..control import codes as B
from . import engine as E
from .plan_cache import PlanCache
from .refusal import POSE, ControllerError, records_refusal
from .settings import JOG_LIMIT_S, MAX_PTP_S, PATH_MAX_POINTS
from .twin_base import TwinBase

if TYPE_CHECKING:
    from ..control.state import Fault

__all__ = ["MotionAPI"]


class MotionAPI(TwinBase):
    """Motion commands of a controller with the engine's arrays, its robot and its cycle time."""

    _path: dict | None
    _homed: bool
    _homing: bool
    _plans: PlanCache
    moving: bool
    faults: list[Fault]
    #: False: a bare controller, as a SPiiPlus is: moves run as profiled, with no reachability check,
    #: band-space check or time scaling of hexaband's; only the controller's own variables (XVEL,
    #: XACC, software limits, FMASK) and its programs bound them. For showing what a generated
    #: program's envelope holds on its own.
    checked: bool = True

    if TYPE_CHECKING:
        def wait(self, timeout: float = 60.0) -> None: ...

        def profile_limit(self, name: str, axis: int) -> float: ...

        @staticmethod
        def _axis_number(axis: int | str, what: str) -> int: ...

        def _motor_axes(self) -> NDArray[np.int64]: ...

        def _refuse_if_faulted(self, what: str) -> None: ...

    def _require_enabled(self, axes: Sequence[int], what: str) -> None:
        self._refuse_if_faulted(what)
        motors = [a for a in axes if self.axi[a, E.MOTOR] >= 0 or self.axi[a, E.CONNECT_MODE] != E.CONNECT_NONE]
        needed = set(int(x) for x in self._motor_axes()) if any(a in B.POSE_AXES for a in axes) else set(motors)
        off = [a for a in sorted(needed) if not self.axi[a, E.MST] & B.MST_ENABLE]
        if off:
            raise ControllerError(B.MOTOR_DISABLED, f"{what} refused: motor must be enabled on axes {off}; "
                                                    "enable first")

    @records_refusal(lambda self, *a, **k: POSE)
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
        InputError
            For a pose that is not 6 finite numbers or a limit that is not a positive number (checked
            before the geometry, so bad input is named as such even when the target is unreachable).
        ControllerError
            If motors are disabled, faults are latched or a motion is in progress.
        """
        target = as_batch(pose, "pose", unit="m and rad")
        if target.shape != (6,):
            raise InputError(f"pose: shape {target.shape}; give one pose of 6 values")
        axes = self._free_pose_axes("move_to")
        goal = user_from_pose(target)
        vel, acc, jerk = self._profile(axes, limits)       # bad limits are bad input, named before the geometry
        # The target (its own message) and the straight line to it, in one check.
        self._require_reachable_move(pose_from_user(goal), target, "move_to")
        return self._start_ptp(axes, goal, vel, acc, jerk, "move_to", line_checked=True)

    def _free_pose_axes(self, what: str) -> list[int]:
        """The pose axes, for a command ``what`` that moves the platform: refused unless they are
        enabled with no fault latched and nothing moves."""
        axes = list(B.POSE_AXES)
        self._require_enabled(axes, what)
        if self.moving:
            raise ControllerError(B.MOTION_IN_PROGRESS, f"{what} refused: motion in progress")
        return axes

    def _require_reachable_move(self, end: NDArray[np.float64], target: NDArray[np.float64], what: str) -> None:
        """Refuse a move of the pose to ``target`` (m, rad, as asked; ``end`` the pose it commands)
        unless the target, and where the pose drives the motors the straight line to it from the
        present command, pass ``check``; a line that passed is remembered (``PlanCache``)."""
        if not self.checked:
            return
        if not self._pose_drives_motors():
            require_reachable(self.robot, target, what)
            return
        start = pose_from_user(self.axr[self.pose_axes, E.APOS])
        key = PlanCache.key("line", start, end)
        if self._plans.get(key) is None:
            require_reachable_line(self.robot, start, end, what, asked=target)
            self._plans.put(key, True)

    @records_refusal(lambda self, axes, *a, **k: axes)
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
            if self.checked:
                require_reachable(self.robot, pose_from_user(user), "move_axes")
        self._require_enabled(axes, "move_axes")
        if np.any(self.axi[axes, E.ACTIVE]) or self.glob[E.STOPPING]:
            raise ControllerError(B.MOTION_IN_PROGRESS, f"move_axes refused: motion in progress on {axes}")
        vel, acc, jerk = self._profile(axes, None)
        if velocity is not None:
            if not np.isfinite(velocity) or velocity <= 0:
                raise InputError(f"move_axes: velocity {velocity}; give a finite velocity > 0")
            vel[:] = velocity
        return self._start_ptp(axes, goal, vel, acc, jerk, "move_axes")

    @records_refusal(lambda self, axes, *a, **k: axes)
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
        speeds = np.minimum(speeds, [self.profile_limit("VEL", a) for a in axes])      # at most XVEL
        sign = -1.0 if velocity is not None and velocity < 0 else 1.0
        direction = np.full(len(axes), sign)
        start = self.axr[axes, E.APOS].copy()
        reach = float(speeds.max()) * JOG_LIMIT_S
        pose_axes = [k for k, a in enumerate(axes) if a in B.POSE_AXES]
        if pose_axes and self.checked:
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

    @records_refusal(lambda self, axes, *a, **k: axes)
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
            raise ControllerError(B.COMMAND_REFUSED, f"{what} without PATH")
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

    def _start_ptp(self, axes: list[int], goal: NDArray[np.float64], vel, acc, jerk, what: str,
                   line_checked: bool = False) -> float:
        """Plan, check and start a synchronised PTP of ``axes`` to ``goal`` (user units); its duration, s.

        ``line_checked``: the straight line to the goal has passed ``check`` already
        (``_require_reachable_move``). A plan asked for again comes from ``_plans``.
        """
        start = self.axr[axes, E.APOS].copy()
        vel, acc, jerk = self._inside_envelope(axes, start, goal, vel, acc, jerk, what)
        drives = self._pose_drives_motors()
        key = PlanCache.key("ptp", axes, start, goal, vel, acc, jerk, self.axr[self.pose_axes, E.APOS], drives)
        planned = self._plans.get(key)
        if planned is None:
            profile, feasibility, user = self._feasible_ptp(axes, start, goal, vel, acc, jerk, what, line_checked)
            band = None if feasibility is None else self._band_table(user, feasibility)
            planned = (profile, band)
            self._plans.put(key, planned, len(profile.times))
        profile, band = planned
        self._load_tables(axes, profile.poses.T, profile.rates.T, profile.accelerations.T, band)
        return float(profile.times[-1])

    def _inside_envelope(self, axes: list[int], start: NDArray[np.float64], goal: NDArray[np.float64], vel, acc,
                         jerk, what: str):
        """A PTP's velocity, acceleration and jerk (user units) at most each axis's maxima in force
        (XVEL, XACC, XACC / JERK_RAMP_S: ``profile_limit``), whatever VEL, ACC, JERK or ``PTP/v``
        asked.

        Raises
        ------
        ControllerError
            ``?3100`` when even the fastest profile these values allow would take longer than
            ``MAX_PTP_S`` (a tiny VEL, ACC or JERK): nothing is planned, nothing moves.
        """
        top = np.array([[self.profile_limit(name, a) for a in axes] for name in ("VEL", "ACC", "JERK")])
        vel, acc, jerk = np.minimum(vel, top[0]), np.minimum(acc, top[1]), np.minimum(jerk, top[2])
        travel = np.abs(np.asarray(goal, dtype=np.float64) - start)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            # The shortest time any jerk-limited profile within these limits needs for each travel.
            shortest = np.maximum.reduce([travel / vel, 2.0 * np.sqrt(travel / acc), np.cbrt(32.0 * travel / jerk)])
        shortest = np.where(travel > 0, shortest, 0.0)
        if not np.all(shortest <= MAX_PTP_S):
            k = int(np.argmax(np.where(np.isfinite(shortest), shortest, np.inf)))
            raise ControllerError(B.COMMAND_REFUSED, f"{what} refused: axis {axes[k]} would take at least "
                                  f"{shortest[k]:.3g} s with VEL {vel[k]:.3g}, ACC {acc[k]:.3g}, JERK {jerk[k]:.3g}; "
                                  f"a PTP may take at most {MAX_PTP_S:g} s")
        return vel, acc, jerk

    def _pose_drives_motors(self) -> bool:
        """True if a motor follows the pose axes (not every motor axis has #DEFCON set)."""
        return bool(np.any(self.axi[self.robot.axes, E.CONNECT_MODE] != E.CONNECT_NONE))

    def _feasible_ptp(self, axes: list[int], start: NDArray[np.float64], goal: NDArray[np.float64], vel, acc,
                      jerk, what: str, line_checked: bool
                      ) -> tuple[Samples, Feasibility | None, tuple[NDArray[np.float64], ...] | None]:
        """The jerk-limited profile (user units) of ``axes`` from ``start`` to ``goal``, checked in band
        space, its check and the pose axes' motion it commands (``_pose_profile``); both None where
        the pose drives no motor.

        Where pose axes move the platform, the pose trajectory the profile commands is checked at every
        cycle as the planner checks its plans (``motion.plan.resolve``: band forces with acceleration and
        velocity terms, band speed and acceleration, motor speed and torque; the workspace geometry
        along the straight line, ``require_reachable_line``, unless ``line_checked``: the caller has
        checked it) and the whole profile is slowed down (VEL·s, ACC·s², JERK·s³) until it passes,
        or refused.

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

        if not any(a in B.POSE_AXES for a in axes) or not self._pose_drives_motors() or not self.checked:
            return profile(1.0), None, None
        base = self.axr[self.pose_axes, E.APOS].copy()
        users: dict[float, tuple[NDArray[np.float64], ...]] = {}

        def pose_samples(scale: float) -> Samples:
            p = profile(scale)
            users[scale] = self._pose_profile(axes, p, base)
            # The user → SI map is linear: rates and accelerations convert as positions do.
            return Samples(p.times, *(pose_from_user(x) for x in users[scale]))

        # The profile is phase-synchronised: a straight line in pose space, whose geometry is checked
        # once along the line rather than at every cycle (a long jog has tens of thousands of samples).
        if not line_checked:
            end = base.copy()
            for k, a in enumerate(axes):
                if a in B.POSE_AXES:
                    end[B.POSE_AXES.index(a)] = goal[k]
            require_reachable_line(self.robot, pose_from_user(base), pose_from_user(end), what)
        plan = resolve("ptp", self.robot, pose_samples, dt, None, None, "scale", reachability=False).require(what)
        return profile(plan.scale), plan.feasibility, users[plan.scale]

    @staticmethod
    def _pose_profile(axes: list[int], profile: Samples, base: NDArray[np.float64]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The pose axes' positions, rates and accelerations (user units, (n, 6) each) while ``axes``
        run ``profile``: the other pose axes stay at ``base`` (their APOS) with no rate."""
        user = np.tile(base, (len(profile.times), 1))
        rates, accelerations = np.zeros_like(user), np.zeros_like(user)
        for k, a in enumerate(axes):
            if a in B.POSE_AXES:
                j = B.POSE_AXES.index(a)
                user[:, j], rates[:, j], accelerations[:, j] = (profile.poses[:, k], profile.rates[:, k],
                                                               profile.accelerations[:, k])
        return user, rates, accelerations

    def _band_table(self, user: tuple[NDArray[np.float64], ...], feasibility: Feasibility
                    ) -> NDArray[np.float64] | None:
        """The engine's band table (``engine.BT_SIZE`` columns) of a checked pose motion: the pose
        axes' APOS, RVEL and RACC it is made for (user units, (n, 6) each, as the tables hold them),
        the motor lengths its check solved and the model feed-forward −f·r/N of the tensions it
        found; None where the twin's CONNECT is not the full band model that the check solves."""
        if self.glob[E.LEVEL] != E.COMPENSATION["full"]:
            return None
        table = np.empty((len(user[0]), E.BT_SIZE))
        for column, values in zip((E.BT_APOS, E.BT_RVEL, E.BT_RACC), user):
            table[:, column:column + 6] = values
        table[:, E.BT_LENGTH:E.BT_LENGTH + 6] = feasibility.motor_lengths
        table[:, E.BT_FF:E.BT_FF + 6] = -feasibility.band_force * feasibility.wound_radius / self.belief.record.belt
        return table

    @records_refusal(lambda self, *a, **k: POSE)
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
        axes = self._free_pose_axes("move_along")
        user = user_from_pose(path)
        current = self.axr[self.pose_axes, E.APOS]
        steps = np.abs(np.diff(np.vstack([current, user]), axis=0))
        limit = self.axr[self.pose_axes, E.VEL] * self.cycle_time * 1.000001
        if np.any(steps > limit):
            k, j = np.argwhere(steps > limit)[0]
            raise InputError(f"poses[{k}]: axis {B.AXIS_LETTERS[B.POSE_AXES[j]]} moves {steps[k, j]:.4g} in one cycle, "
                             f"above VEL·CTIME = {limit[j]:.4g} (a jump from the present command or too fast)")
        samples = np.vstack([current, user])
        drives = self._pose_drives_motors()
        vel = np.gradient(samples, self.cycle_time, axis=0)
        acc = np.gradient(vel, self.cycle_time, axis=0)
        key = PlanCache.key("stream", samples, drives)
        planned = self._plans.get(key)
        if planned is None:
            feasibility = self._check_stream(pose_from_user(samples), drives)
            planned = (None if feasibility is None else self._band_table((samples, vel, acc), feasibility),)
            self._plans.put(key, planned, len(samples))
        self._load_tables(axes, samples.T, vel.T, acc.T, planned[0])
        return float((len(samples) - 1) * self.cycle_time)

    def _check_stream(self, poses: NDArray[np.float64], drives: bool) -> Feasibility | None:
        """``move_along``'s check of the present command and its samples (m, rad): reachability of each,
        in one pass along the trajectory, and where the pose drives the motors the band space of the
        stream (returned), both from one pass of the band model and the statics along it."""
        feasibility = stream_feasibility(self.robot, poses, self.cycle_time) if drives else None
        verdict = check(self.robot, poses, along=True) if feasibility is None else feasibility.reachability
        if not np.all(verdict.ok):
            k = int(np.flatnonzero(~verdict.ok)[0])
            where = "the present command" if k == 0 else f"sample {k - 1}"
            raise UnreachablePoseError(f"move_along refused: {where} is not reachable", verdict.reasons(k))
        return None if feasibility is None else require_feasible(feasibility, "move_along")

    @records_refusal(lambda self, axes, *a, **k: axes)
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
            raise ControllerError(B.MOTION_IN_PROGRESS, f"move_axes_along refused: motion in progress on {axes}")
        defcon = (self.axi[axes, E.CONNECT_MODE] == E.CONNECT_NONE) & (self.axi[axes, E.MOTOR] >= 0)
        current = np.where(defcon, self.axr[axes, E.RPOS], self.axr[axes, E.APOS])
        samples = np.vstack([current, path])
        self._check_axis_samples(axes, samples, defcon, "move_axes_along",
                                 " (a jump from the present reference or too fast)")
        vel = np.gradient(samples, self.cycle_time, axis=0)
        acc = np.gradient(vel, self.cycle_time, axis=0)
        self._load_tables(axes, samples.T, vel.T, acc.T)
        return float((len(samples) - 1) * self.cycle_time)

    @records_refusal(lambda self, axes, *a, **k: axes)
    def extend_axes_along(self, axes: Sequence[int], positions: ArrayLike) -> float:
        """Append samples (one per controller cycle, user units) to the path the axes follow now, as
        a controller consumes the POINTs of a running PATH; returns the duration added (s).

        The axes must be running one ``move_axes_along`` path together (else ``?3100``: start a new
        one). The new samples are checked as ``move_axes_along`` checks its own, from the path's last
        sample on (a jump, VEL, software limits, the band space of the pose axes); nothing changes
        on a refusal.
        """
        axes = [self._axis_number(a, "extend_axes_along axis") for a in axes]
        path = np.asarray(positions, dtype=np.float64)
        if path.ndim != 2 or path.shape[1] != len(axes) or len(path) < 1 or not np.all(np.isfinite(path)):
            raise InputError(f"extend_axes_along: positions of shape {path.shape}; give (n ≥ 1, {len(axes)}) "
                             "finite samples")
        lengths = self.axi[axes, E.TABLE_LEN]
        if not np.all(self.axi[axes, E.ACTIVE]) or self.glob[E.STOPPING] or np.any(lengths != lengths[0]):
            raise ControllerError(B.COMMAND_REFUSED, f"extend_axes_along refused: axes {axes} do not run one "
                                  "path together")
        n = int(lengths[0])
        last = self.tables[axes, 0, n - 1]
        samples = np.vstack([last, path])
        defcon = (self.axi[axes, E.CONNECT_MODE] == E.CONNECT_NONE) & (self.axi[axes, E.MOTOR] >= 0)
        self._check_axis_samples(axes, samples, defcon, "extend_axes_along")
        # Velocity and acceleration across the joint from the path's last samples on.
        head = self.tables[axes, 0, max(n - 2, 0):n].T
        whole = np.vstack([head[:-1], samples])
        vel = np.gradient(whole, self.cycle_time, axis=0)
        acc = np.gradient(vel, self.cycle_time, axis=0)
        vel, acc = vel[len(head) - 1:], acc[len(head) - 1:]
        total = n + len(path)
        if total > self.tables.shape[2]:
            grown = np.zeros((8, 3, max(total, 2 * self.tables.shape[2])))
            grown[:, :, :self.tables.shape[2]] = self.tables
            self.tables = grown
        self.tables[axes, 0, n - 1:total] = samples.T
        self.tables[axes, 1, n - 1:total] = vel.T
        self.tables[axes, 2, n - 1:total] = acc.T
        self.tables[axes, :, total:] = self.tables[axes, :, total - 1:total]
        self.axi[axes, E.TABLE_LEN] = total
        self.glob[E.BAND_ROWS] = 0          # the band table no longer covers the whole path
        return float(len(path) * self.cycle_time)

    def _check_axis_samples(self, axes: list[int], samples: NDArray[np.float64], defcon: NDArray[np.bool_],
                            what: str, jump_note: str = "") -> None:
        """InputError unless the per-cycle samples (n + 1, len(axes)) of the axes (user units; the first
        row where the axes are now) keep each step within VEL·CTIME, each motor axis with #DEFCON set
        (``defcon``) within its software limits, and the pose axes' poses in the band space."""
        steps = np.abs(np.diff(samples, axis=0))
        limit = self.axr[axes, E.VEL] * self.cycle_time * 1.000001
        if np.any(steps > limit):
            k, j = np.argwhere(steps > limit)[0]
            raise InputError(f"positions[{k}]: axis {B.AXIS_LETTERS[axes[j]]} moves {steps[k, j]:.4g} in one cycle, "
                             f"above VEL·CTIME = {limit[j]:.4g}{jump_note}")
        path = samples[1:]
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
            require_feasible_poses(self.robot, pose_from_user(user), self.cycle_time, what)

    def _load_tables(self, axes: list[int], pos: NDArray, vel: NDArray, acc: NDArray,
                     band: NDArray[np.float64] | None = None) -> None:
        """Profiles (len(axes), n) per cycle into the engine's tables and start them, with the band
        table of a checked pose motion (``_band_table``; None: CONNECT solves every cycle)."""
        self.glob[E.BAND_ROWS] = 0
        if band is not None:
            if len(band) > len(self._work.band_table):
                self._work = self._work._replace(band_table=np.empty((len(band), E.BT_SIZE)))
            self._work.band_table[:len(band)] = band
            self.glob[E.BAND_ROWS] = len(band)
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
        self._free_pose_axes("home")            # refused as home (not as the move_to it makes)
        self.move_to(self.robot.home_pose)
        self.wait()
        self._homed = True

    @records_refusal(lambda self: POSE)
    def start_home(self) -> None:
        """Start the move to the home pose without waiting (the terminal's ``HOME``); ``homed`` turns
        True once it has ended."""
        self._free_pose_axes("HOME")
        self.move_to(self.robot.home_pose)
        self._homing = True

    @property
    def homed(self) -> bool:
        """True after home() (or a HOME command) reached the home pose."""
        if self._homing and not self.moving:
            self._homing = False
            self._homed = not self.faults
        return self._homed
