"""Numba kernels for the kinematics hot loops: rotations, point-to-point lengths, the winding spiral,
the seat plane, the tangent departure, Jacobian rows and 6×6 solves, shared by the band models.

Everything here works on flat float64 arrays, one pose per row, SI units (m, rad); the plain Python
API around it (``rotation``, ``model``, ``transmission``) handles shapes and checks. The band
geometry ``g`` is a tuple of arrays, one row per band: ``(base (6,3), platform (6,3), hinge (6,3),
swivel_ref (6,3), drum_centre (6,2), core_radius (6,), thickness (6,), total_length (6,),
nominal_radius (6,), motor_reference (6,), stiffness_ea (6,) N, platform_load (PLATFORM_SIZE,))``,
the last the packed platform of ``statics.pack_platform``. Each level's kernel lives in
``transmission/band_models``; the motor length of band i is m = motor_reference_i −
nominal_radius_i·θ_i, θ_i the drum angle (docs/model.md, "Band transmission").
"""

from __future__ import annotations

import math

import numpy as np
from .fastmath import SINCOS_MAX, sincos
from .jit import njit, prange

TWO_PI = 2.0 * math.pi

# Transmission model levels.
LEVEL_IDEAL = 0    # straight line from the base joint, constant drum radius (the paper's listing)
LEVEL_WINDING = 1  # straight line from the base joint, drum radius grows with the wound band
LEVEL_FULL = 2     # band leaves the swivelling drum tangentially, spiral winding
LEVEL_ELASTIC = 3  # full, with each band's stretch under the static tensions of the pose

# Columns of the per-band detail array.
AUX_HINGE_ANGLE = 0   # rad, swivel of the motor seat about its hinge axis
AUX_WRAP_ANGLE = 1    # rad, angle of the tangent departure point past the reference
AUX_FREE_LENGTH = 2   # m, band from departure point to ball joint
AUX_PAID_OUT = 3      # m, band beyond the drum's reference point (free length + r·wrap)
AUX_DRUM_ANGLE = 4    # rad, angle of band wound on the drum up to the reference point
AUX_RADIUS = 5        # m, current outer winding radius
AUX_DEPARTURE = 6     # 6, 7, 8: departure point T, m, base frame
AUX_DIRECTION = 9     # 9, 10, 11: unit vector from T to the ball joint, base frame
AUX_JOINT = 12        # 12, 13, 14: ball joint centre, m, base frame
AUX_TENSION = 15      # N, static band tension at the pose (elastic level; NaN below it)
AUX_STRETCH = 16      # m, band stretch f·l_f/EA (elastic level; 0 below it)
AUX_WORK = 17         # 17 … 23: scratch of the elastic level's statics solve (one row of a 6×7 system)
AUX_SIZE = 24


@njit(cache=True, inline="always")
def rotation_into(a, b, c, R):
    """Fill R (3,3) with Rz(a)·Ry(b)·Rx(c)."""
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    cc, sc = math.cos(c), math.sin(c)
    R[0, 0] = ca * cb
    R[0, 1] = ca * sb * sc - sa * cc
    R[0, 2] = ca * sb * cc + sa * sc
    R[1, 0] = sa * cb
    R[1, 1] = sa * sb * sc + ca * cc
    R[1, 2] = sa * sb * cc - ca * sc
    R[2, 0] = -sb
    R[2, 1] = cb * sc
    R[2, 2] = cb * cc


@njit(cache=True, inline="always")
def _nearest_turn(angle, near):
    """angle + k·2π within [near − π, near + π); the angle itself, unrounded, when it already is."""
    if near - math.pi <= angle < near + math.pi:
        return angle
    return near + ((angle - near + math.pi) % TWO_PI) - math.pi


