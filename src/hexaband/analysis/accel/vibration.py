"""Residual vibration after a jerk-limited move, from the platform's modes (analytic, vectorised).

The platform follows a commanded twist x_c(t) = d·s(t) (d a unit direction, s a double-S move) through
elastic bands; its deviation e from the command obeys M·ë + C·ė + K·e = −M·d·s̈(t). In mass-normalised
modal coordinates η_k (e = Σ φ_k·η_k) each mode is a damped oscillator driven by −Γ_k·s̈ with
Γ_k = φ_kᵀ·M·d. After the move ends at T its free vibration has the amplitude

    |η_k| = |Γ_k| / ω_dk · |∫₀ᵀ s̈(τ)·e^{(ζ_k ω_k + iω_dk)(τ − T)} dτ|,

which is evaluated in closed form for the piecewise-linear s̈ of the double-S move. The accelerometer
(at ``controller.accelerometer`` on the platform) sees the mode with amplitude ω_k²·|η_k|·|T_acc·φ_k|
(T_acc maps a twist acceleration to the point's acceleration). The residual vibration is the sum over
modes of these amplitudes (m/s²), an upper bound of the peak of their superposition. An input shaper
(impulses A_i at t_i) multiplies each mode's amplitude by its residual-vibration ratio V(f_k, ζ_k)
(``hexaband.motion.residual_vibration``), exactly for this linear model.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...motion import residual_vibration
from ...robot.model import Robot
from ...robot.rotation import matrix_from_angles
from .dynamics import PlatformModes
from .profile import scurve
from ..stiffness.matrices import skew

__all__ = ["mode_gains", "residual_amplitude"]


def mode_gains(robot: Robot, pose: NDArray[np.float64], modes: PlatformModes,
               directions: ArrayLike) -> NDArray[np.float64]:
    """Accelerometer amplitude per unit modal response: |Γ_k|·|T_acc·φ_k|·ω_k²/ω_dk, shape (k dirs, 6 modes).

    Units: (m/s² at the accelerometer) per (unit of ∫s̈·e^{λτ}dτ, i.e. m/s or rad/s of the move).
    """
    d = np.atleast_2d(np.asarray(directions, dtype=np.float64))
    arm = matrix_from_angles(pose[3:]) @ np.asarray(robot.config.controller.accelerometer, dtype=np.float64)
    T = np.hstack([np.eye(3), -skew(arm)])                      # point acceleration from [a; α]
    gamma = np.abs(d @ modes.mass @ modes.shapes)               # (k, 6)
    point = np.linalg.norm(T @ modes.shapes, axis=0)            # (6,)
    omega = 2 * np.pi * modes.frequencies_hz
    omega_d = omega * np.sqrt(1 - modes.damping ** 2)
    return gamma * point * omega ** 2 / np.where(omega_d > 0, omega_d, np.inf)


def _excitation(durations: NDArray[np.float64], jerks: NDArray[np.float64], lam: NDArray[np.complex128]
                ) -> NDArray[np.complex128]:
    """|∫₀ᵀ s̈(τ)·e^{λ(τ−T)} dτ| for piecewise-linear s̈ given by segment durations and jerks (..., 7).

    ``lam`` (m,) complex rates; returns (..., m).
    """
    starts = np.concatenate([np.zeros(durations.shape[:-1] + (1,)), np.cumsum(durations, axis=-1)], axis=-1)
    total = starts[..., -1:]
    acc0 = np.concatenate([np.zeros(durations.shape[:-1] + (1,)), np.cumsum(durations * jerks, axis=-1)],
                          axis=-1)[..., :-1]
    h = durations[..., None]                                   # (..., 7, 1)
    p, q = acc0[..., None], jerks[..., None]
    L = lam[None, :] if lam.ndim == 1 else lam
    eh = np.exp(L * h)
    with np.errstate(invalid="ignore", divide="ignore"):
        seg = p * (eh - 1) / L + q * (h * eh / L - (eh - 1) / (L * L))
    seg = seg * np.exp(L * (starts[..., :-1, None] - total[..., None]))
    return np.abs(np.sum(seg, axis=-2))


def residual_amplitude(robot: Robot, pose: NDArray[np.float64], modes: PlatformModes, direction: ArrayLike,
                       distance: float, velocity: float, acceleration: ArrayLike, jerk: ArrayLike,
                       shaper: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None) -> NDArray[np.float64]:
    """Residual accelerometer amplitude (m/s²) after a double-S move, for arrays of (acceleration, jerk).

    Parameters
    ----------
    robot, pose, modes
        The robot, the pose (m, rad) and its ``platform_modes``.
    direction : array-like (6,)
        Unit twist direction of the move.
    distance, velocity : float
        Travel (m or rad) and velocity limit (per s).
    acceleration, jerk : array-like
        Limits (per s², s³), broadcast together.
    shaper : (amplitudes, times_s), optional
        Input shaper applied to the command.
    """
    a, j = np.broadcast_arrays(np.asarray(acceleration, float), np.asarray(jerk, float))
    durations, jerks = scurve(distance, velocity, a, j).segments()
    omega = 2 * np.pi * modes.frequencies_hz
    zeta = modes.damping
    lam = zeta * omega + 1j * omega * np.sqrt(1 - zeta ** 2)
    excitation = _excitation(durations, jerks, lam)                    # (..., 6 modes)
    gains = mode_gains(robot, pose, modes, direction)[0]                # (6,)
    if shaper is not None:
        ratio = np.array([residual_vibration(shaper[0], shaper[1], f, z) for f, z in zip(modes.frequencies_hz, zeta)])
        gains = gains * ratio
    return np.sum(excitation * gains, axis=-1)
