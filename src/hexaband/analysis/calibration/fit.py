"""Kinematic calibration: band geometry and transmission from measured (encoder counts, pose) pairs.

Model
-----
For each measured pair the full band model predicts the motor length of every band at the measured
pose; the counts give the measured one through the controller's fixed count scale:

    r_k = direction·counts_k·metres_per_count − (m(pose_k; θ) − zero_offset)        (m, per band)

``θ`` are the parameters of a ``ParameterSet`` (joint points, zero offsets, core radii, thickness;
all lengths in m). Both the pose and the counts are noisy: the pose with σ_position (m) and
σ_angle (rad) per coordinate, the counts by quantisation (one count, uniform: σ = q/√12). The residuals
of pose k are whitened by the Cholesky factor of their covariance
C_k = J_k·diag(σ_position², σ_angle²)·J_kᵀ + σ_q²·I (J_k the pose-rate Jacobian of the motor lengths),
so the least-squares estimate is the maximum-likelihood one to first order, and its covariance is
(J_θᵀ·J_θ)⁻¹ with J_θ the whitened Jacobian in the parameters (central finite differences).

Datum and what cannot be identified
-----------------------------------
* The frame: poses are measured in the base frame and of the platform frame, so the measurement fixes
  both frames; the base and platform joints are identified in them. (Measuring in an instrument's own
  frame would add its 6-DOF registration, exactly degenerate with a rigid motion of all base joints:
  register the instrument first.)
* ``total_length``: shifting a band's drum angle origin by c changes its core radius by −t·c/2π and its
  total length by a constant while leaving every motor length unchanged, so total length and core radius
  trade exactly. The total lengths are the datum (kept as in the file); offer the ``total_length`` group
  to see the report find the degeneracy.
* Hinge axes, swivel references, drum centres and the nominal radius (the count scale, a controller
  setting) are kept as in the file.
* Data at one orientation cannot separate b_i from R·p_i (only their difference enters): use poses
  with rotations. The report finds any such combination: the right singular vectors of the
  column-scaled Jacobian whose singular values fall below ``rank_tolerance``·σ_max.

Band stiffness
--------------
The full model treats the bands as inextensible; a real band stretches by G = f·l_f/(E·A) under its
static tension, so the drum holds less band than the inextensible model says: the ``elastic``
transmission level (tensions from the one statics solver, ``hexaband.robot.statics``). With
``elastic`` (the default when the ``youngs_modulus`` group is identified) the calibration predicts the
motor lengths with that level, and each band's effective Young's modulus (its stiffness E·A/l_f) is a
parameter. Only the *change* of f·l_f/E from pose to pose
identifies it: a constant part trades exactly with the band's zero offset. Poses whose tensions barely
vary (e.g. translations at one height) leave E unidentifiable, and the report names the combination
{youngs_modulus, zero_offset}; tilt the platform and move it across the workspace to excite it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import qr
from scipy.optimize import least_squares

from ...errors import ConfigError, InputError
from ...robot.model import Robot
from ...robot.rotation import rate_map
from ...robot.sampling import sample_poses
from .params import DEFAULT_GROUPS, POSITIVE, ParameterSet, pinned_dict

__all__ = ["Measurements", "Identifiability", "CalibrationResult", "SyntheticCase", "calibrate", "cross_validate",
           "level_transmission", "measure", "perturb", "recovery", "synthetic_case", "FIT_LEVELS"]

FD_STEP = 1e-3          # central-difference step in units of each parameter's scale (GROUP_SCALES)
RANK_TOLERANCE = 1e-6   # singular values below this fraction of the largest count as zero


@dataclass(frozen=True)
class Measurements:
    """Measured pairs and the noise of the pose measurement.

    Attributes
    ----------
    counts : ndarray of int, shape (n, 6)
        Encoder counts per band.
    poses : ndarray, shape (n, 6)
        Measured poses, m and rad.
    sigma_position : float
        m, standard deviation of each measured position coordinate.
    sigma_angle : float
        rad, standard deviation of each measured angle.
    temperatures : ndarray (n,), optional
        °C, the temperature channel at each pose (used by the ``thermal`` level); None: the robot
        file's reference temperature.
    """

    counts: NDArray[np.int64]
    poses: NDArray[np.float64]
    sigma_position: float
    sigma_angle: float
    temperatures: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        c, p = np.asarray(self.counts), np.asarray(self.poses)
        if c.ndim != 2 or c.shape[1] != 6 or p.shape != c.shape:
            raise InputError(f"measurements: counts {c.shape} and poses {p.shape} must both be (n, 6)")
        if not (np.isfinite(self.sigma_position) and self.sigma_position >= 0
                and np.isfinite(self.sigma_angle) and self.sigma_angle >= 0):
            raise InputError(f"sigma_position {self.sigma_position} m and sigma_angle {self.sigma_angle} rad "
                             "must be finite and ≥ 0")
        if self.temperatures is not None:
            t = np.asarray(self.temperatures)
            if t.shape != (len(c),) or not np.all(np.isfinite(t)):
                raise InputError(f"measurements: temperatures {t.shape} must be {len(c)} finite values (°C)")

    def subset(self, rows: NDArray[np.int64]) -> "Measurements":
        """The measurements of the given rows."""
        return Measurements(self.counts[rows], self.poses[rows], self.sigma_position, self.sigma_angle,
                            None if self.temperatures is None else np.asarray(self.temperatures)[rows])


@dataclass(frozen=True)
class Identifiability:
    """Rank and conditioning of the column-scaled, whitened parameter Jacobian.

    Attributes
    ----------
    rank : int
        Numerical rank (singular values ≥ tolerance·σ_max).
    n_parameters : int
    singular_values : ndarray
        Of the Jacobian with unit-norm columns, descending (dimensionless).
    condition_number : float
        σ_max/σ_min of the scaled Jacobian (inf when rank-deficient to machine precision).
    tolerance : float
        Relative threshold used for the rank.
    unidentifiable : list of dict
        One per null direction: ``singular_value`` and ``combination`` {parameter name: weight in m,
        the largest 1}: the parameters that trade against each other (those with ≥ 0.1 of the largest
        weight in the column-scaled direction; the basis of the null space is made as local as possible).
    identifiable : ndarray of bool
        Per parameter: False if it takes part in a null direction.
    """

    rank: int
    n_parameters: int
    singular_values: NDArray[np.float64]
    condition_number: float
    tolerance: float
    unidentifiable: list[dict[str, Any]]
    identifiable: NDArray[np.bool_]


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of ``calibrate``; parameter values in their SI unit (m; Pa for ``youngs_modulus``).

    Attributes
    ----------
    names : list of str
        Parameter names (field paths).
    nominal, estimate : ndarray (p,)
        Values before and after the fit.
    std : ndarray (p,)
        One standard deviation from the covariance (J_θᵀ·J_θ)⁻¹; inf for unidentifiable parameters.
    identifiability : Identifiability
    residual_rms_before, residual_rms_after, residual_max_after : float
        m, motor-length residuals over all bands and poses.
    chi2_per_dof : float
        Whitened sum of squares over (6n − rank); ≈ 1 when the noise model is right.
    pose_error_before, pose_error_after : dict
        ``position_rms_m``, ``position_max_m``, ``orientation_max_rad``: forward kinematics from the
        counts against the measured poses, with the nominal and the calibrated robot.
    residuals_before, residuals_after : ndarray (n, 6)
        m, motor-length residuals per pose and band.
    raw : dict
        The calibrated robot file's contents (write with ``files.write_robot_file``).
    robot : Robot
        The calibrated robot.
    converged : bool
    evaluations : int
    elastic : bool
        Whether the model carried the bands' static stretch.
    level : str
        The compensation level the fit used (and the corrected file is for).
    message : str
        The solver's reason for stopping.
    warnings : list of str
        Parameters that ended at a bound of their physical range, and the like.
    """

    names: list[str]
    nominal: NDArray[np.float64]
    estimate: NDArray[np.float64]
    std: NDArray[np.float64]
    identifiability: Identifiability
    residual_rms_before: float
    residual_rms_after: float
    residual_max_after: float
    chi2_per_dof: float
    pose_error_before: dict[str, float]
    pose_error_after: dict[str, float]
    residuals_before: NDArray[np.float64] = field(repr=False)
    residuals_after: NDArray[np.float64] = field(repr=False)
    raw: dict[str, Any] = field(repr=False)
    robot: Robot = field(repr=False)
    converged: bool = True
    evaluations: int = 0
    elastic: bool = False
    level: str = "full"
    message: str = ""
    warnings: list[str] = field(default_factory=list)

    def bound(self, sigmas: float = 4.0) -> NDArray[np.float64]:
        """Per-parameter bound set by the noise: ``sigmas``·std (m)."""
        return sigmas * self.std


