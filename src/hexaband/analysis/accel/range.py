"""Safe acceleration range: the largest platform acceleration and jerk per direction, and the fastest
safe (acceleration, jerk, shaper) for a reference move, found by differential evolution.

Two limits, per pose axis (x, y, z translations; a, b, c rotations about the Euler axes):

* **Band forces.** At rest under gravity and an acceleration s·d the tensions are f0 − s·g_d
  (``dynamics.acceleration_gain``); the largest s keeping every band inside
  [f_min + margin, f_max − margin] is min_i over the bands that approach a limit. A move along an axis
  accelerates one way and decelerates the other, so its acceleration limit is the smaller of ±d.
  Over a region (several poses) the smallest value counts.
* **Residual vibration.** After a double-S move of the reference distance and velocity, the platform's
  modes ring; ``vibration.residual_amplitude`` gives the accelerometer amplitude (m/s²). It must
  stay under ``threshold``. The model's frequencies are uncertain (the drive's compliance, the
  servo), so the residual is the worst over frequencies scaled by 1 ± ``frequency_uncertainty``.

The optimiser (scipy ``differential_evolution``, the paper's genetic-algorithm role; seeded, so the
same seed gives the same answer) minimises the reference move's time — its double-S duration plus
the shaper's length — over log acceleration, log jerk and the shaper kind (an integer: none, zv, zvd,
ei), with the acceleration bounded by the force limit and the residual limit as a penalty. Shapers are
designed at the frequency of the mode the move excites most at the accelerometer.

The model is band-only (the drums held): on the twin it predicts the first frequencies within about
1 % and is conservative for unshaped moves, but the twin's servo tracking errors excite the first
mode in a way the model leaves out, so shaped moves ring on the twin more than the model says.
``twin.verified_acceleration_range`` therefore runs each optimum on the twin and re-optimises
with the model held to a tighter limit until the twin confirms it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import differential_evolution

from ...errors import InputError
from ...motion import shaper
from ...robot.arrays import as_batch
from ...robot.model import Robot
from ...robot.rotation import rate_map
from .dynamics import PlatformModes, acceleration_gain, platform_modes
from .profile import scurve
from .vibration import mode_gains, residual_amplitude

__all__ = ["AXES", "SHAPER_CHOICES", "AccelSettings", "AxisRange", "AccelRangeResult", "AccelProblem",
           "axis_directions", "force_limited_acceleration", "move_residual", "safe_acceleration_range",
           "problem_result"]

AXES = ("x", "y", "z", "a", "b", "c")
SHAPER_CHOICES = ("none", "zv", "zvd", "ei")
_SCALINGS = 5   # frequencies sampled across the uncertainty band


@dataclass(frozen=True)
class AccelSettings:
    """The reference move and the limits of the search (SI; rotations in rad).

    Attributes
    ----------
    distance, velocity : float
        m and m/s: the reference translation move.
    rotation_distance, rotation_velocity : float
        rad and rad/s: the reference rotation move.
    threshold : float
        m/s²: largest residual accelerometer amplitude allowed after the move.
    force_margin : float
        N kept from each band's force limits.
    frequency_uncertainty : float
        Relative uncertainty of the modal frequencies (the residual is the worst over it).
    damping : float or None
        Modal damping ratio for every mode; None: from the bands' axial damping (light, conservative).
    shapers : tuple of str
        Shaper kinds the optimiser may choose, from SHAPER_CHOICES.
    jerk_span : float
        The jerk searched spans [a, jerk_span·a] per s (jerk ramps from 1 s down to 1/jerk_span s).
    acceleration_floor : float
        Smallest acceleration searched, as a fraction of the force limit.
    """

    distance: float = 0.03
    velocity: float = 0.3
    rotation_distance: float = 0.1
    rotation_velocity: float = 1.0
    threshold: float = 0.1
    force_margin: float = 1.0
    frequency_uncertainty: float = 0.05
    damping: float | None = None
    shapers: tuple[str, ...] = SHAPER_CHOICES
    jerk_span: float = 1000.0
    acceleration_floor: float = 0.01

    def __post_init__(self) -> None:
        positive = {k: getattr(self, k) for k in ("distance", "velocity", "rotation_distance", "rotation_velocity",
                                                   "threshold", "jerk_span", "acceleration_floor")}
        bad = {k: v for k, v in positive.items() if not (np.isfinite(v) and v > 0)}
        if bad:
            raise InputError(f"accel-range settings {bad} must be finite and > 0")
        if not (0 <= self.frequency_uncertainty < 0.5) or self.force_margin < 0:
            raise InputError(f"frequency_uncertainty {self.frequency_uncertainty} must be in [0, 0.5) and "
                             f"force_margin {self.force_margin} N ≥ 0")
        if self.damping is not None and not (0 <= self.damping < 1):
            raise InputError(f"damping {self.damping}: give a ratio in [0, 1) or None")
        if not self.shapers or any(s not in SHAPER_CHOICES for s in self.shapers):
            raise InputError(f"shapers {list(self.shapers)}: choose from {', '.join(SHAPER_CHOICES)}")

    def move(self, axis: str) -> tuple[float, float]:
        """(distance, velocity) of the reference move along an axis (m or rad)."""
        return (self.distance, self.velocity) if axis in "xyz" else (self.rotation_distance, self.rotation_velocity)


@dataclass(frozen=True)
class AxisRange:
    """Result for one pose axis; accelerations in m/s² (x, y, z) or rad/s² (a, b, c), jerks per s³.

    Attributes
    ----------
    axis : str
    force_limit_positive, force_limit_negative : float
        Largest acceleration along +axis and −axis keeping the band forces inside their limits.
    acceleration, jerk : float
        The optimum for the reference move (acceleration ≤ both force limits).
    shaper : str
        "none", "zv", "zvd" or "ei".
    shaper_frequency_hz, shaper_damping : float
        Design frequency and damping ratio of the shaper (the mode the move excites most); NaN for none.
    move_time_s : float
        The reference move's duration including the shaper.
    residual : float
        m/s², predicted worst residual amplitude over the poses and the frequency band.
    feasible : bool
        False if no searched combination met the residual threshold.
    evaluations : int
        Model evaluations by the optimiser.
    model_threshold : float
        m/s², the residual limit the model was held to (below ``threshold`` after a twin correction).
    twin_residual, twin_force_min, twin_force_max : float
        Measured on the twin by ``twin.verified_acceleration_range`` (m/s², N); NaN if not run.
    twin_rounds : int
        Optimisations run until the twin confirmed the result (0: not verified).
    """

    axis: str
    force_limit_positive: float
    force_limit_negative: float
    acceleration: float
    jerk: float
    shaper: str
    shaper_frequency_hz: float
    shaper_damping: float
    move_time_s: float
    residual: float
    feasible: bool
    evaluations: int
    model_threshold: float
    twin_residual: float = float("nan")
    twin_force_min: float = float("nan")
    twin_force_max: float = float("nan")
    twin_rounds: int = 0


@dataclass(frozen=True)
class AccelRangeResult:
    """Safe acceleration range over a set of poses.

    Attributes
    ----------
    poses : ndarray (n, 6)
        m and rad.
    axes : list of AxisRange
    frequencies_hz : ndarray (6,)
        Modal frequencies at the first pose (band stiffness), ascending.
    damping : ndarray (6,)
        Damping ratios used.
    settings : AccelSettings
    seed : int
    """

    poses: NDArray[np.float64]
    axes: list[AxisRange]
    frequencies_hz: NDArray[np.float64]
    damping: NDArray[np.float64]
    settings: AccelSettings
    seed: int = 0
    modes: list[PlatformModes] = field(default_factory=list, repr=False)

    def axis(self, name: str) -> AxisRange:
        """The result for one axis by name."""
        for row in self.axes:
            if row.axis == name:
                return row
        raise InputError(f"axis {name!r} not in this result; it has {[r.axis for r in self.axes]}")

    def as_dict(self) -> dict:
        """JSON-ready summary (units in the key names where they differ by axis: see ``unit``)."""
        rows = []
        for row in self.axes:
            d = asdict(row)
            d["unit"] = "m" if row.axis in "xyz" else "rad"
            rows.append(d)
        return {"poses": self.poses.tolist(), "frequencies_hz": self.frequencies_hz.tolist(),
                "damping": self.damping.tolist(), "seed": self.seed, "settings": asdict(self.settings), "axes": rows}


def axis_directions(poses: ArrayLike) -> NDArray[np.float64]:
    """Unit twist directions (..., 6 axes, 6) of moving each pose coordinate x, y, z, a, b, c alone."""
    poses = as_batch(poses, "poses", unit="m and rad")
    d = np.zeros(poses.shape[:-1] + (6, 6))
    d[..., :3, :3] = np.eye(3)
    d[..., 3:, 3:] = np.swapaxes(rate_map(poses[..., 3:]), -1, -2)   # row k: ω per unit rate of angle k
    return d


def force_limited_acceleration(robot: Robot, poses: ArrayLike, directions: ArrayLike,
                               margin: float = 0.0) -> NDArray[np.float64]:
    """Largest acceleration along each direction with every band tension in [f_min + margin, f_max − margin].

    Parameters
    ----------
    poses : array-like (..., 6)
    directions : array-like (k, 6)
        Twist-acceleration directions (unit; for rotations, rad/s² per unit).
    margin : float
        N kept from both limits.

    Returns
    -------
    ndarray (..., k)
        m/s² (or rad/s²); 0 where a band is already outside the limits at rest, inf if no band limits it.
    """
    f0, g = acceleration_gain(robot, poses, directions)        # (..., 6), (..., k, 6)
    lo = robot.force_limits[:, 0] + margin
    hi = robot.force_limits[:, 1] - margin
    f0 = f0[..., None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        to_low = np.where(g > 0, (f0 - lo) / g, np.inf)
        to_high = np.where(g < 0, (hi - f0) / -g, np.inf)
    return np.maximum(np.minimum(to_low, to_high).min(axis=-1), 0.0)


def _with_damping(modes: PlatformModes, damping: float | None) -> PlatformModes:
    return modes if damping is None else replace(modes, damping=np.full(6, float(damping)))


def _shaper_impulses(kind: str, freq_hz: float, damping: float):
    return None if kind == "none" else shaper(kind, freq_hz, damping)


def move_residual(robot: Robot, pose: NDArray[np.float64], modes: PlatformModes, direction: NDArray[np.float64],
                  distance: float, velocity: float, acceleration: ArrayLike, jerk: ArrayLike,
                  shaper_kind: str = "none", design: tuple[float, float] | None = None,
                  frequency_uncertainty: float = 0.0) -> NDArray[np.float64]:
    """Worst residual amplitude (m/s²) over the modal frequencies scaled across 1 ± uncertainty.

    ``design`` = (frequency Hz, damping) of the shaper, designed on the nominal model; required
    unless ``shaper_kind`` is "none".
    """
    if shaper_kind != "none" and design is None:
        raise InputError(f"move_residual: shaper {shaper_kind!r} needs its design (frequency Hz, damping)")
    impulses = None if design is None else _shaper_impulses(shaper_kind, *design)
    scales = np.linspace(1 - frequency_uncertainty, 1 + frequency_uncertainty, _SCALINGS) \
        if frequency_uncertainty > 0 else np.ones(1)
    worst = None
    for s in scales:
        scaled = replace(modes, frequencies_hz=modes.frequencies_hz * s)
        value = residual_amplitude(robot, pose, scaled, direction, distance, velocity, acceleration, jerk, impulses)
        worst = value if worst is None else np.maximum(worst, value)
    return worst


def _dominant_mode(robot: Robot, pose: NDArray, modes: PlatformModes, direction: NDArray) -> int:
    return int(np.argmax(mode_gains(robot, pose, modes, direction)[0]))


@dataclass
class AccelProblem:
    """The prepared problem over a pose or region: modes, axis directions and force limits per pose.

    Build with ``AccelProblem.build``; ``optimise(axis)`` runs the search for one axis.
    """

    robot: Robot
    poses: NDArray[np.float64]
    settings: AccelSettings
    modes: list[PlatformModes]
    directions: NDArray[np.float64]          # (n, 6 axes, 6)
    force_limits: NDArray[np.float64]        # (12,): +x..+c then −x..−c, smallest over the poses
    seed: int = 0
    maxiter: int = 40
    popsize: int = 10
    progress: Callable[[str, int], None] | None = None

    @classmethod
    def build(cls, robot: Robot, poses: ArrayLike | None = None, settings: AccelSettings = AccelSettings(),
              seed: int = 0, maxiter: int = 40, popsize: int = 10,
              progress: Callable[[str, int], None] | None = None) -> "AccelProblem":
        """Check the poses, compute their modes and force limits (see ``safe_acceleration_range``)."""
        poses = np.atleast_2d(as_batch(robot.home_pose if poses is None else poses, "poses", unit="m and rad"))
        if poses.ndim != 2:
            raise InputError(f"poses: shape {poses.shape}; give one pose (6,) or a region (n, 6)")
        verdict = robot.check(poses)
        ok = np.atleast_1d(verdict.ok)
        if not np.all(ok):
            k = int(np.flatnonzero(~ok)[0])
            raise InputError(f"pose {k} {poses[k].tolist()} is not reachable: " + "; ".join(verdict.reasons(k)))
        modes = [_with_damping(platform_modes(robot, p), settings.damping) for p in poses]
        directions = axis_directions(poses)
        signed = np.concatenate([directions, -directions], axis=-2)
        limits = np.stack([force_limited_acceleration(robot, p, d, settings.force_margin)
                           for p, d in zip(poses, signed)]).min(axis=0)
        return cls(robot, poses, settings, modes, directions, limits, seed, maxiter, popsize, progress)

    def optimise(self, axis: str, threshold: float | None = None, acceleration_cap: float = np.inf) -> AxisRange:
        """The fastest safe (acceleration, jerk, shaper) of the reference move along one axis.

        Parameters
        ----------
        axis : str
            One of AXES.
        threshold : float, optional
            m/s², residual limit the model is held to (default ``settings.threshold``; a verification
            on the twin tightens it when the model proves optimistic).
        acceleration_cap : float
            Upper bound on the acceleration below the force limit (m/s² or rad/s²).
        """
        if axis not in AXES:
            raise InputError(f"axis {axis!r}: choose from {', '.join(AXES)}")
        k = AXES.index(axis)
        limits = (float(self.force_limits[k]), float(self.force_limits[k + 6]))
        a_max = min(limits[0], limits[1], float(acceleration_cap))
        return _optimise_axis(self, axis, a_max, limits,
                              self.settings.threshold if threshold is None else float(threshold))


def safe_acceleration_range(robot: Robot, poses: ArrayLike | None = None, axes: tuple[str, ...] = AXES,
                            settings: AccelSettings = AccelSettings(), seed: int = 0, maxiter: int = 40,
                            popsize: int = 10,
                            progress: Callable[[str, int], None] | None = None) -> AccelRangeResult:
    """Force-limited accelerations and the optimal (acceleration, jerk, shaper) per axis, on the model.

    Parameters
    ----------
    robot : Robot
    poses : array-like (6,) or (n, 6), optional
        The pose or region (m, rad); default the home pose. Every pose must be reachable.
    axes : tuple of str
        Pose axes to analyse, from AXES.
    settings : AccelSettings
    seed : int
        Seed of differential evolution: the same seed gives the same result.
    maxiter, popsize : int
        Differential evolution's generations and population factor.
    progress : callable (axis, generation), optional
        Called after every generation, for a progress display.

    Returns
    -------
    AccelRangeResult
        See ``hexaband.analysis.accel.twin.verified_acceleration_range`` for the result checked and
        corrected on the digital twin.
    """
    if not axes or any(a not in AXES for a in axes):
        raise InputError(f"axes {list(axes)}: choose from {', '.join(AXES)}")
    problem = AccelProblem.build(robot, poses, settings, seed, maxiter, popsize, progress)
    return problem_result(problem, [problem.optimise(axis) for axis in axes])


def problem_result(problem: AccelProblem, rows: list[AxisRange]) -> AccelRangeResult:
    """Collect per-axis rows into a result."""
    return AccelRangeResult(problem.poses, rows, problem.modes[0].frequencies_hz, problem.modes[0].damping,
                            problem.settings, problem.seed, problem.modes)


def _optimise_axis(problem: AccelProblem, axis: str, a_max: float, force_limits: tuple[float, float],
                   threshold: float) -> AxisRange:
    robot, poses, modes, settings = problem.robot, problem.poses, problem.modes, problem.settings
    directions = problem.directions[:, AXES.index(axis)]
    distance, velocity = settings.move(axis)
    kinds = [k for k in SHAPER_CHOICES if k in settings.shapers]
    if not np.isfinite(a_max) or a_max <= 0:
        return AxisRange(axis, *force_limits, 0.0, 0.0, "none", float("nan"), float("nan"), float("inf"),
                         float("nan"), False, 0, threshold)
    # One shaper design for the region: the median frequency and damping of the most excited mode.
    dominant = [_dominant_mode(robot, p, m, d) for p, m, d in zip(poses, modes, directions)]
    design_f = float(np.median([m.frequencies_hz[i] for m, i in zip(modes, dominant)]))
    design_z = float(np.median([m.damping[i] for m, i in zip(modes, dominant)]))
    lengths = {kind: 0.0 if kind == "none" else float(shaper(kind, design_f, design_z)[1][-1]) for kind in kinds}
    evaluations = [0]

    def residuals(acc, jerk, kind):
        return np.max([move_residual(robot, p, m, d, distance, velocity, acc, jerk, kind, (design_f, design_z),
                                     settings.frequency_uncertainty)
                       for p, m, d in zip(poses, modes, directions)], axis=0)

    def cost(x: NDArray[np.float64]) -> NDArray[np.float64]:
        acc = 10.0 ** x[0]
        jerk = acc * 10.0 ** x[1]
        index = np.clip(np.rint(x[2]).astype(int), 0, len(kinds) - 1)
        time = scurve(distance, velocity, acc, jerk).duration
        out = np.empty(acc.shape)
        evaluations[0] += acc.size
        for i, kind in enumerate(kinds):
            sel = index == i
            if sel.any():
                excess = np.maximum(residuals(acc[sel], jerk[sel], kind) / threshold - 1.0, 0.0)
                out[sel] = time[sel] + lengths[kind] + np.where(excess > 0, 10.0 + 10.0 * excess, 0.0)
        return out

    generation = [0]

    def callback(*_args, **_kw) -> None:
        generation[0] += 1
        if problem.progress is not None:
            problem.progress(axis, generation[0])

    bounds = [(np.log10(a_max * settings.acceleration_floor), np.log10(a_max)),
              (0.0, np.log10(settings.jerk_span)), (-0.49, len(kinds) - 0.51)]
    fit = differential_evolution(cost, bounds, seed=problem.seed, maxiter=problem.maxiter, popsize=problem.popsize,
                                 tol=1e-9, polish=False, vectorized=True, updating="deferred", callback=callback,
                                 init="sobol")
    acc = float(10.0 ** fit.x[0])
    jerk = float(acc * 10.0 ** fit.x[1])
    kind = kinds[int(np.clip(np.rint(fit.x[2]), 0, len(kinds) - 1))]
    residual = float(residuals(np.array([acc]), np.array([jerk]), kind)[0])
    time = float(scurve(distance, velocity, acc, jerk).duration) + lengths[kind]
    shaped = kind != "none"
    return AxisRange(axis, force_limits[0], force_limits[1], acc, jerk, kind,
                     design_f if shaped else float("nan"), design_z if shaped else float("nan"), time, residual,
                     residual <= threshold, evaluations[0], threshold)
