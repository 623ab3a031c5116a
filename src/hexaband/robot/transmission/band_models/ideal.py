"""The ``ideal`` level, the paper's listing: the band runs straight from the base joint b_i and the
drum radius is constant (the nominal radius), so the motor length is the point-to-point length."""

from __future__ import annotations

import math

from ...jit import njit

from ... import kernels as K

__all__ = ["band_into", "evaluate_into"]


@njit(cache=True, inline="always")
def band_into(pose, R, g, i, grad, aux, details):
    """Motor length of band i (m) = |t + R·p_i − b_i|; its twist gradient into grad (6,), details into
    aux (the hinge angle only with ``details``)."""
    r_nom, M = g[8][i], g[9][i]
    dist = K.straight_departure(pose, R, g, i, aux, details)
    theta = (M - dist) / r_nom
    aux[K.AUX_DRUM_ANGLE] = theta
    aux[K.AUX_RADIUS] = r_nom
    aux[K.AUX_TENSION] = math.nan
    aux[K.AUX_STRETCH] = 0.0
    K._twist_row(R, g[1], i, aux[K.AUX_DIRECTION:K.AUX_DIRECTION + 3], 1.0, grad)
    return M - r_nom * theta


@njit(cache=True, inline="always")
def evaluate_into(pose, R, g, values, J, aux, details):
    """All six bands at a pose whose rotation R (3, 3) is filled: values (6,), J (6, 6), aux (6, AUX_SIZE)."""
    for i in range(6):
        values[i] = band_into(pose, R, g, i, J[i], aux[i], details)
