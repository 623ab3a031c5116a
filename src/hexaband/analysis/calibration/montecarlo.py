"""Monte-Carlo of the calibration: many seeded perturbed robots, each measured and recovered.

Run k perturbs the robot with seed ``seed + 10·k`` (``fit.perturb``), measures it at reachable poses and
calibrates the nominal robot from the measurements; the statistics say how often every parameter lands
inside its noise bound and how far the worst one is. The measurements come from the model (``fit.measure``,
fast) or, with ``on_twin``, from a twin built from the perturbed robot (counts and displacement sensors
after settling, the pose then given the instrument's noise): the twin's bands stretch and its drums have
friction, so the twin-measured runs fit with the elastic model.

The runs are independent and seeded, so an ``Executor`` may spread them with results equal to the
serial run.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import partial
from typing import Any

import numpy as np

from ...errors import InputError
from ...robot.model import Robot
from ...robot.sampling import sample_poses
from ..executor import Executor, run_map
from .fit import Measurements, calibrate, measure, perturb, recovery
from .params import DEFAULT_GROUPS

__all__ = ["MonteCarloSettings", "MonteCarloRun", "MonteCarloResult", "monte_carlo", "monte_carlo_run"]


@dataclass(frozen=True)
class MonteCarloSettings:
    """What every run of the Monte-Carlo does.

    Attributes
    ----------
    n_poses : int
        Measured poses per run.
    sigma_position, sigma_angle : float
        m and rad, measurement noise of each pose coordinate.
    groups : tuple of str
        Parameter groups perturbed and identified.
    size : float
        Perturbation in group scales (see ``fit.perturb``).
    bound_sigmas : float
        A parameter is recovered if |error| ≤ this many standard deviations.
    on_twin : bool
        Measure on a twin of the perturbed robot instead of the model.
    settle : float
        s of rest before a twin reading.
    position_range, angle_range : float
        m and rad, half-widths of the pose box around home.
    """

    n_poses: int = 40
    sigma_position: float = 1e-5
    sigma_angle: float = 2e-5
    groups: tuple[str, ...] = DEFAULT_GROUPS
    size: float = 1.0
    bound_sigmas: float = 4.0
    on_twin: bool = False
    settle: float = 0.5
    position_range: float = 0.06
    angle_range: float = 0.14


@dataclass(frozen=True)
class MonteCarloRun:
    """One run: its seed and how well the calibration recovered the perturbation (lengths in m)."""

    seed: int
    within_bound: bool
    error_ratio_max: float
    worst_parameter: str
    parameter_error_max: float
    residual_rms_after: float
    chi2_per_dof: float
    converged: bool


def _measure_on_twin(true_robot: Robot, poses: np.ndarray, settings: MonteCarloSettings, seed: int) -> Measurements:
    from ..accuracy.map import measure_pose

    readings = [measure_pose(true_robot, settings.settle, ("full", p, 0.0)) for p in poses]
    faulted = [k for k, r in enumerate(readings) if r.faults]
    if faulted:
        raise InputError(f"Monte-Carlo run {seed}: the twin faulted at pose {faulted[0]}: "
                         + "; ".join(readings[faulted[0]].faults))
    rng = np.random.default_rng(seed)
    true = np.stack([r.true for r in readings])
    noise = rng.normal(size=true.shape) * np.array([settings.sigma_position] * 3 + [settings.sigma_angle] * 3)
    return Measurements(np.stack([r.counts for r in readings]), true + noise, settings.sigma_position,
                        settings.sigma_angle)


def monte_carlo_run(robot: Robot, settings: MonteCarloSettings, seed: int) -> MonteCarloRun:
    """Run ``seed``: perturb, measure (model or twin), calibrate, compare with the truth."""
    true_robot, _, truth = perturb(robot, settings.groups, settings.size, seed)
    poses = sample_poses(robot, 4 * settings.n_poses, seed=seed + 1, position_range=settings.position_range,
                         angle_range=settings.angle_range)
    if settings.on_twin:
        from ..accuracy.map import twin_can_rest

        poses = poses[twin_can_rest(true_robot, poses)][:settings.n_poses]
    else:
        poses = poses[np.asarray(true_robot.check(poses).ok)][:settings.n_poses]
    if len(poses) < settings.n_poses:
        raise InputError(f"Monte-Carlo run {seed}: only {len(poses)} of {settings.n_poses} poses reachable")
    elastic = settings.on_twin or "youngs_modulus" in settings.groups
    if settings.on_twin:
        data = _measure_on_twin(true_robot, poses, settings, seed + 2)
    else:
        data = measure(true_robot, poses, settings.sigma_position, settings.sigma_angle, seed + 2, elastic)
    result = calibrate(robot, data, settings.groups, elastic=elastic)
    rec = recovery(result, truth, settings.bound_sigmas)
    return MonteCarloRun(seed, rec["within_bound"], rec["error_ratio_max"], rec["worst_parameter"],
                         rec["parameter_error_max"], result.residual_rms_after, result.chi2_per_dof, result.converged)


@dataclass(frozen=True)
class MonteCarloResult:
    """All runs, in seed order, and what executed them."""

    settings: MonteCarloSettings
    runs: list[MonteCarloRun]
    executor: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (lengths in µm) with every run."""
        ratio = np.array([r.error_ratio_max for r in self.runs])
        return {"runs": len(self.runs), "fraction_within_bound": float(np.mean([r.within_bound for r in self.runs])),
                "error_ratio_max": float(ratio.max()), "error_ratio_median": float(np.median(ratio)),
                "chi2_per_dof_mean": float(np.mean([r.chi2_per_dof for r in self.runs])),
                "on_twin": self.settings.on_twin, "groups": list(self.settings.groups),
                "executor": self.executor,
                "per_run": [{**asdict(r), "parameter_error_max_um": r.parameter_error_max * 1e6,
                             "residual_rms_after_um": r.residual_rms_after * 1e6} for r in self.runs]}


def monte_carlo(robot: Robot, runs: int = 20, seed: int = 0, settings: MonteCarloSettings = MonteCarloSettings(),
                executor: Executor | None = None) -> MonteCarloResult:
    """``runs`` seeded calibrations of perturbed robots (seeds ``seed`` … ``seed + runs − 1``).

    Parameters
    ----------
    robot : Robot
        The nominal robot, calibrated in every run.
    runs : int
    seed : int
    settings : MonteCarloSettings
    executor : Executor, optional
        Where the runs execute; default serially in this process.
    """
    if int(runs) < 1:
        raise InputError(f"runs {runs}: give 1 or more")
    # Seeds step by 10: each run uses seed, seed + 1 and seed + 2 for perturbation, poses and noise.
    seeds = [int(seed) + 10 * k for k in range(int(runs))]
    results = run_map(executor, partial(monte_carlo_run, robot, settings), seeds)
    described = executor.describe() if executor is not None else {"kind": "serial", "workers": 1}
    return MonteCarloResult(settings, results, described)
