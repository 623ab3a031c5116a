"""Rotations for poses [x, y, z, a, b, c] with R = Rz(a)·Ry(b)·Rx(c) (angles in rad, base frame)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import kernels

__all__ = ["matrix_from_angles", "angles_from_matrix", "rate_map"]


def matrix_from_angles(angles: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices R = Rz(a)·Ry(b)·Rx(c).

    Parameters
    ----------
    angles : array-like, shape (..., 3)
        Angles (a, b, c) in rad about the base z, y and x axes.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Active rotations taking platform-frame vectors into the base frame.
    """
    angles = np.asarray(angles, dtype=np.float64)
    flat = np.ascontiguousarray(angles.reshape(-1, 3))
    out = np.empty((flat.shape[0], 3, 3))
    kernels.matrices_kernel(flat, out)
    return out.reshape(angles.shape[:-1] + (3, 3))


def angles_from_matrix(R: ArrayLike, near: ArrayLike | None = None) -> NDArray[np.float64]:
    """Angles (a, b, c) in rad of R = Rz(a)·Ry(b)·Rx(c).

    Parameters
    ----------
    R : array-like, shape (..., 3, 3)
        Rotation matrices.
    near : array-like, shape (..., 3), optional
        Angles to stay close to: a and c are moved by whole turns to lie within π of them,
        so a rotation tracked over time does not jump by 2π. Default zeros: a, c ∈ [−π, π).

    Returns
    -------
    angles : ndarray, shape (..., 3)
        b ∈ [−π/2, π/2]. At b = ±π/2 (gimbal lock) only a ∓ c is defined; c is then taken
        from ``near`` and a carries the rest.
    """
    R = np.asarray(R, dtype=np.float64)
    shape = R.shape[:-2]
    flat = np.ascontiguousarray(R.reshape(-1, 3, 3))
    near_flat = np.zeros((flat.shape[0], 3)) if near is None else np.ascontiguousarray(
        np.broadcast_to(np.asarray(near, dtype=np.float64), shape + (3,)).reshape(-1, 3))
    out = np.empty((flat.shape[0], 3))
    kernels.angles_kernel(flat, near_flat, out)
    return out.reshape(shape + (3,))


def rate_map(angles: ArrayLike) -> NDArray[np.float64]:
    """Map E with ω = E·[ȧ, ḃ, ċ] for R = Rz(a)·Ry(b)·Rx(c).

    Parameters
    ----------
    angles : array-like, shape (..., 3)
        Angles (a, b, c) in rad.

    Returns
    -------
    E : ndarray, shape (..., 3, 3)
        Columns are the base-frame axes of the three rotations: z, Rz(a)·y, Rz(a)·Ry(b)·x;
        ω is the platform's angular velocity in rad/s, base frame. Singular at b = ±π/2.
    """
    angles = np.asarray(angles, dtype=np.float64)
    a, b = angles[..., 0], angles[..., 1]
    E = np.zeros(angles.shape[:-1] + (3, 3))
    E[..., 2, 0] = 1.0
    E[..., 0, 1] = -np.sin(a)
    E[..., 1, 1] = np.cos(a)
    E[..., 0, 2] = np.cos(a) * np.cos(b)
    E[..., 1, 2] = np.sin(a) * np.cos(b)
    E[..., 2, 2] = -np.sin(b)
    return E
