"""Conditioning of twist Jacobians: the reference SVD that the model reports and the reachability
check falls back on near a verdict's edge."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Conditioning", "conditioning_of"]


@dataclass(frozen=True)
class Conditioning:
    """Conditioning of the Jacobian with angular columns divided by a characteristic length.

    Attributes
    ----------
    smallest_singular_value : ndarray, shape (...)
        Smallest singular value of the scaled Jacobian (dimensionless).
    condition_number : ndarray, shape (...)
        Largest over smallest singular value; inf at a singularity.
    """

    smallest_singular_value: NDArray[np.float64]
    condition_number: NDArray[np.float64]


def conditioning_of(J: NDArray[np.float64], length_scale: float) -> Conditioning:
    """Conditioning of twist Jacobians (..., 6, 6) with angular columns divided by ``length_scale`` (m)."""
    J = np.array(J, dtype=np.float64)
    J[..., 3:] /= length_scale
    finite = np.all(np.isfinite(J), axis=(-2, -1))
    sv = np.linalg.svd(np.where(finite[..., None, None], J, 0.0), compute_uv=False)
    smallest = np.where(finite, sv[..., -1], np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(finite, np.where(sv[..., -1] > 0, sv[..., 0] / sv[..., -1], np.inf), np.nan)
    return Conditioning(smallest, cond)