# The levels a calibration fits with, and the transmission model of each (thermal: elastic on the
# robot expanded to each pose's temperature).
FIT_LEVELS = ("full", "elastic", "thermal")
# A band's Young's modulus is kept within this fraction of its file's value: the spread of one
# material (spring steel 190–210 GPa) with room, far from the thousands of GPa noise alone would fit.
MODULUS_RANGE = 0.2
# A modulus whose σ from the fit exceeds this fraction of its value counts as not excited by the poses.
MODULUS_EXCITATION = 0.05


def _level(elastic: bool) -> str:
    """The transmission level that explains the counts: bands stretching (``elastic``) or not (``full``)."""
    return "elastic" if elastic else "full"


def level_transmission(robot: Robot, level: str):
    """The robot's transmission for a compensation level (``thermal``: its elastic one)."""
    return robot.transmission("elastic" if level == "thermal" else level)


def _motor_residuals(robot: Robot, data: Measurements, elastic: bool | str = False) -> NDArray[np.float64]:
    """direction·counts·metres_per_count − (m(pose) − zero_offset), m, shape (n, 6); ``elastic`` a bool
    or a level name (``thermal``: each pose at its temperature)."""
    level = elastic if isinstance(elastic, str) else _level(elastic)
    tx = level_transmission(robot, level)
    measured = robot.direction * data.counts * tx.metres_per_count
    if level != "thermal" or data.temperatures is None:
        return measured - (tx.motor_lengths(data.poses) - robot.zero_offset)
    model = np.empty_like(measured)
    temperatures = np.asarray(data.temperatures)
    for t in np.unique(temperatures):
        rows = temperatures == t
        model[rows] = level_transmission(robot.at_temperature(float(t)), level).motor_lengths(data.poses[rows])
    return measured - (model - robot.zero_offset)


