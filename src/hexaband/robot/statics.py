"""Band tensions from the platform's load: statics and inverse dynamics, the one solver.

Σ f_i·[u_i; r_i × u_i] = [m(s·g − a_c); R·c × m(s·g − a_c) − I·α − ω × I·ω] for the tensions f_i
(N) of the bands along their directions u_i (base frame), the platform's acceleration a, angular
acceleration α and velocity ω (base frame) and the gravity scale s. One singular-pose rule: moment
rows divided by the characteristic length, LU with partial pivoting, NaN tensions (the scalar kernel
returns False) where an entry is not finite or the smallest pivot is below ``SINGULAR_PIVOT_RATIO``
of the largest. Two interfaces, one arithmetic: the numba kernels ``tensions_into``,
``static_tensions_into`` and ``static_and_dynamic_into`` for other numba code (no allocation), and
``band_tensions`` / ``tensions_at`` vectorised over (..., 6). The derivation, the API in full and
what the tests check: docs/model.md, "Statics and dynamics".
"""

from __future__ import annotations

import math

import numpy as np
from .jit import njit
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .arrays import as_batch
from .kernels import solve6_inplace, solve6_pair_inplace

__all__ = ["SINGULAR_PIVOT_RATIO", "PLATFORM_SIZE", "MOTION_SIZE", "pack_platform", "tensions_into",
           "static_tensions_into", "static_and_dynamic_into", "tensions_kernel", "band_tensions", "tensions_at"]

SINGULAR_PIVOT_RATIO = 1e-12   # smallest / largest LU pivot of the scaled system below which a pose is singular

# Layout of the packed platform vector (``pack_platform``).
PLATFORM_MASS = 0        # kg, platform with payload
PLATFORM_COM = 1         # 1, 2, 3: centre of mass, m, platform frame
PLATFORM_GRAVITY = 4     # 4, 5, 6: gravity, m/s², base frame
PLATFORM_INERTIA = 7     # 7 … 15: inertia about the centre of mass, kg·m², platform axes, row-major
PLATFORM_LENGTH = 16     # m, characteristic length that scales the moment rows
PLATFORM_SIZE = 17

# Layout of the motion vector: base frame, platform origin.
MOTION_ACCELERATION = 0  # 0, 1, 2: a, m/s²
MOTION_ALPHA = 3         # 3, 4, 5: α, rad/s²
MOTION_OMEGA = 6         # 6, 7, 8: ω, rad/s
MOTION_SIZE = 9


def pack_platform(robot, payload_mass: float = 0.0, payload_centre: ArrayLike | None = None,
                  payload_inertia: ArrayLike | None = None) -> NDArray[np.float64]:
    """The platform's load as the (PLATFORM_SIZE,) vector the kernels take.

    Parameters
    ----------
    robot : Robot
        Its ``mass``, ``centre_of_mass``, ``inertia`` (the robot file's platform, payload included
        there), ``gravity`` and ``characteristic_length``.
    payload_mass : float, optional
        kg, an extra load carried on top of the robot file's platform (default none).
    payload_centre : array-like (3,), optional
        m, its centre of mass, platform frame (default the platform origin).
    payload_inertia : array-like (3, 3), optional
        kg·m², its inertia about its own centre of mass, platform axes (default a point mass).

    Returns
    -------
    ndarray (PLATFORM_SIZE,)
        Combined mass, centre of mass and inertia about the combined centre (parallel-axis theorem),
        gravity and the characteristic length.
    """
    m0, c0, I0 = robot.mass, np.asarray(robot.centre_of_mass, float), np.asarray(robot.inertia, float)
    mp = float(payload_mass)
    cp = np.zeros(3) if payload_centre is None else np.asarray(payload_centre, dtype=np.float64)
    Ip = np.zeros((3, 3)) if payload_inertia is None else np.asarray(payload_inertia, dtype=np.float64)
    if not (math.isfinite(mp) and mp >= 0.0):
        raise InputError(f"payload_mass: {payload_mass!r} kg; give a finite mass ≥ 0")
    if cp.shape != (3,) or not np.all(np.isfinite(cp)):
        raise InputError(f"payload_centre: {np.shape(payload_centre)} {payload_centre!r}; give 3 finite values in m")
    if Ip.shape != (3, 3) or not np.all(np.isfinite(Ip)) or not np.allclose(Ip, Ip.T):
        raise InputError(f"payload_inertia: {payload_inertia!r}; give a finite symmetric 3×3 matrix in kg·m²")
    m = m0 + mp
    c = (m0 * c0 + mp * cp) / m

    def shifted(inertia: NDArray[np.float64], mass: float, d: NDArray[np.float64]) -> NDArray[np.float64]:
        return inertia + mass * (d @ d * np.eye(3) - np.outer(d, d))

    inertia = shifted(I0, m0, c0 - c) + shifted(Ip, mp, cp - c)
    out = np.empty(PLATFORM_SIZE)
    out[PLATFORM_MASS] = m
    out[PLATFORM_COM:PLATFORM_COM + 3] = c
    out[PLATFORM_GRAVITY:PLATFORM_GRAVITY + 3] = robot.gravity
    out[PLATFORM_INERTIA:PLATFORM_INERTIA + 9] = inertia.ravel()
    out[PLATFORM_LENGTH] = robot.characteristic_length
    return out