@njit(cache=True, fastmath=False)
def angles_into(R, near_a, near_c, out):
    """Fill out (3,) with (a, b, c) of R, a and c within π of near_a, near_c; gimbal lock keeps c = near_c."""
    sb = min(1.0, max(-1.0, -R[2, 0]))
    cb = math.hypot(R[0, 0], R[1, 0])
    b = math.atan2(sb, cb)
    if cb < 1e-12:
        c = near_c
        if sb > 0.0:
            a = c - math.atan2(R[0, 1], R[1, 1])
        else:
            a = math.atan2(-R[0, 1], R[1, 1]) - c
    else:
        a = math.atan2(R[1, 0], R[0, 0])
        c = math.atan2(R[2, 1], R[2, 2])
    out[0] = _nearest_turn(a, near_a)
    out[1] = b
    out[2] = _nearest_turn(c, near_c)


@njit(cache=True)
def matrices_kernel(angles, out):
    for k in range(angles.shape[0]):
        rotation_into(angles[k, 0], angles[k, 1], angles[k, 2], out[k])


@njit(cache=True)
def angles_kernel(R, near, out):
    for k in range(R.shape[0]):
        angles_into(R[k], near[k, 0], near[k, 2], out[k])


@njit(cache=True, inline="always")
def _joint_in_base(pose, R, plat, i, p):
    for r in range(3):
        p[r] = pose[r] + R[r, 0] * plat[i, 0] + R[r, 1] * plat[i, 1] + R[r, 2] * plat[i, 2]


@njit(cache=True, inline="always")
def _twist_row(R, plat, i, u, scale, row):
    """row = scale·[u, (R p_i) × u]: d(length)/d[v, ω]."""
    rx = R[0, 0] * plat[i, 0] + R[0, 1] * plat[i, 1] + R[0, 2] * plat[i, 2]
    ry = R[1, 0] * plat[i, 0] + R[1, 1] * plat[i, 1] + R[1, 2] * plat[i, 2]
    rz = R[2, 0] * plat[i, 0] + R[2, 1] * plat[i, 1] + R[2, 2] * plat[i, 2]
    row[0] = scale * u[0]
    row[1] = scale * u[1]
    row[2] = scale * u[2]
    row[3] = scale * (ry * u[2] - rz * u[1])
    row[4] = scale * (rz * u[0] - rx * u[2])
    row[5] = scale * (rx * u[1] - ry * u[0])


@njit(cache=True, inline="always")
def point_to_point_into(pose, R, base, plat, values, J):
    """Point-to-point lengths |t + R·p_i − b_i| (m) into values (6,), their twist Jacobian
    [u_i, (R·p_i) × u_i] into J (6, 6): the ideal level without its band details, what a Newton step
    of forward kinematics on those lengths needs."""
    for i in range(6):
        p0, p1, p2 = plat[i, 0], plat[i, 1], plat[i, 2]
        rx = R[0, 0] * p0 + R[0, 1] * p1 + R[0, 2] * p2
        ry = R[1, 0] * p0 + R[1, 1] * p1 + R[1, 2] * p2
        rz = R[2, 0] * p0 + R[2, 1] * p1 + R[2, 2] * p2
        d0, d1, d2 = pose[0] + rx - base[i, 0], pose[1] + ry - base[i, 1], pose[2] + rz - base[i, 2]
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        u0, u1, u2 = d0 / dist, d1 / dist, d2 / dist
        values[i] = dist
        J[i, 0], J[i, 1], J[i, 2] = u0, u1, u2
        J[i, 3], J[i, 4], J[i, 5] = ry * u2 - rz * u1, rz * u0 - rx * u2, rx * u1 - ry * u0


@njit(cache=True, inline="always")
def wound_length(theta, r0, t):
    """Band length ℓ(θ) = r0·θ + t·θ²/(4π) on a spiral of core radius r0, thickness t (m, rad)."""
    return r0 * theta + t * theta * theta / (4.0 * math.pi)


@njit(cache=True, inline="always")
def wound_angle(length, r0, t):
    """Inverse of wound_length: θ(ℓ) = (2π/t)(√(r0² + tℓ/π) − r0), written to stay exact as t → 0."""
    root = math.sqrt(r0 * r0 + t * length / math.pi)
    # (2π/t)(root − r0) = 2ℓ / (root + r0): same value, no cancellation for small t.
    return 2.0 * length / (root + r0)