def _whitening(robot: Robot, data: Measurements) -> NDArray[np.float64]:
    """W_k (n, 6, 6) with W_k·C_k·W_kᵀ = I, C_k the covariance of pose k's motor-length residuals."""
    tx = robot.transmission("full")
    J = tx.jacobian(data.poses)                                    # twist form (n, 6, 6)
    Je = J.copy()
    Je[..., 3:] = J[..., 3:] @ rate_map(data.poses[:, 3:])          # per pose coordinate
    q = tx.metres_per_count
    C = (data.sigma_position ** 2 * Je[..., :3] @ np.swapaxes(Je[..., :3], -1, -2)
         + data.sigma_angle ** 2 * Je[..., 3:] @ np.swapaxes(Je[..., 3:], -1, -2)
         + np.diag(q ** 2 / 12.0))
    L = np.linalg.cholesky(C)
    return np.linalg.inv(L)


def _pose_errors(robot: Robot, data: Measurements, elastic: bool | str = False) -> dict[str, float]:
    level = elastic if isinstance(elastic, str) else _level(elastic)
    result = level_transmission(robot, level).pose_from_counts(data.counts, guess=data.poses)
    ok = np.asarray(result.converged)
    d = result.pose[ok] - data.poses[ok]
    position = np.linalg.norm(d[:, :3], axis=1)
    return {"position_rms_m": float(np.sqrt(np.mean(position ** 2))) if ok.any() else float("nan"),
            "position_max_m": float(position.max()) if ok.any() else float("nan"),
            "orientation_max_rad": float(np.abs(d[:, 3:]).max()) if ok.any() else float("nan"),
            "unsolved": int((~ok).sum())}