@njit(cache=True, fastmath=False)
def _rotation(a, b, c):
    """The nine entries of Rz(a)·Ry(b)·Rx(c), row-major."""
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    cc, sc = math.cos(c), math.sin(c)
    return (ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc,
            sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc,
            -sb, cb * sc, cb * cc)


@njit(cache=True, fastmath=False)
def tensions_into(pose, directions, joints, platform, motion, gravity_scale, work, f):
    """Band tensions (N) that give the platform its motion at a pose, into f (6,).

    Parameters
    ----------
    pose : float64 (6,)
        [x, y, z, a, b, c], m and rad.
    directions, joints : float64 (6, 3)
        Unit band directions (departure point → ball joint) and ball-joint centres (m), base frame:
        the ``AUX_DIRECTION`` and ``AUX_JOINT`` columns of the transmission kernels' band details.
    platform : float64 (PLATFORM_SIZE,)
        ``pack_platform(robot)``.
    motion : float64 (MOTION_SIZE,)
        [a (m/s²), α (rad/s²), ω (rad/s)] of the platform origin, base frame; zeros for statics.
    gravity_scale : float
        1.0 with the weight, 0.0 for the inertial part alone.
    work : float64 (6, 7)
        Scratch, overwritten.
    f : float64 (6,)
        Out: tensions, N; NaN at a singular pose.

    Returns
    -------
    bool
        False at a singular pose or without band geometry (see the module's singular-pose rule).
    """
    return _solve(pose, directions, joints, platform, motion[0], motion[1], motion[2], motion[3], motion[4],
                  motion[5], motion[6], motion[7], motion[8], gravity_scale, work, f)


@njit(cache=True, fastmath=False)
def static_tensions_into(pose, directions, joints, platform, work, f):
    """``tensions_into`` at rest with the weight: the tensions that hold the platform still (N, into f)."""
    return _solve(pose, directions, joints, platform, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, work, f)


@njit(cache=True, inline="always")
def _system_into(pose, directions, joints, inv_len, work):
    """Columns 0–5 of the scaled system: band i's wrench [u_i; r_i × u_i / L]. False if not finite."""
    finite = True
    for i in range(6):
        u0, u1, u2 = directions[i, 0], directions[i, 1], directions[i, 2]
        p0, p1, p2 = joints[i, 0] - pose[0], joints[i, 1] - pose[1], joints[i, 2] - pose[2]
        work[0, i] = u0
        work[1, i] = u1
        work[2, i] = u2
        work[3, i] = (p1 * u2 - p2 * u1) * inv_len
        work[4, i] = (p2 * u0 - p0 * u2) * inv_len
        work[5, i] = (p0 * u1 - p1 * u0) * inv_len
        finite = finite and math.isfinite(u0 + u1 + u2 + p0 + p1 + p2)
    return finite


