"""Stiffness, mass and natural modes of the platform on its bands and drives, at poses.

Model (all SI, vectorised over poses of shape (..., 6)):

* Each band i is an axial spring k_b = E·A / l_f on its free length l_f (the twin's band model),
  pulling along u_i, the unit vector from its tangent departure point to the ball joint. Its row of
  the twist Jacobian at the platform origin is J_i = [u_iᵀ, ((R·p_i) × u_i)ᵀ] (base frame).
* The drum end of each band is held by the drive. In band-length coordinates y (band paid out by the
  drum, m; y = −s·δθ with s = dl/dθ = r + t·φ_wrap/2π the drum's winding slope) the servo's torque
  τ = K_V·(1 + K_I/p)·(K_P·(m_ref − m) − ṁ), p the Laplace variable, m = (r_nom/s)·y the motor
  length, gives the dynamic stiffness Z(jω) = g·ρ·K_V·[(K_P + K_I) + j(ω − K_P·K_I/ω)] with
  g = N/s (belt ratio over slope) and ρ = r_nom/s. Its in-phase part, the *servo stiffness*
  k_s = g·ρ·K_V·(K_P + K_I), does not depend on ω; its quadrature part is a damping
  c_s(ω) = g·ρ·K_V·(1 − K_P·K_I/ω²). ``drive="servo"`` puts k_s in series with k_b; ``"brake"``
  locks the drum (k_s → ∞), as the twin's brakes do when the motors are disabled.
* Geometric (tension) stiffness: the static tensions f_i turn with the bands as the platform moves,
  K_g = Σ f_i·∂[u_i; a_i × u_i]/∂x (a_i = R·p_i), plus the change of the weight's moment with the
  orientation; it is exact to first order for the twin's band model and small on the packaged robot
  (below 0.1 % of the elastic stiffness). Its symmetric part enters the eigenproblem.
* M: the platform's spatial inertia about its origin plus each drum's inertia (drum + N²·rotor at
  the drum shaft) reflected to the band, m_d = J_drum / s², through the Jacobian: Jᵀ·diag(m_d)·J.
  This lumps the drum with the band end (right when k_b ≫ k_s, as here). It is the quasi-static
  6-DOF model; the closed-loop state-space model in ``closed_loop`` keeps the drums as their own
  degrees of freedom with the servo's damping, which at these frequencies is not small.

Natural frequencies solve K·φ = ω²·M·φ (``scipy.linalg.eigh`` semantics: ascending, M-orthonormal
shapes), batched over poses through a Cholesky reduction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InputError
from ...robot.arrays import as_batch
from ...robot.reachability import static_band_forces
from ...robot.rotation import matrix_from_angles

if TYPE_CHECKING:
    from ...robot import Robot
    from ...robot.drive import DriveParameters

__all__ = ["BandLinearisation", "Modes", "Drive", "linearise_bands", "band_stiffness", "servo_stiffness",
           "series_stiffness", "elastic_stiffness", "geometric_stiffness",
           "platform_mass_matrix", "drum_masses", "stiffness_matrix", "mass_matrix", "natural_modes",
           "modes_at", "skew", "require_drive"]

Drive = Literal["servo", "brake"]
DRIVES = ("servo", "brake")


def skew(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross-product matrices [v]× of vectors (..., 3) → (..., 3, 3)."""
    v = np.asarray(v, dtype=np.float64)
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


@dataclass(frozen=True)
class BandLinearisation:
    """The bands at poses, what stiffness and mass need; arrays (..., 6) per band unless noted.

    Attributes
    ----------
    poses : (..., 6) m, rad.
    jacobian : (..., 6, 6) rows [u_i, a_i × u_i]: band stretch rate per platform twist [v; ω] (m/s, rad/s).
    direction : (..., 6, 3) u_i, departure point → ball joint, base frame.
    arm : (..., 6, 3) a_i = joint − platform origin, m, base frame.
    free_length : m.   tension : N, static (gravity) tension.
    slope : m/rad, dl/dθ of the drum (winding radius plus the wrap term).
    radius : m, current winding radius (the tension's moment arm on the drum).
    """

    poses: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    direction: NDArray[np.float64]
    arm: NDArray[np.float64]
    free_length: NDArray[np.float64]
    tension: NDArray[np.float64]
    slope: NDArray[np.float64]
    radius: NDArray[np.float64]