@njit(cache=True, inline="always")
def _seat_plane(p, g, i, aux):
    """Drum-plane coordinates of joint p (base frame) for band i: (along hinge, across, unit e).

    The seat swivels about its hinge axis until the drum plane holds p; the swivel (hinge angle,
    rad from the reference direction) goes into aux.
    """
    base, hinge, sref = g[0], g[2], g[3]
    d0, d1, d2 = p[0] - base[i, 0], p[1] - base[i, 1], p[2] - base[i, 2]
    h0, h1, h2 = hinge[i, 0], hinge[i, 1], hinge[i, 2]
    along = d0 * h0 + d1 * h1 + d2 * h2
    w0, w1, w2 = d0 - along * h0, d1 - along * h1, d2 - along * h2
    rho = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    e00, e01, e02 = sref[i, 0], sref[i, 1], sref[i, 2]
    n0, n1, n2 = h1 * e02 - h2 * e01, h2 * e00 - h0 * e02, h0 * e01 - h1 * e00
    aux[AUX_HINGE_ANGLE] = math.atan2(w0 * n0 + w1 * n1 + w2 * n2, w0 * e00 + w1 * e01 + w2 * e02)
    if rho < 1e-12:
        return along, rho, math.nan, math.nan, math.nan
    return along, rho, w0 / rho, w1 / rho, w2 / rho


@njit(cache=True, inline="always")
def drum_departure(p, g, i, theta, aux):
    """Band i wound to drum angle θ (rad) and running to joint p (m, base frame): the full model.

    Fills the hinge and wrap angles, free length, paid-out length, drum angle, radius, departure
    point and band direction into aux, and returns the band's stretch (m)
    G = ℓ(θ) + r·φ_T + l_f − total_length: zero when the band is just taut, positive when stretched.
    NaN where the joint lies on the hinge axis or inside the drum. dG/dθ = r + t·φ_T/2π.
    """
    drum_c = g[4]
    along, rho, ex, ey, ez = _seat_plane(p, g, i, aux)
    qu = along - drum_c[i, 0]
    qv = rho - drum_c[i, 1]
    return departure_in_plane(p, g, i, theta, rho, ex, ey, ez, math.hypot(qu, qv), math.atan2(qv, qu), aux)


@njit(cache=True, inline="always")
def departure_in_plane(p, g, i, theta, rho, ex, ey, ez, D, direction, aux):
    """``drum_departure`` once the seat plane of joint p is known: its distance ρ from the hinge axis,
    unit direction e (base frame) and, in the plane, the joint's distance D (m) and direction (rad)
    from the drum centre; fills aux as ``drum_departure`` does (not the hinge angle) and returns the stretch."""
    base, hinge, drum_c, r0, t, L = g[0], g[2], g[4], g[5][i], g[6][i], g[7][i]
    radius = r0 + t * theta / TWO_PI
    if not (radius < D and radius > 0.0 and rho >= 1e-12):
        return math.nan
    phi = direction - math.acos(radius / D)
    free = math.sqrt(D * D - radius * radius)
    cu = drum_c[i, 0] + radius * math.cos(phi)
    cv = drum_c[i, 1] + radius * math.sin(phi)
    T = aux[AUX_DEPARTURE:AUX_DEPARTURE + 3]
    T[0] = base[i, 0] + cu * hinge[i, 0] + cv * ex
    T[1] = base[i, 1] + cu * hinge[i, 1] + cv * ey
    T[2] = base[i, 2] + cu * hinge[i, 2] + cv * ez
    u = aux[AUX_DIRECTION:AUX_DIRECTION + 3]
    u[0], u[1], u[2] = (p[0] - T[0]) / free, (p[1] - T[1]) / free, (p[2] - T[2]) / free
    aux[AUX_WRAP_ANGLE] = phi
    aux[AUX_FREE_LENGTH] = free
    aux[AUX_PAID_OUT] = free + radius * phi
    aux[AUX_DRUM_ANGLE] = theta
    aux[AUX_RADIUS] = radius
    return wound_length(theta, r0, t) + radius * phi + free - L