@njit(cache=True, inline="always")
def _load_into(rot, platform, a0, a1, a2, al0, al1, al2, w0, w1, w2, s, inv_len, work, column):
    """The load side of the system, [m(s·g − a_c); (R·c × m(s·g − a_c) − I·α − ω × I·ω) / L], into
    work[:, column]; ``rot`` the nine entries of R, row-major."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    c0, c1, c2 = platform[PLATFORM_COM], platform[PLATFORM_COM + 1], platform[PLATFORM_COM + 2]
    rc0 = r00 * c0 + r01 * c1 + r02 * c2
    rc1 = r10 * c0 + r11 * c1 + r12 * c2
    rc2 = r20 * c0 + r21 * c1 + r22 * c2
    # a_c = a + α × Rc + ω × (ω × Rc)
    v0, v1, v2 = w1 * rc2 - w2 * rc1, w2 * rc0 - w0 * rc2, w0 * rc1 - w1 * rc0
    ac0 = a0 + al1 * rc2 - al2 * rc1 + w1 * v2 - w2 * v1
    ac1 = a1 + al2 * rc0 - al0 * rc2 + w2 * v0 - w0 * v2
    ac2 = a2 + al0 * rc1 - al1 * rc0 + w0 * v1 - w1 * v0
    m = platform[PLATFORM_MASS]
    l0 = m * (s * platform[PLATFORM_GRAVITY] - ac0)
    l1 = m * (s * platform[PLATFORM_GRAVITY + 1] - ac1)
    l2 = m * (s * platform[PLATFORM_GRAVITY + 2] - ac2)
    # I·α + ω × I·ω with I = R·I_c·Rᵀ, evaluated in platform axes: R·(I_c·(Rᵀα)) and R·(I_c·(Rᵀω)).
    I = platform[PLATFORM_INERTIA:PLATFORM_INERTIA + 9]
    ab0 = r00 * al0 + r10 * al1 + r20 * al2
    ab1 = r01 * al0 + r11 * al1 + r21 * al2
    ab2 = r02 * al0 + r12 * al1 + r22 * al2
    wb0 = r00 * w0 + r10 * w1 + r20 * w2
    wb1 = r01 * w0 + r11 * w1 + r21 * w2
    wb2 = r02 * w0 + r12 * w1 + r22 * w2
    ha0 = I[0] * ab0 + I[1] * ab1 + I[2] * ab2
    ha1 = I[3] * ab0 + I[4] * ab1 + I[5] * ab2
    ha2 = I[6] * ab0 + I[7] * ab1 + I[8] * ab2
    hw0 = I[0] * wb0 + I[1] * wb1 + I[2] * wb2
    hw1 = I[3] * wb0 + I[4] * wb1 + I[5] * wb2
    hw2 = I[6] * wb0 + I[7] * wb1 + I[8] * wb2
    Ia0 = r00 * ha0 + r01 * ha1 + r02 * ha2
    Ia1 = r10 * ha0 + r11 * ha1 + r12 * ha2
    Ia2 = r20 * ha0 + r21 * ha1 + r22 * ha2
    Iw0 = r00 * hw0 + r01 * hw1 + r02 * hw2
    Iw1 = r10 * hw0 + r11 * hw1 + r12 * hw2
    Iw2 = r20 * hw0 + r21 * hw1 + r22 * hw2
    sp0 = Ia0 + w1 * Iw2 - w2 * Iw1
    sp1 = Ia1 + w2 * Iw0 - w0 * Iw2
    sp2 = Ia2 + w0 * Iw1 - w1 * Iw0
    work[0, column] = l0
    work[1, column] = l1
    work[2, column] = l2
    work[3, column] = (rc1 * l2 - rc2 * l1 - sp0) * inv_len
    work[4, column] = (rc2 * l0 - rc0 * l2 - sp1) * inv_len
    work[5, column] = (rc0 * l1 - rc1 * l0 - sp2) * inv_len


@njit(cache=True, fastmath=False)
def _solve(pose, directions, joints, platform, a0, a1, a2, al0, al1, al2, w0, w1, w2, s, work, f):
    """``tensions_into`` with the motion as scalars: a (a0–a2), α (al0–al2), ω (w0–w2), gravity scale s."""
    inv_len = 1.0 / platform[PLATFORM_LENGTH]
    finite = _system_into(pose, directions, joints, inv_len, work)
    _load_into(_rotation(pose[3], pose[4], pose[5]), platform, a0, a1, a2, al0, al1, al2, w0, w1, w2, s, inv_len,
               work, 6)
    if finite and solve6_inplace(work) >= SINGULAR_PIVOT_RATIO:
        for i in range(6):
            f[i] = work[i, 6]
        return True
    for i in range(6):
        f[i] = math.nan
    return False


@njit(cache=True, fastmath=False)
def static_and_dynamic_into(pose, directions, joints, platform, motion, work, static, dynamic):
    """``static_tensions_into`` into static and ``tensions_into(..., motion, 0.0, ...)`` into dynamic
    (N, (6,) each) from one factorisation of the system; work (6, 8) scratch. Each equals its own
    solve bit for bit. Returns False (both NaN) at a singular pose."""
    inv_len = 1.0 / platform[PLATFORM_LENGTH]
    finite = _system_into(pose, directions, joints, inv_len, work)
    rot = _rotation(pose[3], pose[4], pose[5])
    _load_into(rot, platform, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, inv_len, work, 6)
    _load_into(rot, platform, motion[0], motion[1], motion[2], motion[3], motion[4], motion[5], motion[6], motion[7],
               motion[8], 0.0, inv_len, work, 7)
    if finite and solve6_pair_inplace(work) >= SINGULAR_PIVOT_RATIO:
        for i in range(6):
            static[i] = work[i, 6]
            dynamic[i] = work[i, 7]
        return True
    for i in range(6):
        static[i] = dynamic[i] = math.nan
    return False


@njit(cache=True)
def tensions_kernel(poses, directions, joints, platform, motions, gravity_scale, out):
    """``tensions_into`` for each row: poses (n, 6), directions and joints (n, 6, 3), motions (n, 9)
    (or (1, 9), shared), tensions into out (n, 6)."""
    work = np.empty((6, 7))
    shared = motions.shape[0] == 1
    for k in range(poses.shape[0]):
        tensions_into(poses[k], directions[k], joints[k], platform, motions[0 if shared else k],
                      gravity_scale, work, out[k])


def band_tensions(robot, poses: ArrayLike, directions: ArrayLike, joints: ArrayLike,
                  accelerations: ArrayLike | None = None, velocities: ArrayLike | None = None,
                  gravity_scale: float = 1.0, platform: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Band tensions (N, (..., 6)) at poses with known band geometry.

    Parameters
    ----------
    robot : Robot
    poses : array-like (..., 6)
        m and rad.
    directions, joints : array-like (..., 6, 3)
        Band directions and ball joints (``Transmission.bands``: ``direction``, ``joint``), base frame.
    accelerations : array-like (..., 6), optional
        Twist acceleration [a (m/s², platform origin), α (rad/s²)], base frame; default at rest.
    velocities : array-like (..., 6), optional
        Twist [v (m/s), ω (rad/s)], base frame; only ω enters (centripetal, gyroscopic). Default 0.
    gravity_scale : float
        1.0 carries the weight; 0.0 gives the part the motion adds.
    platform : ndarray (PLATFORM_SIZE,), optional
        ``pack_platform(robot, ...)`` for a payload; default the robot file's platform.

    Returns
    -------
    ndarray (..., 6)
        N; NaN at singular poses (the module's rule).
    """
    poses = as_batch(poses, "poses", unit="m and rad")
    shape = poses.shape[:-1]
    u = np.broadcast_to(np.asarray(directions, dtype=np.float64), shape + (6, 3))
    p = np.broadcast_to(np.asarray(joints, dtype=np.float64), shape + (6, 3))
    motion = np.zeros(shape + (MOTION_SIZE,))
    if accelerations is not None:
        motion[..., :6] = as_batch(accelerations, "accelerations", unit="m/s² and rad/s²")
    if velocities is not None:
        motion[..., MOTION_OMEGA:] = as_batch(velocities, "velocities", unit="m/s and rad/s")[..., 3:]
    flat = np.ascontiguousarray(poses.reshape(-1, 6))
    out = np.empty_like(flat)
    tensions_kernel(flat, np.ascontiguousarray(u.reshape(-1, 6, 3)), np.ascontiguousarray(p.reshape(-1, 6, 3)),
                    pack_platform(robot) if platform is None else platform,
                    np.ascontiguousarray(motion.reshape(-1, MOTION_SIZE)), float(gravity_scale), out)
    return out.reshape(shape + (6,))


def tensions_at(robot, poses: ArrayLike, accelerations: ArrayLike | None = None,
                velocities: ArrayLike | None = None, gravity_scale: float = 1.0,
                platform: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Band tensions (N, (..., 6)) at poses, band geometry from the full transmission model.

    See ``band_tensions`` for the parameters; the statics of every level uses the full model's band
    directions (the levels differ by micrometres in the motor coordinate, not in the directions).
    """
    poses = as_batch(poses, "poses", unit="m and rad")
    state = robot.transmission("full").bands(poses)
    return band_tensions(robot, poses, state.direction, state.joint, accelerations, velocities,
                         gravity_scale, platform)
