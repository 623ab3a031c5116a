"""The platform's vibration modes on its elastic bands, for choosing an input shaper.

With the drums held (a stiff position loop), the platform is a rigid body on six axial springs
k_i = E·A/l_f,i along the free bands. In twist coordinates of the platform origin [v; ω] the
stiffness is K = Jᵀ·diag(k)·J (J the bands' twist Jacobian, rows [u_i, (R·p_i) × u_i]) and the mass
matrix M = Sᵀ·diag(m·I, R·I_c·Rᵀ)·S (S moves the twist to the centre of mass); the modes solve
K·φ = ω²·M·φ. The geometric stiffness of the tensions (a few N against ~10⁵ N/m per band) is left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import eigh

from ..robot import Robot
from ..robot.rotation import matrix_from_angles

__all__ = ["Modes", "platform_modes", "fit_decay"]


@dataclass(frozen=True)
class Modes:
    """Natural frequencies (6,) in Hz, ascending, and mode shapes (6, 6) as columns (twists [v; ω])."""

    frequencies_hz: NDArray[np.float64]
    shapes: NDArray[np.float64]


def platform_modes(robot: Robot, pose: ArrayLike | None = None) -> Modes:
    """The six band–platform modes at a pose (default home), m and rad.

    Returns
    -------
    Modes
    """
    pose = robot.home_pose if pose is None else np.asarray(pose, dtype=np.float64)
    state = robot.transmission("full").bands(pose)
    u, joints = state.direction, state.joint
    J = np.concatenate([u, np.cross(joints - pose[:3], u)], axis=-1)
    k = robot.youngs_modulus * robot.width * robot.thickness / state.free_length
    K = J.T @ np.diag(k) @ J
    R = matrix_from_angles(pose[3:])
    arm = R @ robot.centre_of_mass
    S = np.eye(6)
    S[:3, 3:] = -np.array([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
    M = np.zeros((6, 6))
    M[:3, :3] = robot.mass * np.eye(3)
    M[3:, 3:] = R @ robot.inertia @ R.T
    w2, shapes = eigh(K, S.T @ M @ S)
    return Modes(np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi), shapes)


def fit_decay(times: ArrayLike, signal: ArrayLike, guess_hz: float) -> tuple[float, float]:
    """Frequency (Hz) and damping ratio of a free decay, by a least-squares fit of
    A·e^{−ζωt}·sin(ω√(1−ζ²)·t + φ) + c to ``signal`` sampled at ``times`` (s).

    Parameters
    ----------
    times : array-like (n,)
        s, from the start of the decay.
    signal : array-like (n,)
        Any unit (a recorded acceleration, a position).
    guess_hz : float
        Starting frequency, Hz (e.g. ``platform_modes(robot).frequencies_hz[0]``).
    """
    from scipy.optimize import curve_fit

    from ..errors import HexabandError

    t = np.asarray(times, dtype=np.float64) - float(np.asarray(times)[0])
    y = np.asarray(signal, dtype=np.float64)

    def model(t, amplitude, zeta, freq, phase, offset):
        w = 2 * np.pi * freq
        return amplitude * np.exp(-zeta * w * t) * np.sin(w * np.sqrt(max(1 - zeta * zeta, 1e-9)) * t + phase) + offset

    best = None
    for phase in (0.0, np.pi / 2, np.pi, -np.pi / 2):
        try:
            popt, _ = curve_fit(model, t, y, p0=[2 * y.std(), 0.05, guess_hz, phase, y.mean()],
                                bounds=([-np.inf, 0.0, 0.2 * guess_hz, -10.0, -np.inf],
                                        [np.inf, 0.9, 5.0 * guess_hz, 10.0, np.inf]), maxfev=5000)
        except RuntimeError:
            continue
        cost = float(np.sum((model(t, *popt) - y) ** 2))
        if best is None or cost < best[0]:
            best = (cost, popt)
    if best is None:
        raise HexabandError("fit_decay: no damped sinusoid fits the signal")
    return float(best[1][2]), float(best[1][1])