@njit(cache=True, inline="always")
def invalid_band(grad, aux):
    """NaN details and gradient for a band without geometry; returns NaN (the motor length)."""
    for k in range(aux.shape[0]):
        aux[k] = math.nan
    for k in range(6):
        grad[k] = math.nan
    return math.nan


@njit(cache=True, inline="always")
def straight_departure(pose, R, g, i, aux, details):
    """Band i running straight from its base joint to the ball joint (the ideal and winding levels).

    Fills the joint, direction, departure point (the base joint), zero wrap and the free and paid-out
    lengths into aux and returns the distance (m). With ``details`` the seat's hinge angle is solved
    too (a Newton step of forward kinematics does not need it).
    """
    base, plat = g[0], g[1]
    p = aux[AUX_JOINT:AUX_JOINT + 3]
    _joint_in_base(pose, R, plat, i, p)
    d0, d1, d2 = p[0] - base[i, 0], p[1] - base[i, 1], p[2] - base[i, 2]
    dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if details:
        _seat_plane(p, g, i, aux)
    aux[AUX_DIRECTION], aux[AUX_DIRECTION + 1], aux[AUX_DIRECTION + 2] = d0 / dist, d1 / dist, d2 / dist
    aux[AUX_DEPARTURE], aux[AUX_DEPARTURE + 1], aux[AUX_DEPARTURE + 2] = base[i, 0], base[i, 1], base[i, 2]
    aux[AUX_WRAP_ANGLE] = 0.0
    aux[AUX_FREE_LENGTH] = dist
    aux[AUX_PAID_OUT] = dist
    return dist


@njit(cache=True, error_model="numpy", inline="always")
def _lengths_at(poses, k, base, plat, out):
    """Pose row k's six point-to-point lengths with the library's sin and cos (any angle)."""
    ca, sa = math.cos(poses[k, 3]), math.sin(poses[k, 3])
    cb, sb = math.cos(poses[k, 4]), math.sin(poses[k, 4])
    cc, sc = math.cos(poses[k, 5]), math.sin(poses[k, 5])
    r00, r01, r02 = ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc
    r10, r11, r12 = sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc
    r20, r21, r22 = -sb, cb * sc, cb * cc
    for i in range(6):
        p0, p1, p2 = plat[i, 0], plat[i, 1], plat[i, 2]
        v0 = poses[k, 0] + r00 * p0 + r01 * p1 + r02 * p2 - base[i, 0]
        v1 = poses[k, 1] + r10 * p0 + r11 * p1 + r12 * p2 - base[i, 1]
        v2 = poses[k, 2] + r20 * p0 + r21 * p1 + r22 * p2 - base[i, 2]
        out[k, i] = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)


# Batch inverse kinematics runs in blocks of IK_BLOCK poses through a scratch array of IK_ROWS rows
# (position 3, rotation 9, lengths 6), one row per quantity, so that every inner loop walks
# contiguous memory with the band constants as scalars: LLVM vectorises them (four poses per AVX2
# instruction), which ``fastmath.sincos`` makes possible. Only FMA contraction is allowed: it
# changes the lengths by an ulp at most, whereas reassociation would undo the sincos reduction's
# exact steps and the no-NaN flags would drop the checks for non-finite values.
IK_BLOCK = 128
IK_ROWS = 18
_IK_FASTMATH = {"contract"}


