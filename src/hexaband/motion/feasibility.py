"""The band-space check of a sampled pose trajectory, and the time scaling that would make it pass.

Every sample of a trajectory is checked, vectorised over samples and bands:

``reachability``       ``robot.check`` at each pose (workspace, static band forces); cannot be fixed by
                       slowing down
``pose_velocity``, ``pose_acceleration``, ``pose_jerk``   per pose coordinate against ``PoseLimits``
``band_speed``, ``band_acceleration``    motor-length rate and acceleration after the band model
                       (``level``: full by default)
``motor_speed``        at the motor shaft
``motor_torque``       drive inverse dynamics (inertia, friction, tension·radius through the belt)
``band_force``         tensions under the trajectory's accelerations (platform inverse dynamics)

Running the same path s times as fast (s < 1: slower) multiplies velocities by s, accelerations by
s² and jerks by s³, and the dynamic tensions by s²; ``max_scale`` is the largest s ≤ 1 for which
every constraint holds at every scale up to s, solved from these laws without re-planning: each
constraint of each sample is a polynomial in s (the motor torque a quadratic, through the drum's
inertia, viscous friction and the tension), so its first crossing of the limit is a root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..robot import Robot
from ..robot import kernels as K
from ..robot.jit import njit
from ..robot.reachability import CheckResult, check
from .dynamics import band_space_along, band_tensions, drive_of, tensions_along
from .limits import BandLimits, PoseLimits

__all__ = ["Violation", "Feasibility", "check_motion", "statically_feasible", "POSE_LETTERS", "SCALE_MIN"]

POSE_LETTERS = "xyzabc"
SCALE_MIN = 1e-3          # slowest time scaling tried (a move 1000 times slower than asked)
_RTOL = 1e-6              # relative slack on every limit (sampling and rounding)


@dataclass(frozen=True)
class Violation:
    """One broken constraint of a trajectory.

    Attributes
    ----------
    constraint : str
        ``reachability:<name>`` (names of ``robot.check``), ``pose_velocity``, ``pose_acceleration``,
        ``pose_jerk``, ``band_speed``, ``band_acceleration``, ``motor_speed``, ``motor_torque``, ``band_force``.
    item : str
        ``band 3`` or ``axis x`` or ``pose``.
    time : float
        s from the trajectory's start: the first sample where it breaks.
    value : float
        The worst value over the trajectory (SI, ``unit``); for reachability the first failing sample's index.
    limit : float
        The limit broken (SI, ``unit``); NaN for reachability.
    unit : str
    detail : str
        Reasons from ``robot.check`` for reachability, else empty.
    """

    constraint: str
    item: str
    time: float
    value: float
    limit: float
    unit: str
    detail: str = ""

    def __str__(self) -> str:
        if self.constraint.startswith("reachability"):
            return f"{self.constraint} at t = {self.time:.3f} s: {self.detail}"
        return (f"{self.constraint}: {self.item} reaches {self.value:.4g} {self.unit} "
                f"(first at t = {self.time:.3f} s), "
                f"limit {self.limit:.4g} {self.unit}")


@dataclass(frozen=True)
class Feasibility:
    """Outcome of ``check_motion``.

    Attributes
    ----------
    ok : bool
    violations : tuple of Violation
    max_scale : float
        Largest time scaling s in (0, 1] that makes the trajectory pass (1 if it passes, 0 if no
        slowing down helps, e.g. a pose outside the workspace).
    motor_lengths, band_speed, band_acceleration : ndarray (n, 6)
        m, m/s, m/s² of the motor coordinate.
    motor_speed : ndarray (n, 6), rad/s.  motor_torque : ndarray (n, 6), N·m.  band_force : ndarray (n, 6), N.
    wound_radius : ndarray (n, 6)
        m, the radius each band leaves its drum at (its lever arm on the drum).
    reachability : CheckResult or None
        ``robot.check`` of the samples (None where the caller checked their geometry otherwise).
    """

    ok: bool
    violations: tuple[Violation, ...]
    max_scale: float
    motor_lengths: NDArray[np.float64] = field(repr=False)
    band_speed: NDArray[np.float64] = field(repr=False)
    band_acceleration: NDArray[np.float64] = field(repr=False)
    motor_speed: NDArray[np.float64] = field(repr=False)
    motor_torque: NDArray[np.float64] = field(repr=False)
    band_force: NDArray[np.float64] = field(repr=False)
    wound_radius: NDArray[np.float64] = field(repr=False)
    reachability: CheckResult | None = field(default=None, repr=False)

    def reasons(self) -> list[str]:
        """One sentence per violation."""
        return [str(v) for v in self.violations]


def _derivative(values: NDArray[np.float64], times: NDArray[np.float64]) -> NDArray[np.float64]:
    """d(values)/dt along axis 0 (n, k), as ``np.gradient(values, times, axis=0)``; zeros for n ≤ 2."""
    out = np.zeros_like(values, dtype=np.float64)
    if len(times) > 2:
        steps = np.diff(times)
        _gradient_kernel(np.ascontiguousarray(values, dtype=np.float64), steps, bool(np.all(steps == steps[0])), out)
    return out


@njit(cache=True)
def _gradient_kernel(f, steps, uniform, out):
    """numpy's ``gradient`` along axis 0 with its arithmetic (second-order central differences inside,
    first-order at the ends; its uniform-spacing form when every step equals the first), into out."""
    n = f.shape[0]
    for k in range(1, n - 1):
        if uniform:
            for j in range(f.shape[1]):
                out[k, j] = (f[k + 1, j] - f[k - 1, j]) / (2.0 * steps[0])
        else:
            h1, h2 = steps[k - 1], steps[k]
            a = -h2 / (h1 * (h1 + h2))
            b = (h2 - h1) / (h1 * h2)
            c = h1 / (h2 * (h1 + h2))
            for j in range(f.shape[1]):
                out[k, j] = a * f[k - 1, j] + b * f[k, j] + c * f[k + 1, j]
    for j in range(f.shape[1]):
        out[0, j] = (f[1, j] - f[0, j]) / steps[0]
        out[n - 1, j] = (f[n - 1, j] - f[n - 2, j]) / steps[n - 2]


@njit(cache=True)
def _first_exit(a, b, c, limit):
    """Smallest s > 0 at which |a·s² + b·s + c| reaches ``limit`` (inf if never), given |c| ≤ limit."""
    first = math.inf
    for d in (c - limit, c + limit):       # the two boundaries a·s² + b·s + d = 0
        if a == 0.0:
            if b != 0.0 and -d / b > 0.0:
                first = min(first, -d / b)
            continue
        disc = b * b - 4.0 * a * d
        if disc < 0.0:
            continue
        q = -0.5 * (b + math.copysign(math.sqrt(disc), b))     # the stable form of the two roots
        for root in (q / a, d / q if q != 0.0 else -1.0):
            if root > 0.0:
                first = min(first, root)
    return first


@njit(cache=True)
def _largest_scale(m_dot, m_ddot, static, dynamic, radius, inertia, viscous, coulomb, belt, nominal_radius,
                   band_speed, band_acceleration, motor_speed, motor_torque, force_min, force_max,
                   rates, accelerations, jerks, pose_velocity, pose_acceleration, pose_jerk):
    """The largest s such that every constraint holds for every scale in (0, s] (``check_motion``'s
    laws; arrays (n, 6), limits (6,); pose rows (0, 6) when pose limits are not checked); 0 if one
    fails however slowly the trajectory runs, and at least 1 when nothing binds."""
    largest = math.inf
    for k in range(m_dot.shape[0]):
        for i in range(6):
            v, acc, st, dy = m_dot[k, i], m_ddot[k, i], static[k, i], dynamic[k, i]
            if not (math.isfinite(v) and math.isfinite(acc) and math.isfinite(st) and math.isfinite(dy)):
                return 0.0
            if v != 0.0:
                largest = min(largest, band_speed[i] / abs(v),
                              motor_speed[i] * nominal_radius[i] / (abs(v) * belt[i]))
            if acc != 0.0:
                largest = min(largest, math.sqrt(band_acceleration[i] / abs(acc)))
            # Tension st + s²·dy inside [force_min, force_max].
            if not (force_min[i] <= st <= force_max[i]):
                return 0.0
            if dy > 0.0:
                largest = min(largest, math.sqrt((force_max[i] - st) / dy))
            elif dy < 0.0:
                largest = min(largest, math.sqrt((st - force_min[i]) / -dy))
            # Motor torque a·s² + b·s + c (Drive.torques at the scaled speed, acceleration and tension).
            sign = 1.0 if v < 0.0 else (-1.0 if v > 0.0 else 0.0)     # of the drum speed −ṁ/r_nom
            a = (-inertia[i] * acc / nominal_radius[i] + dy * radius[k, i]) / belt[i]
            b = -viscous[i] * v / nominal_radius[i] / belt[i]
            c = (coulomb[i] * sign + st * radius[k, i]) / belt[i]
            if abs(c) > motor_torque[i]:
                return 0.0
            largest = min(largest, _first_exit(a, b, c, motor_torque[i]))
    for k in range(rates.shape[0]):
        for j in range(6):
            if rates[k, j] != 0.0:
                largest = min(largest, pose_velocity[j] / abs(rates[k, j]))
            if accelerations[k, j] != 0.0:
                largest = min(largest, math.sqrt(pose_acceleration[j] / abs(accelerations[k, j])))
            if jerks[k, j] != 0.0:
                largest = min(largest, (pose_jerk[j] / abs(jerks[k, j])) ** (1.0 / 3.0))
    return largest


def _exceed(what: str, unit: str, items: list[str], values: NDArray, limits: NDArray, times: NDArray,
            lower: NDArray | None = None) -> list[Violation]:
    """Violations of |values| ≤ limits (or lower ≤ values ≤ limits), one per column, first time, worst value."""
    if lower is None:
        magnitude = np.abs(values)
        bad = ~(magnitude <= limits * (1 + _RTOL) + 1e-12)
    else:
        bad = ~((values >= lower - 1e-9) & (values <= limits + 1e-9))
    if not bad.any():
        return []
    if lower is None:
        worst = np.where(np.isfinite(magnitude), magnitude, np.inf)
    else:
        worst = np.where(values > limits, values, np.where(values < lower, values, np.nan))
    out = []
    for j in np.flatnonzero(bad.any(axis=0)):
        k = int(np.argmax(bad[:, j]))
        if lower is None:
            value, limit = float(np.max(worst[:, j])), float(np.broadcast_to(limits, values.shape)[k, j])
        else:
            column = worst[:, j]
            low = np.nanmin(column) if np.any(column < lower[j]) else np.nan
            high = np.nanmax(column) if np.any(column > limits[j]) else np.nan
            value = float(low if np.isfinite(low) else high)
            limit = float(lower[j] if np.isfinite(low) else limits[j])
        out.append(Violation(what, items[j], float(times[k]), value, limit, unit))
    return out


def statically_feasible(robot: Robot, poses: NDArray[np.float64],
                        band_limits: BandLimits | None = None) -> NDArray[np.bool_]:
    """Per pose (n, 6; m, rad): ``robot.check`` passes and the static band tensions lie inside the
    planner's force range (``BandLimits``: [f_min, f_max] narrowed by its margin) — a pose a checked
    move may end at and rest on. Slowing down cannot fix a pose that fails this."""
    poses = np.atleast_2d(np.asarray(poses, dtype=np.float64))
    limits = band_limits or BandLimits.from_robot(robot)
    still = np.zeros_like(poses)
    static, _ = band_tensions(robot, poses, still, still, robot.transmission("full").bands(poses))
    inside = np.all((static >= limits.force_min) & (static <= limits.force_max), axis=1)
    return np.atleast_1d(robot.check(poses).ok) & inside


def check_motion(robot: Robot, times: NDArray[np.float64], poses: NDArray[np.float64], rates: NDArray[np.float64],
                 accelerations: NDArray[np.float64], pose_limits: PoseLimits | None = None,
                 band_limits: BandLimits | None = None, level: str = "full",
                 reachability: bool = True,
                 evaluation: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None
                 ) -> Feasibility:
    """Check a sampled pose trajectory against the pose limits, band-space limits and the workspace.

    Parameters
    ----------
    robot : Robot
    times : ndarray (n,)
        s, increasing (normally every controller cycle).
    poses, rates, accelerations : ndarray (n, 6)
        Pose (m, rad), its rates (m/s, rad/s) and accelerations (m/s², rad/s²).
    pose_limits : PoseLimits, optional
        None: pose limits are not checked.
    band_limits : BandLimits, optional
        Default ``BandLimits.from_robot(robot)``.
    level : str
        Transmission level of the motor lengths, speeds and torques (``robot.transmission(level)``);
        "elastic" checks the motor motion that compensates the band stretch.
    reachability : bool
        False: skip ``robot.check`` at every sample, for a caller that has checked the path's
        geometry otherwise (a straight line in pose space: ``require_reachable_line``); band forces,
        speeds and torques are checked all the same.
    evaluation : tuple, optional
        ``robot.transmission(level).evaluate(poses, along=True)`` when the caller has it already;
        the band model is solved along the samples once, for the workspace check and the band
        space alike (at the full level the two use the same solve).

    Returns
    -------
    Feasibility
    """
    times = np.asarray(times, dtype=np.float64)
    poses, rates, accelerations = (np.asarray(x, dtype=np.float64) for x in (poses, rates, accelerations))
    limits = band_limits or BandLimits.from_robot(robot)
    bands_txt = [f"band {i + 1}" for i in range(6)]
    violations: list[Violation] = []

    verdict = None
    if evaluation is None and level == "full":
        # The band model, the tensions and the workspace check in one pass along the samples.
        m, radius, static, dynamic, verdict = band_space_along(robot, poses, rates, accelerations, reachability)
    else:
        if evaluation is None:   # samples of one trajectory; the lengths and details are all it reads
            evaluation = robot.transmission(level).evaluate(poses, along=True, jacobian=False)
        m, _, aux = evaluation
        radius = aux[..., K.AUX_RADIUS]
        static, dynamic = tensions_along(robot, poses, rates, accelerations,
                                         aux[..., K.AUX_DIRECTION:K.AUX_DIRECTION + 3], aux[..., K.AUX_JOINT:K.AUX_JOINT + 3])
        if reachability:
            # At the full level the check's static tensions are these (the same solve, bit for bit).
            verdict = (check(robot, poses, along=True, evaluation=evaluation, static_forces=static) if level == "full"
                       else check(robot, poses, along=True))
    m_dot = _derivative(m, times)
    m_ddot = _derivative(m_dot, times)
    drive = drive_of(robot)
    motor_speed = m_dot * drive.belt / drive.nominal_radius
    force = static + dynamic
    torque = drive.torques(m_dot, m_ddot, force, radius)

    fixable = True
    if verdict is not None:
        ok_poses = np.atleast_1d(verdict.ok)
        fixable = bool(np.all(ok_poses))
    if not fixable:
        k = int(np.flatnonzero(~ok_poses)[0])
        for name in verdict.violated(k):
            reasons = [r for r in verdict.reasons(k) if r.startswith(name)]
            violations.append(Violation(f"reachability:{name}", "pose", float(times[k]), float(k), math.nan, "",
                                        "; ".join(reasons)))

    axes_txt = [f"axis {c}" for c in POSE_LETTERS]
    if pose_limits is not None:
        vel, acc, jerk_limit = pose_limits.arrays()
        jerk = _derivative(accelerations, times)
        violations += _exceed("pose_velocity", "m/s or rad/s", axes_txt, rates, vel, times)
        violations += _exceed("pose_acceleration", "m/s² or rad/s²", axes_txt, accelerations, acc, times)
        violations += _exceed("pose_jerk", "m/s³ or rad/s³", axes_txt, jerk, jerk_limit * 1.02, times)
    violations += _exceed("band_speed", "m/s", bands_txt, m_dot, limits.band_speed, times)
    violations += _exceed("band_acceleration", "m/s²", bands_txt, m_ddot, limits.band_acceleration, times)
    violations += _exceed("motor_speed", "rad/s", bands_txt, motor_speed, limits.motor_speed, times)
    violations += _exceed("motor_torque", "N·m", bands_txt, torque, limits.motor_torque, times)
    violations += _exceed("band_force", "N", bands_txt, force, limits.force_max, times, lower=limits.force_min)

    if not violations:
        scale = 1.0
    elif not fixable or not np.all(np.isfinite(force)):
        scale = 0.0
    else:
        pose_rows = (np.zeros((0, 6)),) * 3 if pose_limits is None else (rates, accelerations, jerk)
        pose_caps = (np.zeros(6),) * 3 if pose_limits is None else (vel, acc, jerk_limit * 1.02)
        largest = _largest_scale(
            *(np.ascontiguousarray(x, dtype=np.float64) for x in (m_dot, m_ddot, static, dynamic, radius)),
            drive.inertia, drive.viscous, drive.coulomb, drive.belt, drive.nominal_radius,
            limits.band_speed, limits.band_acceleration, limits.motor_speed, limits.motor_torque,
            limits.force_min, limits.force_max,
            *(np.ascontiguousarray(x, dtype=np.float64) for x in pose_rows), *pose_caps)
        # A hair below the root, so that the scale returned passes however the limit is rounded.
        scale = min(largest, 1.0) * (1.0 - 1e-9) if largest >= SCALE_MIN else 0.0
    return Feasibility(not violations, tuple(violations), scale, m, m_dot, m_ddot, motor_speed, torque, force, radius,
                       verdict)