def linearise_bands(robot: "Robot", poses: ArrayLike) -> BandLinearisation:
    """Band directions, Jacobian, free lengths, static tensions and drum slopes at poses (m, rad)."""
    poses = as_batch(poses, "poses", unit="m and rad")
    state = robot.transmission("full").bands(poses)
    arm = state.joint - poses[..., None, :3]
    jac = np.concatenate([state.direction, np.cross(arm, state.direction)], axis=-1)
    tension = static_band_forces(robot, poses, state.direction, state.joint)
    slope = state.radius + robot.thickness * state.wrap_angle / (2.0 * np.pi)
    return BandLinearisation(poses, jac, state.direction, arm, state.free_length, tension, slope, state.radius)


def band_stiffness(robot: "Robot", free_length: ArrayLike) -> NDArray[np.float64]:
    """Axial band stiffness E·A / l_f (N/m), A = width·thickness, free lengths (..., 6) in m."""
    return robot.youngs_modulus * robot.width * robot.thickness / np.asarray(free_length, dtype=np.float64)


def servo_stiffness(robot: "Robot", drive: "DriveParameters", slope: ArrayLike) -> NDArray[np.float64]:
    """In-phase servo stiffness at the band, k_s = (N/s)·(r_nom/s)·K_V·(K_P + K_I), N/m, (..., 6).

    From the twin's cascade (position P, velocity PI, gains of ``drive_parameters``) with ideal
    velocity feedback; ``slope`` s (m/rad) converts drum angle to band length. See the module notes.
    """
    s = np.asarray(slope, dtype=np.float64)
    return drive.belt / s * (robot.nominal_radius / s) * drive.velocity_gain * (
        drive.position_gain + drive.velocity_integrator)


def series_stiffness(*stiffnesses: ArrayLike) -> NDArray[np.float64]:
    """Springs in series: 1 / Σ(1/k_j); an infinite k_j drops out."""
    inverse = sum(1.0 / np.asarray(k, dtype=np.float64) for k in stiffnesses)
    with np.errstate(divide="ignore"):
        return 1.0 / inverse


def elastic_stiffness(jacobian: NDArray[np.float64], k: NDArray[np.float64]) -> NDArray[np.float64]:
    """Jᵀ·diag(k)·J: (..., 6, 6) from Jacobians (..., 6, 6) and per-band stiffnesses (..., 6)."""
    return np.einsum("...ki,...k,...kj->...ij", jacobian, k, jacobian)


def geometric_stiffness(robot: "Robot", bands: BandLinearisation) -> NDArray[np.float64]:
    """Tension stiffness (..., 6, 6), N/m, N, N·m/rad, from the static tensions and the weight.

    K_g = Σ f_i·[P_i/l_i·B_i ; [a_i]×·P_i/l_i·B_i + [0, [u_i]×[a_i]×]] − [0 0; 0 [m·g]×[R·c]×],
    P_i = I − u_i·u_iᵀ, B_i = [I, −[a_i]×]: how band directions, moment arms and the weight's moment
    turn with a platform displacement [δt; δφ]. Not symmetric away from equilibrium; use its
    symmetric part in an eigenproblem.
    """
    u, arm, l, f = bands.direction, bands.arm, bands.free_length, bands.tension
    eye = np.broadcast_to(np.eye(3), u.shape[:-1] + (3, 3))
    P = (eye - u[..., :, None] * u[..., None, :]) / l[..., None, None]
    A = skew(arm)
    B = np.concatenate([eye, -A], axis=-1)                        # (..., 6, 3, 6)
    du = P @ B
    dm = A @ du
    dm[..., 3:] += skew(u) @ A
    per_band = np.concatenate([du, dm], axis=-2) * f[..., None, None]
    K = per_band.sum(axis=-3)
    R = matrix_from_angles(bands.poses[..., 3:])
    com = R @ robot.centre_of_mass
    K[..., 3:, 3:] -= skew(robot.mass * robot.gravity) @ skew(com)
    return K


def platform_mass_matrix(robot: "Robot", poses: ArrayLike) -> NDArray[np.float64]:
    """The platform's 6×6 spatial inertia about its origin, base frame, (..., 6, 6): kg, kg·m, kg·m²."""
    poses = as_batch(poses, "poses", unit="m and rad")
    R = matrix_from_angles(poses[..., 3:])
    c = R @ robot.centre_of_mass
    C = skew(c)
    m = robot.mass
    M = np.zeros(poses.shape[:-1] + (6, 6))
    M[..., :3, :3] = m * np.eye(3)
    M[..., :3, 3:] = -m * C
    M[..., 3:, :3] = m * C
    M[..., 3:, 3:] = R @ robot.inertia @ np.swapaxes(R, -1, -2) - m * C @ C
    return M


def drum_masses(drive: "DriveParameters", slope: ArrayLike) -> NDArray[np.float64]:
    """Drum plus reflected rotor inertia seen along the band, J_drum / s², kg, (..., 6)."""
    return drive.inertia_drum / np.asarray(slope, dtype=np.float64) ** 2