@njit(cache=True, fastmath=_IK_FASTMATH, error_model="numpy")
def lengths_range(poses, base, plat, out, start, stop, scratch):
    """Point-to-point lengths |t + R·p_i − b_i| (m) of pose rows start … stop − 1 into out, in this
    thread; scratch (IK_ROWS, IK_BLOCK). Returns True if any length came out non-finite (a NaN or
    infinite pose value, or an overflow)."""
    x = poses.reshape(poses.shape[0] * 6)
    y = out.reshape(out.shape[0] * 6)
    w = scratch
    bad = False
    for first in range(start, stop, IK_BLOCK):
        n = min(IK_BLOCK, stop - first)
        xb = x[6 * first:6 * (first + n)]
        yb = y[6 * first:6 * (first + n)]
        # The position in a loop of its own: with it, the rotation loop below does not vectorise.
        for j in range(n):
            w[0, j], w[1, j], w[2, j] = xb[6 * j], xb[6 * j + 1], xb[6 * j + 2]
        huge = False
        for j in range(n):
            a, b, c = xb[6 * j + 3], xb[6 * j + 4], xb[6 * j + 5]
            huge |= (abs(a) > SINCOS_MAX) | (abs(b) > SINCOS_MAX) | (abs(c) > SINCOS_MAX)
            sa, ca = sincos(a)
            sb, cb = sincos(b)
            sc, cc = sincos(c)
            w[3, j], w[4, j], w[5, j] = ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc
            w[6, j], w[7, j], w[8, j] = sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc
            w[9, j], w[10, j], w[11, j] = -sb, cb * sc, cb * cc
        for i in range(6):
            p0, p1, p2 = plat[i, 0], plat[i, 1], plat[i, 2]
            b0, b1, b2 = base[i, 0], base[i, 1], base[i, 2]
            for j in range(n):
                v0 = w[0, j] + w[3, j] * p0 + w[4, j] * p1 + w[5, j] * p2 - b0
                v1 = w[1, j] + w[6, j] * p0 + w[7, j] * p1 + w[8, j] * p2 - b1
                v2 = w[2, j] + w[9, j] * p0 + w[10, j] * p1 + w[11, j] * p2 - b2
                w[12 + i, j] = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        for j in range(n):
            for i in range(6):
                v = w[12 + i, j]
                yb[6 * j + i] = v
                bad |= not (abs(v) < math.inf)
        if huge:
            # Angles beyond the reduction's exact range: those poses again with the library's sin and cos.
            for k in range(first, first + n):
                if abs(poses[k, 3]) > SINCOS_MAX or abs(poses[k, 4]) > SINCOS_MAX or abs(poses[k, 5]) > SINCOS_MAX:
                    _lengths_at(poses, k, base, plat, out)
    return bad


