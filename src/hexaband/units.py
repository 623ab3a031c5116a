"""Unit conversions shared by every layer: SI poses ↔ the controller's user units, encoder counts.

The library works in SI (m, rad, s). The controller's pose axes X Y Z A B C and the command line
speak user units: mm for the translations x, y, z and degrees for the angles a, b, c. Motor axes
count mm of motor length. Encoder counts are rounded to the nearest whole count, halves to even
(``numpy.rint``), everywhere the same way.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MM_PER_M", "user_from_pose", "pose_from_user", "mm_from_m", "m_from_mm", "counts_from_lengths",
           "lengths_from_counts"]

MM_PER_M = 1e3


def user_from_pose(pose: ArrayLike) -> NDArray[np.float64]:
    """SI pose(s) (..., 6) [x, y, z m; a, b, c rad] → user units (..., 6) [mm; deg]."""
    p = np.asarray(pose, dtype=np.float64)
    out = np.empty(p.shape)   # written in place: a trajectory's (n, 6) converts without temporaries
    np.multiply(p[..., :3], MM_PER_M, out=out[..., :3])
    np.degrees(p[..., 3:], out=out[..., 3:])
    return out


def pose_from_user(values: ArrayLike) -> NDArray[np.float64]:
    """User-unit pose(s) (..., 6) [mm; deg] → SI (..., 6) [m; rad]."""
    v = np.asarray(values, dtype=np.float64)
    out = np.empty(v.shape)
    np.divide(v[..., :3], MM_PER_M, out=out[..., :3])
    np.radians(v[..., 3:], out=out[..., 3:])
    return out


def mm_from_m(metres: ArrayLike) -> NDArray[np.float64]:
    """Lengths in m → mm (motor-axis user units)."""
    return np.asarray(metres, dtype=np.float64) * MM_PER_M


def m_from_mm(millimetres: ArrayLike) -> NDArray[np.float64]:
    """Lengths in mm (motor-axis user units) → m."""
    return np.asarray(millimetres, dtype=np.float64) / MM_PER_M


def counts_from_lengths(lengths: ArrayLike, zero_offset: ArrayLike, direction: ArrayLike,
                        metres_per_count: ArrayLike) -> NDArray[np.int64]:
    """Encoder counts of motor lengths (m): ``rint(direction·(length − zero_offset)/metres_per_count)``."""
    m = np.asarray(lengths, dtype=np.float64)
    return np.rint(np.asarray(direction) * (m - np.asarray(zero_offset)) / np.asarray(metres_per_count)).astype(np.int64)


def lengths_from_counts(counts: ArrayLike, zero_offset: ArrayLike, direction: ArrayLike,
                        metres_per_count: ArrayLike) -> NDArray[np.float64]:
    """Motor lengths (m) of encoder counts; the exact inverse of :func:`counts_from_lengths` on its grid."""
    c = np.asarray(counts, dtype=np.float64)
    return np.asarray(zero_offset) + np.asarray(direction) * c * np.asarray(metres_per_count)