def require_drive(drive: str) -> None:
    """Raise InputError unless ``drive`` is "servo" or "brake"."""
    if drive not in DRIVES:
        raise InputError(f"drive {drive!r} not known; allowed: {', '.join(DRIVES)}")


def stiffness_matrix(robot: "Robot", bands: BandLinearisation, params: "DriveParameters",
                     drive: Drive = "servo", geometric: bool = True) -> NDArray[np.float64]:
    """K (..., 6, 6): Jᵀ·diag(k_i)·J with k_i = k_band ⊕ k_servo in series (``"servo"``) or k_band
    (``"brake"``), plus the symmetric part of the geometric stiffness when ``geometric``."""
    require_drive(drive)
    k = band_stiffness(robot, bands.free_length)
    if drive == "servo":
        k = series_stiffness(k, servo_stiffness(robot, params, bands.slope))
    K = elastic_stiffness(bands.jacobian, k)
    if geometric:
        Kg = geometric_stiffness(robot, bands)
        K = K + 0.5 * (Kg + np.swapaxes(Kg, -1, -2))
    return K


def mass_matrix(robot: "Robot", bands: BandLinearisation, params: "DriveParameters",
                drive: Drive = "servo") -> NDArray[np.float64]:
    """M (..., 6, 6): platform inertia plus, with ``"servo"``, the drums reflected through J."""
    require_drive(drive)
    M = platform_mass_matrix(robot, bands.poses)
    if drive == "servo":
        M = M + elastic_stiffness(bands.jacobian, drum_masses(params, bands.slope))
    return M


@dataclass(frozen=True)
class Modes:
    """Undamped natural modes.

    Attributes
    ----------
    frequencies_hz : (..., 6) ascending, Hz; NaN where K or M is not finite or M not positive-definite.
    shapes : (..., 6, 6) column j is mode j, [δt (m); δφ (rad)], M-orthonormal.
    """

    frequencies_hz: NDArray[np.float64]
    shapes: NDArray[np.float64]


def natural_modes(K: ArrayLike, M: ArrayLike) -> Modes:
    """Solve K·φ = ω²·M·φ for symmetric K and positive-definite M, batched over leading dimensions.

    Parameters
    ----------
    K, M : array-like, shape (..., n, n)
        Stiffness and mass in consistent units (N/m and kg, or any matching set).

    Returns
    -------
    Modes
        Frequencies ω/2π in Hz (a negative eigenvalue, an unstable direction, gives a negative
        frequency −√|λ|/2π so that it is visible rather than NaN) and M-orthonormal shapes.
    """
    K = np.asarray(K, dtype=np.float64)
    M = np.asarray(M, dtype=np.float64)
    if K.shape != M.shape or K.ndim < 2 or K.shape[-1] != K.shape[-2]:
        raise InputError(f"K and M: shapes {K.shape} and {M.shape}; give two equal (..., n, n) arrays")
    n = K.shape[-1]
    finite = np.all(np.isfinite(K), axis=(-2, -1)) & np.all(np.isfinite(M), axis=(-2, -1))
    Ks = np.where(finite[..., None, None], 0.5 * (K + np.swapaxes(K, -1, -2)), np.eye(n))
    Ms = np.where(finite[..., None, None], 0.5 * (M + np.swapaxes(M, -1, -2)), np.eye(n))
    try:
        L = np.linalg.cholesky(Ms)
    except np.linalg.LinAlgError:
        raise InputError("M is not positive-definite at every pose; check the mass and inertia") from None
    Linv = np.linalg.inv(L)
    A = Linv @ Ks @ np.swapaxes(Linv, -1, -2)
    lam, V = np.linalg.eigh(0.5 * (A + np.swapaxes(A, -1, -2)))
    shapes = np.swapaxes(Linv, -1, -2) @ V
    freq = np.sign(lam) * np.sqrt(np.abs(lam)) / (2.0 * np.pi)
    freq = np.where(finite[..., None], freq, np.nan)
    shapes = np.where(finite[..., None, None], shapes, np.nan)
    return Modes(freq, shapes)


def modes_at(robot: "Robot", poses: ArrayLike, drive: Drive = "servo", geometric: bool = True,
             params: "DriveParameters | None" = None) -> Modes:
    """Natural modes of the 6-DOF model (``stiffness_matrix``, ``mass_matrix``) at poses (..., 6)."""
    from ...robot.drive import drive_parameters

    params = drive_parameters(robot) if params is None else params
    bands = linearise_bands(robot, poses)
    return natural_modes(stiffness_matrix(robot, bands, params, drive, geometric),
                         mass_matrix(robot, bands, params, drive))
