"""The ``full`` level: the motor seat swivels about its hinge axis until the drum's plane holds the
ball joint, the band leaves the drum tangentially (so the band on the drum changes with the band's
direction, r·Δφ), and the radius follows the spiral. Per band, Newton solves the stretch equation
G(θ) = ℓ(θ) + r·φ_T + l_f − L = 0 for the drum angle θ (``kernels.drum_departure``)."""

from __future__ import annotations

import math

from ...jit import njit

from ... import kernels as K

__all__ = ["band_into", "band_from", "evaluate_into", "evaluate_from", "solve_drum_angle", "warm_drum_angle", "drum_slope", "NEWTON_TOLERANCE",
           "NEWTON_MAX_ITERATIONS"]

NEWTON_TOLERANCE = 1e-15        # m: the per-band Newton stops when |Δθ|·r falls below this
NEWTON_MAX_ITERATIONS = 30      # cap of the per-band Newton loop (kernel and ACSPL+ text alike)


@njit(cache=True, inline="always")
def solve_drum_angle(p, g, i, theta, strain, aux):
    """Drum angle θ (rad) at which band i, running to joint p, is stretched by strain·l_f (m): Newton
    from θ on Φ(θ) = G(θ) − ε·l_f(θ), ε = ``strain`` (f/EA; 0 for the inextensible full level).

    Φ'(θ) = G'(θ) + ε·r·t/(2π·l_f), with G'(θ) = r + t·φ_T/2π and dl_f/dθ = −(r/l_f)·t/2π (the
    tangent from a growing circle). Fills aux at the solution (``drum_departure``); NaN without geometry.
    """
    for _ in range(NEWTON_MAX_ITERATIONS):
        stretch = K.drum_departure(p, g, i, theta, aux)
        if not math.isfinite(stretch):
            return math.nan
        step = (stretch - strain * aux[K.AUX_FREE_LENGTH]) / drum_slope(g, i, strain, aux)
        theta -= step
        if abs(step) * aux[K.AUX_RADIUS] < NEWTON_TOLERANCE:
            break
    if not math.isfinite(K.drum_departure(p, g, i, theta, aux)):
        return math.nan
    return theta


@njit(cache=True, inline="always")
def warm_drum_angle(p, g, i, theta, aux):
    """``solve_drum_angle`` of the inextensible band from a close guess θ (rad), cheaper per step.

    The seat plane depends on the joint p alone, so it is solved once (its hinge angle into aux) and
    each Newton step evaluates only the drum-plane part of G(θ) (radius, wrap angle, free length: the
    same expressions as ``kernels.drum_departure``), as does the departure filled into aux at the
    solution (``kernels.departure_in_plane``). NaN if a step leaves the geometry (the caller starts
    cold instead).
    """
    drum_c, r0, t, L = g[4], g[5][i], g[6][i], g[7][i]
    along, rho, ex, ey, ez = K._seat_plane(p, g, i, aux)
    qu, qv = along - drum_c[i, 0], rho - drum_c[i, 1]
    D = math.hypot(qu, qv)
    direction = math.atan2(qv, qu)
    for _ in range(NEWTON_MAX_ITERATIONS):
        radius = r0 + t * theta / K.TWO_PI
        if not (radius < D and radius > 0.0 and rho >= 1e-12):
            return math.nan
        phi = direction - math.acos(radius / D)
        stretch = K.wound_length(theta, r0, t) + radius * phi + math.sqrt(D * D - radius * radius) - L
        step = stretch / (radius + t * phi / K.TWO_PI)
        theta -= step
        if abs(step) * radius < NEWTON_TOLERANCE:
            break
    if not math.isfinite(K.departure_in_plane(p, g, i, theta, rho, ex, ey, ez, D, direction, aux)):
        return math.nan
    return theta


@njit(cache=True, inline="always")
def drum_slope(g, i, strain, aux):
    """Φ'(θ) of ``solve_drum_angle`` at the state in aux (m/rad): G'(θ) + ε·r·t/(2π·l_f)."""
    t, r = g[6][i], aux[K.AUX_RADIUS]
    return r + t * aux[K.AUX_WRAP_ANGLE] / K.TWO_PI + strain * r * t / (K.TWO_PI * aux[K.AUX_FREE_LENGTH])


@njit(cache=True, inline="always")
def band_into(pose, R, g, i, grad, aux, details):
    """Motor length of band i (m) under the full model, gradient into grad (6,), details into aux.

    NaN (and NaN details) where the joint lies on the hinge axis or inside the drum. The gradient is
    dm/d[v, ω] = (r_nom / G'(θ))·[u; (R·p_i) × u]: dθ/dp = −u/G'(θ), the r-derivatives of r·φ_T and
    l_f cancel (see docs/model.md).
    """
    return band_from(pose, R, g, i, math.nan, grad, aux)


@njit(cache=True, inline="always")
def band_from(pose, R, g, i, guess, grad, aux):
    """``band_into`` with Newton started from the drum angle ``guess`` (rad), e.g. extrapolated from
    the previous samples of a trajectory; a NaN guess, or one from which Newton finds no geometry,
    starts from the winding model's drum angle. G(θ) grows strictly with θ (G' = r + t·φ_T/2π > 0),
    so every start that converges reaches the same root."""
    base, L, r0, t, r_nom, M = g[0], g[7][i], g[5][i], g[6][i], g[8][i], g[9][i]
    p = aux[K.AUX_JOINT:K.AUX_JOINT + 3]
    K._joint_in_base(pose, R, g[1], i, p)
    theta = warm_drum_angle(p, g, i, guess, aux) if math.isfinite(guess) else math.nan
    if not math.isfinite(theta):
        d0, d1, d2 = p[0] - base[i, 0], p[1] - base[i, 1], p[2] - base[i, 2]
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        # Newton on the stretch G(θ) = 0 from the winding model's drum angle.
        theta = solve_drum_angle(p, g, i, K.wound_angle(max(L - dist, 0.0), r0, t), 0.0, aux)
    if not math.isfinite(theta):
        return K.invalid_band(grad, aux)
    aux[K.AUX_TENSION] = math.nan
    aux[K.AUX_STRETCH] = 0.0
    K._twist_row(R, g[1], i, aux[K.AUX_DIRECTION:K.AUX_DIRECTION + 3], r_nom / drum_slope(g, i, 0.0, aux), grad)
    return M - r_nom * theta


@njit(cache=True, inline="always")
def evaluate_into(pose, R, g, values, J, aux, details):
    """All six bands at a pose whose rotation R (3, 3) is filled: values (6,), J (6, 6), aux (6, AUX_SIZE)."""
    for i in range(6):
        values[i] = band_into(pose, R, g, i, J[i], aux[i], details)


@njit(cache=True, inline="always")
def evaluate_from(pose, R, g, guesses, values, J, aux):
    """``evaluate_into`` with each band's Newton started from guesses[i] (rad; NaN: cold start)."""
    for i in range(6):
        values[i] = band_from(pose, R, g, i, guesses[i], J[i], aux[i])