def _sparse_basis(null: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows spanning the same null space, each as local as possible (reduced row echelon on pivots)."""
    if len(null) == 0:
        return null
    _, _, piv = qr(null, pivoting=True)
    return np.linalg.solve(null[:, piv[:len(null)]], null)


def _identifiability(J: NDArray[np.float64], names: list[str], tolerance: float) -> tuple[Identifiability,
                                                                                          NDArray[np.float64]]:
    """Identifiability report and per-parameter std (m) from the whitened Jacobian J (rows, p) in m⁻¹."""
    norms = np.linalg.norm(J, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    _, s, Vt = np.linalg.svd(J / norms, full_matrices=False)
    keep = s >= tolerance * s[0]
    rank = int(keep.sum())
    null = _sparse_basis(Vt[~keep])
    involved = np.zeros(len(names), dtype=bool)
    combos = []
    for sv, v in zip(s[~keep], null):
        members = np.flatnonzero(np.abs(v) >= 0.1 * np.abs(v).max())
        involved[members] = True
        w = v / norms                                   # the same direction in m
        w = w / np.abs(w[members]).max()
        combos.append({"singular_value": float(sv),
                       "combination": {names[j]: float(w[j]) for j in members[np.argsort(-np.abs(v[members]))]}})
    # Covariance over the identifiable subspace: D⁻¹·V·diag(1/s²)·Vᵀ·D⁻¹.
    V = Vt[keep].T / norms[:, None]
    std = np.sqrt(np.sum((V / s[keep]) ** 2, axis=1))
    std[involved] = np.inf
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    return Identifiability(rank, len(names), s, cond, tolerance, combos, ~involved), std


def calibrate(robot: Robot, data: Measurements, groups: tuple[str, ...] = DEFAULT_GROUPS,
              rank_tolerance: float = RANK_TOLERANCE, max_evaluations: int = 200,
              elastic: bool | None = None, level: str | None = None) -> CalibrationResult:
    """Identify band parameters from measured (counts, pose) pairs by weighted least squares.

    Parameters
    ----------
    robot : Robot
        The nominal robot (its file's values are the starting point and the fixed datum).
    data : Measurements
    groups : tuple of str
        Parameter groups to identify (see ``params.GROUPS``).
    rank_tolerance : float
        Relative singular-value threshold for the identifiability report.
    max_evaluations : int
        Residual evaluations allowed to the trust-region solver (each Jacobian costs 2p more).
    elastic : bool, optional
        Explain the counts with the bands' static stretch (see "Band stiffness" above); default: when
        the ``youngs_modulus`` group is identified.
    level : str, optional
        The compensation level the corrected file will run at, whose band model the fit uses so that no
        effect is counted twice: ``full``, ``elastic`` or ``thermal`` (elastic at each pose's
        temperature); overrides ``elastic``.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        For fewer measured poses than needed (6n must be at least the number of parameters).
    """
    params = ParameterSet(tuple(groups))
    if level is None:
        elastic = "youngs_modulus" in params.groups if elastic is None else bool(elastic)
        level = _level(elastic)
    if level not in FIT_LEVELS:
        raise InputError(f"calibration level {level!r}; allowed: {', '.join(FIT_LEVELS)}")
    elastic = level != "full"
    if 6 * len(data.counts) < len(params):
        raise InputError(f"measurements: {len(data.counts)} poses give {6 * len(data.counts)} equations for "
                         f"{len(params)} parameters; measure at least {-(-len(params) // 6)} poses")
    raw = pinned_dict(robot)
    x0 = params.vector(raw)
    scale = params.scales
    W = _whitening(robot, data)

    def residual(z: NDArray[np.float64]) -> NDArray[np.float64]:
        try:
            candidate = params.robot(raw, x0 + z * scale)
        except ConfigError:
            return np.full(6 * len(data.counts), 1e6)
        return np.einsum("nij,nj->ni", W, _motor_residuals(candidate, data, level)).ravel()

    def jacobian(z: NDArray[np.float64]) -> NDArray[np.float64]:
        cols = []
        for j in range(len(z)):
            step = np.zeros_like(z)
            step[j] = FD_STEP
            cols.append((residual(z + step) - residual(z - step)) / (2 * FD_STEP))
        return np.stack(cols, axis=1)

    # Radii, thicknesses, lengths and moduli stay positive; everything else is free.
    lower, upper = np.full(len(params), -np.inf), np.full(len(params), np.inf)
    positive = np.array([g in POSITIVE for g, _, _ in params.entries])
    lower[positive] = (0.2 * x0[positive] - x0[positive]) / scale[positive]
    # The modulus stays in its material's range (MODULUS_RANGE): with little excitation noise alone
    # would move it without limit.
    modulus = np.array([g == "youngs_modulus" for g, _, _ in params.entries])
    lower[modulus] = -MODULUS_RANGE * x0[modulus] / scale[modulus]
    upper[modulus] = MODULUS_RANGE * x0[modulus] / scale[modulus]
    fit = least_squares(residual, np.zeros(len(params)), jac=jacobian, bounds=(lower, upper), method="trf",
                        x_scale=1.0, xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=max_evaluations)
    estimate = x0 + fit.x * scale
    notes = [f"{params.names[j]} ended at the bound of its physical range ({estimate[j]:.6g}); the poses do "
             "not determine it" for j in np.flatnonzero(np.isfinite(upper) & (
                 np.isclose(fit.x, lower) | np.isclose(fit.x, upper)))]
    if fit.status <= 0:
        notes.append(f"the solver stopped before converging after {fit.nfev} evaluations: {fit.message}")
    J = jacobian(fit.x) / scale                     # whitened residual per m of each parameter
    report, std = _identifiability(J, params.names, rank_tolerance)
    # The modulus is identified only where the poses excite it: otherwise the fit is made again with
    # each band's modulus kept as in the file, and the report says so.
    weak = [params.names[j] for j in np.flatnonzero(modulus) if not std[j] <= MODULUS_EXCITATION * x0[j]]
    if weak:
        kept = tuple(g for g in params.groups if g != "youngs_modulus")
        again = calibrate(robot, data, kept, rank_tolerance, max_evaluations, level=level)
        note = (f"youngs_modulus kept as in the file: the poses do not excite {', '.join(weak)} (σ above "
                f"{MODULUS_EXCITATION:.0%} of the value); tilt the platform and span the workspace to identify it")
        return replace(again, warnings=[note] + again.warnings)
    calibrated_raw = params.apply(raw, estimate)
    calibrated = params.robot(raw, estimate, robot.source)
    before = _motor_residuals(robot, data, level)
    after = _motor_residuals(calibrated, data, level)
    dof = max(6 * len(data.counts) - report.rank, 1)
    return CalibrationResult(
        names=params.names, nominal=x0, estimate=estimate, std=std, identifiability=report,
        residual_rms_before=float(np.sqrt(np.mean(before ** 2))),
        residual_rms_after=float(np.sqrt(np.mean(after ** 2))),
        residual_max_after=float(np.abs(after).max()),
        chi2_per_dof=float(np.sum(fit.fun ** 2) / dof),
        pose_error_before=_pose_errors(robot, data, level), pose_error_after=_pose_errors(calibrated, data, level),
        residuals_before=before, residuals_after=after, raw=calibrated_raw, robot=calibrated,
        converged=bool(fit.status > 0), evaluations=int(fit.nfev), elastic=elastic, level=level,
        message=str(fit.message), warnings=notes)


def cross_validate(robot: Robot, data: Measurements, groups: tuple[str, ...] = DEFAULT_GROUPS, level: str = "elastic",
                   folds: int = 5, max_evaluations: int = 200) -> dict[str, float]:
    """Held-out prediction of the calibrated accuracy: ``folds``-fold cross-validation.

    Each fold is fitted without its poses, and forward kinematics of its counts with that fit is
    compared with their measured poses. ``robot`` is where each fold's fit starts: the nominal robot,
    or (fewer solver steps, the same optimum) the robot a fit of all the data gave. The measured poses carry the tracker's noise, so the
    accuracy predicted is the held-out rms with the noise's share (3σ² per position) taken out.

    Returns
    -------
    dict
        ``heldout_position_rms_m`` (as compared), ``predicted_position_rms_m`` (noise removed),
        ``heldout_angle_rms_rad``, ``folds``.
    """
    n = len(data.counts)
    folds = int(min(max(folds, 2), n))
    order = np.arange(n)
    position, angle = [], []
    for k in range(folds):
        test = order[k::folds]
        train = np.setdiff1d(order, test)
        if 6 * len(train) < len(ParameterSet(tuple(groups))):
            raise InputError(f"cross-validation: {len(train)} training poses are too few for the parameters")
        fitted = calibrate(robot, data.subset(train), groups, level=level, max_evaluations=max_evaluations)
        held = data.subset(test)
        result = level_transmission(fitted.robot if level != "thermal" or held.temperatures is None
                                    else fitted.robot.at_temperature(float(np.mean(held.temperatures))),
                                    level).pose_from_counts(held.counts, guess=held.poses)
        d = result.pose - held.poses
        position += list(np.linalg.norm(d[:, :3], axis=1))
        angle += list(np.linalg.norm(d[:, 3:], axis=1))
    rms = float(np.sqrt(np.mean(np.square(position))))
    rms_angle = float(np.sqrt(np.mean(np.square(angle))))
    return {"folds": folds, "heldout_position_rms_m": rms, "heldout_angle_rms_rad": rms_angle,
            "predicted_position_rms_m": float(np.sqrt(max(rms ** 2 - 3 * data.sigma_position ** 2, 0.0))),
            "predicted_angle_rms_rad": float(np.sqrt(max(rms_angle ** 2 - 3 * data.sigma_angle ** 2, 0.0)))}


def recovery(result: CalibrationResult, truth: NDArray[np.float64], sigmas: float = 4.0) -> dict[str, Any]:
    """How well a calibration recovered known parameters (synthetic data), lengths in m.

    Returns
    -------
    dict
        ``parameter_error_max``: the largest |estimate − truth| over the parameters;
        ``noise_bound``: ``sigmas``·std of that same parameter (so error ≤ bound is the check for it);
        ``error_ratio_max``: max over all parameters of |error| / (``sigmas``·std) and
        ``within_bound``: whether that is ≤ 1 (every parameter inside its own bound);
        ``worst_parameter``: the name with the largest ratio; ``bound_sigmas``.
    """
    error = np.abs(result.estimate - np.asarray(truth, dtype=np.float64))
    bound = result.bound(sigmas)
    ratio = error / bound
    k = int(np.argmax(error))
    worst = int(np.argmax(ratio))
    return {"parameter_error_max": float(error[k]), "noise_bound": float(bound[k]),
            "parameter_error_max_name": result.names[k], "error_ratio_max": float(ratio[worst]),
            "worst_parameter": result.names[worst], "within_bound": bool(np.all(ratio <= 1.0)),
            "bound_sigmas": float(sigmas)}


def measure(robot: Robot, poses: NDArray[np.float64], sigma_position: float, sigma_angle: float,
            seed: int = 0, elastic: bool = False) -> Measurements:
    """Simulated measurements of a robot: its counts at the true poses, and the poses with noise.

    Parameters
    ----------
    robot : Robot
        The "real" robot whose counts are read (quantised to whole counts).
    poses : ndarray (n, 6)
        True poses, m and rad.
    sigma_position : float
        m, Gaussian noise added to each measured position coordinate.
    sigma_angle : float
        rad, Gaussian noise added to each measured angle.
    seed : int
    elastic : bool
        The robot's bands stretch under their static tension (the counts read that much less).
    """
    rng = np.random.default_rng(seed)
    counts = robot.transmission(_level(elastic)).counts(poses)
    noise = rng.normal(size=poses.shape) * np.array([sigma_position] * 3 + [sigma_angle] * 3)
    return Measurements(counts, poses + noise, sigma_position, sigma_angle)


def perturb(robot: Robot, groups: tuple[str, ...] = DEFAULT_GROUPS, size: float = 1.0,
            seed: int = 0) -> tuple[Robot, dict[str, Any], NDArray[np.float64]]:
    """A copy of the robot with its calibration parameters moved by Gaussian errors.

    Each parameter moves by ``size``·N(0, 1)·its group scale (1 mm for joints and zero offsets, 0.1 mm
    for core radii, 0.01 mm for thickness: ``params.GROUP_SCALES``).

    Returns
    -------
    robot : Robot
        The perturbed ("real") robot, with the same pinned nominal radius.
    raw : dict
        Its robot file's contents.
    values : ndarray
        Its parameter values, m, in ``ParameterSet(groups)`` order.
    """
    params = ParameterSet(tuple(groups))
    raw = pinned_dict(robot)
    rng = np.random.default_rng(seed)
    values = params.vector(raw) + size * rng.normal(size=len(params)) * params.scales
    true_raw = params.apply(raw, values)
    return params.robot(raw, values, "perturbed"), true_raw, values


@dataclass(frozen=True)
class SyntheticCase:
    """A perturbed robot, its measurements, and what a calibration should recover.

    Attributes
    ----------
    truth : ndarray (p,)
        The perturbed robot's parameter values, m.
    true_robot : Robot
    true_poses : ndarray (n, 6)
        Poses the measurements were taken at, m and rad.
    measurements : Measurements
    groups : tuple of str
    """

    truth: NDArray[np.float64]
    true_robot: Robot
    true_poses: NDArray[np.float64]
    measurements: Measurements
    groups: tuple[str, ...]


def synthetic_case(robot: Robot, n_poses: int = 40, seed: int = 0, sigma_position: float = 1e-5,
                   sigma_angle: float = 2e-5, groups: tuple[str, ...] = DEFAULT_GROUPS, size: float = 1.0,
                   position_range: float = 0.12, angle_range: float = 0.3,
                   fixed_orientation: bool = False, elastic: bool | None = None) -> SyntheticCase:
    """Perturb a robot (seeded), pick reachable poses and measure them with noise.

    Parameters
    ----------
    robot : Robot
        The nominal robot.
    n_poses : int
    seed : int
        Seeds the perturbation, the poses and the noise.
    sigma_position : float
        m, pose measurement noise per position coordinate (default 10 µm, a laser tracker).
    sigma_angle : float
        rad, per angle (default 20 µrad).
    groups, size
        Which parameters to perturb, and by how many group scales (see ``perturb``).
    position_range, angle_range : float
        m and rad, half-widths of the pose box around home.
    fixed_orientation : bool
        Measure every pose at the home orientation (makes b_i and p_i inseparable; for the report).
    elastic : bool, optional
        The perturbed robot's bands stretch (see ``measure``); default: when ``youngs_modulus`` is a group.
    """
    elastic = "youngs_modulus" in groups if elastic is None else bool(elastic)
    true_robot, _, truth = perturb(robot, groups, size, seed)
    poses = sample_poses(robot, 4 * n_poses, seed=seed + 1, position_range=position_range,
                         angle_range=0.0 if fixed_orientation else angle_range)
    poses = poses[np.asarray(true_robot.check(poses).ok)][:n_poses]
    if len(poses) < n_poses:
        raise InputError(f"synthetic_case: only {len(poses)} of {n_poses} poses reachable for the perturbed robot")
    data = measure(true_robot, poses, sigma_position, sigma_angle, seed + 2, elastic)
    return SyntheticCase(truth, true_robot, poses, data, tuple(groups))
