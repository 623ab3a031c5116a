"""The platform's sway on its bands with the drums held: the mode a stop leaves ringing.

When a move ends, the drums come to rest and their Coulomb friction holds them, so the platform
rings on the bands alone: stiffness K = Jᵀ·diag(E·A / l_f)·J (J the band Jacobian of the full band
model, rows [u_i, a_i × u_i], a_i the platform joint's arm from the platform origin; l_f the free
band lengths), mass the platform's spatial inertia about its origin. This is the drums-locked model
of ``analysis.stiffness`` (``modes_at(..., drive="brake", geometric=False)``; the tension stiffness
moves the first mode by < 0.1 %), kept here because the planners may not import the analysis layer.
On the twin it is the frequency the platform rings at after a stop (34.2 Hz at home, 31.4 Hz at the
end of the 10° pivot rotation; docs/motion.md).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import eigh

from ..errors import InputError
from ..robot import Robot
from ..robot.rotation import matrix_from_angles

__all__ = ["sway_modes"]


def _cross(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """[v]×, (3, 3)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def sway_modes(robot: Robot, pose: ArrayLike) -> NDArray[np.float64]:
    """Natural frequencies (6,) in Hz, ascending, of the platform on its bands with the drums held at
    a pose (6,) (m, rad); NaN where the band model has no solution."""
    pose = np.asarray(pose, dtype=np.float64)
    if pose.shape != (6,) or not np.all(np.isfinite(pose)):
        raise InputError(f"pose: {pose!r}; give one finite pose (6,) in m and rad")
    state = robot.transmission("full").bands(pose)
    u = state.direction
    J = np.concatenate([u, np.cross(state.joint - pose[:3], u)], axis=1)
    k = robot.youngs_modulus * robot.width * robot.thickness / state.free_length
    K = J.T @ (k[:, None] * J)
    R = matrix_from_angles(pose[3:])
    c = _cross(R @ np.asarray(robot.centre_of_mass, dtype=np.float64))
    m = robot.mass
    M = np.block([[m * np.eye(3), -m * c], [m * c, R @ robot.inertia @ R.T - m * c @ c]])
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(M))):
        return np.full(6, np.nan)                   # no band model there (out of the workspace)
    eigenvalues = eigh(0.5 * (K + K.T), M, eigvals_only=True)
    return np.sqrt(np.maximum(eigenvalues, 0.0)) / (2.0 * np.pi)