@njit(cache=True, parallel=True, error_model="numpy")
def lengths_kernel(poses, base, plat, out):
    """Point-to-point lengths |t + R p_i − b_i| (m) for each pose row (n, 6) into out (n, 6), on every
    core (``lengths_range`` over chunks of whole blocks). Returns True if any came out non-finite."""
    n = poses.shape[0]
    blocks = (n + IK_BLOCK - 1) // IK_BLOCK
    chunks = min(blocks, 64)
    flags = np.zeros(max(chunks, 1), dtype=np.bool_)
    for c in prange(chunks):
        scratch = np.empty((IK_ROWS, IK_BLOCK))
        flags[c] = lengths_range(poses, base, plat, out, min(n, c * blocks // chunks * IK_BLOCK),
                                 min(n, (c + 1) * blocks // chunks * IK_BLOCK), scratch)
    return flags.any()


@njit(cache=True, error_model="numpy")
def lengths_serial(poses, base, plat, out):
    """``lengths_kernel`` in the calling thread, for batches too small to share out."""
    return lengths_range(poses, base, plat, out, 0, poses.shape[0], np.empty((IK_ROWS, IK_BLOCK)))


@njit(cache=True, inline="always")
def _solve6_columns(M, columns):
    """LU with partial pivoting of M[:, :6], applied to the right-hand sides M[:, 6:columns]; see
    ``solve6_inplace``. ``columns`` is a constant at each call, so each form compiles to fixed loops."""
    pmax = 0.0
    pmin = math.inf
    for col in range(6):
        piv = col
        for r in range(col + 1, 6):
            if abs(M[r, col]) > abs(M[piv, col]):
                piv = r
        if piv != col:
            for c in range(col, columns):
                M[col, c], M[piv, c] = M[piv, c], M[col, c]
        pv = abs(M[col, col])
        pmax = max(pmax, pv)
        pmin = min(pmin, pv)
        if pv == 0.0:
            return 0.0
        inv = 1.0 / M[col, col]
        for r in range(col + 1, 6):
            f = M[r, col] * inv
            if f != 0.0:
                for c in range(col + 1, columns):
                    M[r, c] -= f * M[col, c]
    for rhs in range(6, columns):
        for r in range(5, -1, -1):
            s = M[r, rhs]
            for c in range(r + 1, 6):
                s -= M[r, c] * M[c, rhs]
            M[r, rhs] = s / M[r, r]
    return pmin / pmax


@njit(cache=True, fastmath=False)
def solve6_inplace(M):
    """Solve the 6×6 system held augmented in M (6, 7) = [A | b] in place, by LU with partial pivoting.

    The solution overwrites column 6; columns 0–5 are destroyed. No allocation. Returns
    |smallest pivot| / |largest pivot| (0 where a pivot vanishes, column 6 then undefined).
    """
    return _solve6_columns(M, 7)


@njit(cache=True, fastmath=False)
def solve6_pair_inplace(M):
    """``solve6_inplace`` with two right-hand sides, M (6, 8) = [A | b₁ b₂]: one factorisation, the
    solutions in columns 6 and 7, each equal to its own ``solve6_inplace`` bit for bit."""
    return _solve6_columns(M, 8)


@njit(cache=True, fastmath=False)
def _solve6(A, b, x):
    """Solve A x = b (6×6) into x, A and b kept; returns the pivot ratio of ``solve6_inplace``."""
    M = np.empty((6, 7))
    for r in range(6):
        for c in range(6):
            M[r, c] = A[r, c]
        M[r, 6] = b[r]
    ratio = solve6_inplace(M)
    if ratio > 0.0:
        for r in range(6):
            x[r] = M[r, 6]
    return ratio


@njit(cache=True, inline="always")
def rotation_step(wx, wy, wz):
    """exp([w]×) of a rotation vector w = (wx, wy, wz) (rad, base frame) by Rodrigues' formula, as its
    nine entries row by row. Below 1e-3 rad the series of sin θ/θ and (1 − cos θ)/θ² to θ⁴ is exact
    to rounding (the next terms are θ⁶/5040 and θ⁶/40320) where the closed form would cancel."""
    th2 = wx * wx + wy * wy + wz * wz
    if th2 < 1e-6:
        s = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        c = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        th = math.sqrt(th2)
        s, c = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    return (1.0 - c * (wy * wy + wz * wz), -s * wz + c * wx * wy, s * wy + c * wx * wz,
            s * wz + c * wx * wy, 1.0 - c * (wx * wx + wz * wz), -s * wx + c * wy * wz,
            -s * wy + c * wx * wz, s * wx + c * wy * wz, 1.0 - c * (wx * wx + wy * wy))


@njit(cache=True, inline="always")
def rotate_into(R, step, alpha, out):
    """out = exp([α·δφ]×)·R (3×3), δφ = step[3:6] (rad, base frame), written out; no allocation."""
    d00, d01, d02, d10, d11, d12, d20, d21, d22 = rotation_step(alpha * step[3], alpha * step[4], alpha * step[5])
    for q in range(3):
        x0, x1, x2 = R[0, q], R[1, q], R[2, q]
        out[0, q] = d00 * x0 + d01 * x1 + d02 * x2
        out[1, q] = d10 * x0 + d11 * x1 + d12 * x2
        out[2, q] = d20 * x0 + d21 * x1 + d22 * x2


@njit(cache=True, fastmath=False)
def move_pose_into(pose, step, alpha, out, R, Rn):
    """out = pose moved by alpha·step, step = [δt (m), δφ (rad, base-frame rotation vector)]:
    t + α·δt and R ← exp([α·δφ]×)·R, angles kept within π of the old ones; R, Rn (3, 3) scratch."""
    for r in range(3):
        out[r] = pose[r] + alpha * step[r]
    rotation_into(pose[3], pose[4], pose[5], R)
    rotate_into(R, step, alpha, Rn)
    angles_into(Rn, pose[3], pose[5], out[3:6])

