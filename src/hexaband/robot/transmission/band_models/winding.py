"""The ``winding`` level: the band runs straight from the base joint b_i but winds on a spiral,
r(θ) = r0 + t·θ/2π, ℓ(θ) = r0·θ + t·θ²/4π, so the drum angle follows the band wound, L − |t + R·p_i − b_i|."""

from __future__ import annotations

import math

from ...jit import njit

from ... import kernels as K

__all__ = ["band_into", "evaluate_into"]


@njit(cache=True, inline="always")
def band_into(pose, R, g, i, grad, aux, details):
    """Motor length of band i (m) on the spiral; gradient into grad (6,), details into aux. NaN where
    the band is so short that the winding has no real solution."""
    r0, t, L, r_nom, M = g[5][i], g[6][i], g[7][i], g[8][i], g[9][i]
    dist = K.straight_departure(pose, R, g, i, aux, details)
    wound = L - dist
    if r0 * r0 + t * wound / math.pi < 0.0:
        return K.invalid_band(grad, aux)
    theta = K.wound_angle(wound, r0, t)
    radius = r0 + t * theta / K.TWO_PI
    aux[K.AUX_DRUM_ANGLE] = theta
    aux[K.AUX_RADIUS] = radius
    aux[K.AUX_TENSION] = math.nan
    aux[K.AUX_STRETCH] = 0.0
    K._twist_row(R, g[1], i, aux[K.AUX_DIRECTION:K.AUX_DIRECTION + 3], r_nom / radius, grad)
    return M - r_nom * theta


@njit(cache=True, inline="always")
def evaluate_into(pose, R, g, values, J, aux, details):
    """All six bands at a pose whose rotation R (3, 3) is filled: values (6,), J (6, 6), aux (6, AUX_SIZE)."""
    for i in range(6):
        values[i] = band_into(pose, R, g, i, J[i], aux[i], details)
