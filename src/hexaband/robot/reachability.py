"""Reachability: which constraints a pose breaks, by name, with the measured values.

Constraints (names are stable; per band unless noted):

``geometry``        the band has no solution: joint on the hinge axis or inside the drum
``band_exhausted``  the drum would run empty (negative wound angle)
``free_length``     free band length outside [min, max]
``hinge_range``     seat swivel about the hinge axis outside the hinge range
``ball_cone``       band outside its ball joint's cone
``band_clearance``  two free bands closer than the clearance (per pose)
``conditioning``    scaled Jacobian's condition number above the limit (per pose)
``band_force``      static band tension under gravity outside [f_min, f_max]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import combinations
from typing import TYPE_CHECKING, Callable, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import UnreachablePoseError
from . import kernels as K
from .arrays import as_batch
from .conditioning import conditioning_of
from .jit import ROUNDING_FASTMATH, njit
from .statics import band_tensions, static_tensions_into

if TYPE_CHECKING:
    from .model import Robot

__all__ = ["CheckResult", "check", "CONSTRAINTS", "condition_numbers", "CONDITION_RECHECK",
           "CONDITION_SINGULAR", "segment_distances", "static_band_forces", "require_reachable",
           "require_reachable_line", "LINE_SAMPLES", "CheckSpec", "CheckArrays", "CheckScratch", "check_spec",
           "check_arrays", "check_scratch", "check_pose_into", "check_result", "twist_jacobians"]

LINE_SAMPLES = 41   # poses checked along a straight move, ends included
# A condition number within CONDITION_RECHECK (relative) of the robot's limit, above CONDITION_SINGULAR
# or not finite is taken from numpy's SVD (``conditioning.conditioning_of``, the reference) rather than the
# check's Jacobi rotations, which agree with it to about 1e-16·cond relative: the verdict is then the
# reference's, and so are the values of near-singular poses (inf where the reference finds a zero).
CONDITION_RECHECK = 1e-9
CONDITION_SINGULAR = 1e10

CONSTRAINTS = ("geometry", "band_exhausted", "free_length", "hinge_range", "ball_cone",
               "band_clearance", "conditioning", "band_force")
PAIRS = np.array(list(combinations(range(6), 2)))


@dataclass(frozen=True)
class CheckResult:
    """Reachability of a batch of poses.

    Attributes
    ----------
    ok : ndarray of bool, shape (...), or bool for one pose
        True where no constraint is broken.
    violations : dict of name -> ndarray of bool
        Shape (..., 6) for per-band constraints, (...) for per-pose ones.
    values : dict of name -> ndarray
        What was measured, SI: ``free_length`` (..., 6) m, ``hinge_angle`` (..., 6) rad,
        ``cone_angle`` (..., 6) rad, ``drum_angle`` (..., 6) rad, ``clearance`` (...) m,
        ``closest_pair`` (..., 2) band indices, ``condition_number`` (...),
        ``band_force`` (..., 6) N.
    """

    ok: NDArray[np.bool_] | bool
    violations: dict[str, NDArray[np.bool_]]
    values: dict[str, NDArray[np.float64]]
    robot: "Robot" = field(repr=False)

    def violated(self, index: tuple[int, ...] | int = ()) -> list[str]:
        """Names of the constraints broken at one pose (``index`` into the batch)."""
        return [name for name in CONSTRAINTS if np.any(self.violations[name][index])]

    def reasons(self, index: tuple[int, ...] | int = ()) -> list[str]:
        """Sentences for people, one per broken constraint and band (mm, degrees, N)."""
        v, val, r = self.violations, self.values, self.robot
        out: list[str] = []

        def bands(name: str) -> list[int]:
            return [int(i) for i in np.flatnonzero(v[name][index])]

        for i in bands("geometry"):
            out.append(f"geometry: band {i + 1} has no solution (ball joint on the hinge axis or inside the drum)")
        for i in bands("band_exhausted"):
            out.append(f"band_exhausted: band {i + 1} needs more band than the drum holds "
                       f"(wound angle {np.degrees(val['drum_angle'][index][i]):.1f} deg < 0)")
        for i in bands("free_length"):
            lo, hi = r.free_length_limits[i] * 1e3
            out.append(f"free_length: band {i + 1} is {val['free_length'][index][i] * 1e3:.2f} mm, "
                       f"allowed [{lo:.2f}, {hi:.2f}] mm")
        for i in bands("hinge_range"):
            lo, hi = np.degrees(r.hinge_range)
            out.append(f"hinge_range: band {i + 1} seat swivel {np.degrees(val['hinge_angle'][index][i]):.2f} deg, "
                       f"allowed [{lo:.2f}, {hi:.2f}] deg")
        for i in bands("ball_cone"):
            out.append(f"ball_cone: band {i + 1} is {np.degrees(val['cone_angle'][index][i]):.2f} deg off its "
                       f"ball-joint axis, allowed {np.degrees(r.ball_cone_half_angle):.2f} deg")
        if np.any(v["band_clearance"][index]):
            a, b = val["closest_pair"][index]
            out.append(f"band_clearance: bands {a + 1} and {b + 1} are {val['clearance'][index] * 1e3:.2f} mm apart, "
                       f"allowed at least {r.band_clearance * 1e3:.2f} mm")
        if np.any(v["conditioning"][index]):
            out.append(f"conditioning: condition number {val['condition_number'][index]:.4g}, "
                       f"allowed at most {r.condition_max:.4g} (near a singularity)")
        for i in bands("band_force"):
            lo, hi = r.force_limits[i]
            # Four significant digits: a tension just under f_min must not read as f_min itself.
            out.append(f"band_force: band {i + 1} static tension {val['band_force'][index][i]:.4g} N, "
                       f"allowed [{lo:.4g}, {hi:.4g}] N")
        return out


def segment_distances(p0: NDArray, p1: NDArray, q0: NDArray, q1: NDArray) -> NDArray[np.float64]:
    """Shortest distances between segments p0–p1 and q0–q1, points of shape (..., 3), m.

    Closest points of two segments (clamped parameters), vectorised over leading dimensions; NaN
    where a point is not finite.
    """
    p0, p1, q0, q1 = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (p0, p1, q0, q1)))
    flat = [np.ascontiguousarray(x.reshape(-1, 3)) for x in (p0, p1, q0, q1)]
    out = np.empty(flat[0].shape[0])
    _segment_distances_kernel(*flat, out)
    return out.reshape(p0.shape[:-1])


@njit(cache=True, inline="always")
def _clip01(x):
    """x clipped to [0, 1]; NaN stays NaN."""
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@njit(cache=True, error_model="numpy", inline="always")
def _segment_distance(p0, p1, q0, q1):
    """Shortest distance (m) between segments p0–p1 and q0–q1 (3,): the closest points' parameters
    s on the first and t on the second, clamped to the segments."""
    d10, d11, d12 = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    d20, d21, d22 = q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]
    w0, w1, w2 = p0[0] - q0[0], p0[1] - q0[1], p0[2] - q0[2]
    a = d10 * d10 + d11 * d11 + d12 * d12
    e = d20 * d20 + d21 * d21 + d22 * d22
    b = d10 * d20 + d11 * d21 + d12 * d22
    c = d10 * w0 + d11 * w1 + d12 * w2
    f = d20 * w0 + d21 * w1 + d22 * w2
    denom = a * e - b * b
    s = _clip01((b * f - c * e) / denom) if denom > 1e-18 * a * e else 0.0
    t = (b * s + f) / e
    t_clamped = _clip01(t)
    if t != t_clamped:
        s = _clip01((b * t_clamped - c) / a)
    x0 = p0[0] + s * d10 - (q0[0] + t_clamped * d20)
    x1 = p0[1] + s * d11 - (q0[1] + t_clamped * d21)
    x2 = p0[2] + s * d12 - (q0[2] + t_clamped * d22)
    return math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)


@njit(cache=True, error_model="numpy")
def _segment_distances_kernel(p0, p1, q0, q1, out):
    for k in range(out.shape[0]):
        out[k] = _segment_distance(p0[k], p1[k], q0[k], q1[k])


def static_band_forces(robot: "Robot", poses: NDArray, directions: NDArray, joints: NDArray) -> NDArray[np.float64]:
    """Band tensions (N, (..., 6)) that hold the platform still under gravity: ``statics.band_tensions``
    at rest, for band directions and joints (..., 6, 3) already solved; NaN at singular poses."""
    return band_tensions(robot, poses, directions, joints, platform=robot.kernel_geometry()[-1])


# Along a trajectory neighbouring samples' Jacobians differ little: the rotation V that orthogonalised
# one sample's columns nearly does the next's, so a sample starts from B·V (B its scaled Jacobian,
# the same singular values) and needs a sweep or two where a cold start takes six to eight (2.1 →
# 1.6 µs per pose on the demo circle, equal to the cold values to 1e-14). V starts afresh every
# WARM_RESTART samples, so that its rounding cannot build up.
WARM_RESTART = 64
CHECK_CHUNK = 1 << 16     # poses ``check`` takes at a time (a multiple of WARM_RESTART)
JACOBI_MAX_SWEEPS = 60


# A pair of columns counts as orthogonal when |γ| ≤ JACOBI_ORTHOGONAL·√(αβ) (α, β their squared norms,
# γ their dot product). Once every other pair's remaining rotation is small against the gap of its
# squared norms, the rotations left would move each squared norm by γ²/(α − β) and by terms of order
# |γ|³/(α − β)²: with the latter below JACOBI_CUBIC·α the sweeps stop and the squared norms take
# the second-order correction instead (a warm start then needs one sweep instead of two and a
# check; the values agree with the full sweeps to rounding).
JACOBI_ORTHOGONAL = 1e-15
JACOBI_CUBIC = 1e-16


@njit(cache=True, error_model="numpy", inline="always")
def _jacobi_condition(Bt, At, V, G, warm, along):
    """Condition number s_max/s_min of the 6×6 matrix whose columns are the rows of Bt (6, 6):
    one-sided Jacobi rotations (Hestenes) orthogonalise the columns of A = B·V (V the identity
    unless ``warm``; At holds A's columns as rows) until every pair is orthogonal to rounding, or
    near enough for the second-order correction (see JACOBI_CUBIC); the singular values are then
    the column norms. ``along``: the rotations are accumulated into V for the next sample. G (6, 6)
    scratch: the Gram matrix AᵀA of each sweep's start. inf where a column norm is 0."""
    if warm:
        for c in range(6):
            for r in range(6):
                At[c, r] = (V[0, c] * Bt[0, r] + V[1, c] * Bt[1, r] + V[2, c] * Bt[2, r]
                            + V[3, c] * Bt[3, r] + V[4, c] * Bt[4, r] + V[5, c] * Bt[5, r])
    else:
        for c in range(6):
            for r in range(6):
                At[c, r] = Bt[c, r]
                V[r, c] = 1.0 if r == c else 0.0
    for _ in range(JACOBI_MAX_SWEEPS):
        for p in range(6):
            for q in range(p, 6):
                G[p, q] = G[q, p] = (At[p, 0] * At[q, 0] + At[p, 1] * At[q, 1] + At[p, 2] * At[q, 2]
                                     + At[p, 3] * At[q, 3] + At[p, 4] * At[q, 4] + At[p, 5] * At[q, 5])
        orthogonal, corrected = True, True
        for p in range(5):
            for q in range(p + 1, 6):
                gamma, alpha, beta = G[p, q], G[p, p], G[q, q]
                if abs(gamma) <= JACOBI_ORTHOGONAL * math.sqrt(alpha * beta):
                    G[p, q] = G[q, p] = 0.0
                    continue
                orthogonal = False
                gap = alpha - beta
                corrected = corrected and abs(gamma) ** 3 <= JACOBI_CUBIC * min(alpha, beta) * gap * gap
        if orthogonal or corrected:
            largest, smallest = 0.0, math.inf
            for p in range(6):
                value = G[p, p]
                if not orthogonal:
                    for q in range(6):
                        if q != p and G[p, q] != 0.0:
                            value += G[p, q] * G[p, q] / (G[p, p] - G[q, q])
                largest, smallest = max(largest, value), min(smallest, value)
            if orthogonal or smallest > 0.0:
                return math.sqrt(largest) / math.sqrt(smallest) if smallest > 0.0 else math.inf
        for p in range(5):
            for q in range(p + 1, 6):
                if p == 0 and q == 1:   # the sweep's first pair: its columns are still the Gram matrix's
                    gamma, alpha, beta = G[0, 1], G[0, 0], G[1, 1]
                else:
                    alpha = At[p, 0] ** 2 + At[p, 1] ** 2 + At[p, 2] ** 2 + At[p, 3] ** 2 + At[p, 4] ** 2 + At[p, 5] ** 2
                    beta = At[q, 0] ** 2 + At[q, 1] ** 2 + At[q, 2] ** 2 + At[q, 3] ** 2 + At[q, 4] ** 2 + At[q, 5] ** 2
                    gamma = (At[p, 0] * At[q, 0] + At[p, 1] * At[q, 1] + At[p, 2] * At[q, 2]
                             + At[p, 3] * At[q, 3] + At[p, 4] * At[q, 4] + At[p, 5] * At[q, 5])
                if abs(gamma) <= JACOBI_ORTHOGONAL * math.sqrt(alpha * beta):
                    continue
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cos = 1.0 / math.sqrt(1.0 + t * t)
                sin = cos * t
                for r in range(6):
                    ap, aq = At[p, r], At[q, r]
                    At[p, r] = cos * ap - sin * aq
                    At[q, r] = sin * ap + cos * aq
                if along:
                    for r in range(6):
                        vp, vq = V[r, p], V[r, q]
                        V[r, p] = cos * vp - sin * vq
                        V[r, q] = sin * vp + cos * vq
    largest, smallest = 0.0, math.inf
    for c in range(6):
        norm = math.sqrt(At[c, 0] ** 2 + At[c, 1] ** 2 + At[c, 2] ** 2 + At[c, 3] ** 2 + At[c, 4] ** 2 + At[c, 5] ** 2)
        largest, smallest = max(largest, norm), min(smallest, norm)
    return largest / smallest if smallest > 0.0 else math.inf


@njit(cache=True, error_model="numpy")
def _condition_numbers(J, length, along, out):
    """Condition number s_max/s_min of each twist Jacobian J (n, 6, 6) with its angular columns
    divided by ``length`` (m), into out (n,), by ``_jacobi_condition``. ``along``: the Jacobians are
    consecutive samples of a trajectory (warm starts, see WARM_RESTART). NaN where an entry is not
    finite."""
    Bt, At, V, G = np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6))
    warm = False
    for k in range(J.shape[0]):
        finite = True
        for r in range(6):
            for c in range(6):
                Bt[c, r] = J[k, r, c] / length if c >= 3 else J[k, r, c]
                finite = finite and math.isfinite(Bt[c, r])
        if not finite:
            out[k] = math.nan
            warm = False
            continue
        out[k] = _jacobi_condition(Bt, At, V, G, warm and k % WARM_RESTART != 0, along)
        warm = along


@njit(cache=True, error_model="numpy", inline="always")
def _twist_of_band(pose, aux, i):
    """Band i's row of the geometric twist Jacobian [u, (p − t) × u] at a pose with band details aux
    (6, AUX_SIZE): direction u and the moment arm of the joint p about the platform origin t."""
    u0, u1, u2 = aux[i, K.AUX_DIRECTION], aux[i, K.AUX_DIRECTION + 1], aux[i, K.AUX_DIRECTION + 2]
    a0, a1, a2 = aux[i, K.AUX_JOINT] - pose[0], aux[i, K.AUX_JOINT + 1] - pose[1], aux[i, K.AUX_JOINT + 2] - pose[2]
    return u0, u1, u2, a1 * u2 - a2 * u1, a2 * u0 - a0 * u2, a0 * u1 - a1 * u0


@njit(cache=True, error_model="numpy")
def _twist_jacobians(poses, aux, J):
    """``_twist_of_band`` of each band at each pose (n, 6) with band details aux (n, 6, AUX_SIZE), into J (n, 6, 6)."""
    for k in range(poses.shape[0]):
        for i in range(6):
            J[k, i, 0], J[k, i, 1], J[k, i, 2], J[k, i, 3], J[k, i, 4], J[k, i, 5] = _twist_of_band(poses[k], aux[k], i)


# Rows of the check kernel's flags: per band (``BAND_FLAGS``) and per pose (``POSE_FLAGS``), named as
# in CONSTRAINTS.
BAND_FLAGS = ("geometry", "band_exhausted", "free_length", "hinge_range", "ball_cone", "band_force")
POSE_FLAGS = ("band_clearance", "conditioning")


class CheckSpec(NamedTuple):
    """What ``check_pose_into`` checks against: the robot's ball-joint axes (6, 3), the band pairs
    (15, 2), the packed platform (``statics.pack_platform``), [hinge min, hinge max (rad), cone half
    angle (rad), band clearance (m), condition max, characteristic length (m)], the free-length and
    force limits (6, 2) m and N."""

    ball_axes: NDArray[np.float64]
    pairs: NDArray[np.int64]
    platform: NDArray[np.float64]
    limits: NDArray[np.float64]
    free_limits: NDArray[np.float64]
    force_limits: NDArray[np.float64]


class CheckArrays(NamedTuple):
    """``check_pose_into``'s results for n poses: static tensions (n, 6) N (an input where the caller
    solved them), the band details it reports (free length m, hinge angle rad, drum angle rad; (n, 6)
    each), cone angles (n, 6) rad, the closest pair's clearance (n,) m and index into PAIRS (n,), the
    condition number (n,), the flags (``BAND_FLAGS`` (6, n, 6), ``POSE_FLAGS`` (2, n)), where the
    reference must decide the condition number (n,) and ok (n,)."""

    forces: NDArray[np.float64]
    free: NDArray[np.float64]
    hinge: NDArray[np.float64]
    drum: NDArray[np.float64]
    cone: NDArray[np.float64]
    clearance: NDArray[np.float64]
    closest: NDArray[np.int64]
    cond: NDArray[np.float64]
    band_flags: NDArray[np.bool_]
    pose_flags: NDArray[np.bool_]
    recheck: NDArray[np.bool_]
    ok: NDArray[np.bool_]


class CheckScratch(NamedTuple):
    """Scratch of ``check_pose_into``: the rotation (3, 3), the Jacobi rotations' Bt, At, V and G
    (6, 6 each), the statics' system (6, 7) and the bands' directions and joints (6, 3 each)."""

    R: NDArray[np.float64]
    Bt: NDArray[np.float64]
    At: NDArray[np.float64]
    V: NDArray[np.float64]
    G: NDArray[np.float64]
    work: NDArray[np.float64]
    directions: NDArray[np.float64]
    joints: NDArray[np.float64]


def check_spec(robot: "Robot") -> CheckSpec:
    """The robot's ``CheckSpec``."""
    limits = np.array([robot.hinge_range[0], robot.hinge_range[1], robot.ball_cone_half_angle, robot.band_clearance,
                       robot.condition_max, robot.characteristic_length], dtype=np.float64)
    return CheckSpec(robot.ball_axes, PAIRS, robot.kernel_geometry()[-1], limits, robot.free_length_limits,
                     robot.force_limits)


def check_arrays(n: int, forces: NDArray[np.float64] | None = None) -> CheckArrays:
    """Empty ``CheckArrays`` for n poses (``forces``: the static tensions (n, 6) already solved)."""
    def bands() -> NDArray[np.float64]:
        return np.empty((n, 6))

    return CheckArrays(bands() if forces is None else np.ascontiguousarray(forces, dtype=np.float64).reshape(n, 6),
                       bands(), bands(), bands(), bands(), np.empty(n), np.empty(n, dtype=np.int64), np.empty(n),
                       np.empty((len(BAND_FLAGS), n, 6), dtype=bool), np.empty((len(POSE_FLAGS), n), dtype=bool),
                       np.empty(n, dtype=bool), np.empty(n, dtype=bool))


def check_scratch() -> CheckScratch:
    return CheckScratch(np.empty((3, 3)), *(np.empty((6, 6)) for _ in range(4)), np.empty((6, 7)), np.empty((6, 3)),
                        np.empty((6, 3)))


@njit(cache=True, error_model="numpy", inline="always")
def check_pose_into(k, pose, aux, spec, out, s, forces_given, along, warm):
    """Every constraint of ``check`` at pose k (6,) with its band details aux (6, AUX_SIZE), into row k
    of ``out`` (``CheckArrays``; the static tensions solved here unless ``forces_given``): the cone
    angles, the closest pair of free bands, the condition number of the scaled twist Jacobian
    (``_jacobi_condition``, warm-started from the sample before if ``warm``, ``along`` a
    trajectory), the flags and the verdict. ``spec``: ``CheckSpec``; ``s``: ``CheckScratch``.
    Returns whether the next sample may warm-start."""
    R, Bt, limits = s.R, s.Bt, spec.limits
    length = limits[5]
    K.rotation_into(pose[3], pose[4], pose[5], R)
    finite = True
    for i in range(6):
        u0, u1, u2, m0, m1, m2 = _twist_of_band(pose, aux, i)
        Bt[0, i], Bt[1, i], Bt[2, i] = u0, u1, u2
        Bt[3, i], Bt[4, i], Bt[5, i] = m0 / length, m1 / length, m2 / length
        for r in range(6):
            finite = finite and math.isfinite(Bt[r, i])
        b = spec.ball_axes[i]
        ball0 = R[0, 0] * b[0] + R[0, 1] * b[1] + R[0, 2] * b[2]
        ball1 = R[1, 0] * b[0] + R[1, 1] * b[1] + R[1, 2] * b[2]
        ball2 = R[2, 0] * b[0] + R[2, 1] * b[1] + R[2, 2] * b[2]
        along_axis = -(u0 * ball0 + u1 * ball1 + u2 * ball2)
        out.cone[k, i] = math.acos(-1.0 if along_axis < -1.0 else (1.0 if along_axis > 1.0 else along_axis))
    best, index = math.inf, 0
    for q in range(spec.pairs.shape[0]):
        i, j = spec.pairs[q, 0], spec.pairs[q, 1]
        gap = _segment_distance(aux[i, K.AUX_DEPARTURE:K.AUX_DEPARTURE + 3], aux[i, K.AUX_JOINT:K.AUX_JOINT + 3],
                                aux[j, K.AUX_DEPARTURE:K.AUX_DEPARTURE + 3], aux[j, K.AUX_JOINT:K.AUX_JOINT + 3])
        if gap < best:
            best, index = gap, q
    out.clearance[k], out.closest[k] = best, index
    if finite:
        out.cond[k] = _jacobi_condition(Bt, s.At, s.V, s.G, warm and k % WARM_RESTART != 0, along)
    else:
        out.cond[k] = math.nan
    if not forces_given:
        # Contiguous copies: the statics solved on strided views round differently (1e-15 relative).
        for i in range(6):
            for r in range(3):
                s.directions[i, r] = aux[i, K.AUX_DIRECTION + r]
                s.joints[i, r] = aux[i, K.AUX_JOINT + r]
        static_tensions_into(pose, s.directions, s.joints, spec.platform, s.work, out.forces[k])
    bad = False
    no_geometry = True
    flags = out.band_flags
    for i in range(6):
        free, hinge, force = aux[i, K.AUX_FREE_LENGTH], aux[i, K.AUX_HINGE_ANGLE], out.forces[k, i]
        out.free[k, i], out.hinge[k, i], out.drum[k, i] = free, hinge, aux[i, K.AUX_DRUM_ANGLE]
        geometry = not math.isfinite(free)
        no_geometry = no_geometry and geometry
        flags[0, k, i] = geometry
        flags[1, k, i] = not geometry and aux[i, K.AUX_DRUM_ANGLE] < 0.0
        flags[2, k, i] = not geometry and (free < spec.free_limits[i, 0] or free > spec.free_limits[i, 1])
        flags[3, k, i] = not geometry and (hinge < limits[0] or hinge > limits[1])
        flags[4, k, i] = not geometry and out.cone[k, i] > limits[2]
        flags[5, k, i] = not geometry and not (force >= spec.force_limits[i, 0] and force <= spec.force_limits[i, 1])
        for f in range(6):
            bad = bad or flags[f, k, i]
    cond, cond_max = out.cond[k], limits[4]
    out.pose_flags[0, k] = best < limits[3]
    out.pose_flags[1, k] = not no_geometry and not (cond <= cond_max)
    out.recheck[k] = not (cond <= CONDITION_SINGULAR) or abs(cond - cond_max) <= CONDITION_RECHECK * cond_max
    out.ok[k] = not (bad or out.pose_flags[0, k] or out.pose_flags[1, k])
    return finite and along


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
def _check_kernel(poses, aux, spec, out, s, forces_given, along):
    """``check_pose_into`` at each pose (n, 6) with its band details aux (n, 6, AUX_SIZE)."""
    warm = False
    for k in range(poses.shape[0]):
        warm = check_pose_into(k, poses[k], aux[k], spec, out, s, forces_given, along, warm)


def check_result(robot: "Robot", shape: tuple[int, ...], out: CheckArrays,
                 jacobians: Callable[[NDArray[np.int64]], NDArray[np.float64]]) -> CheckResult:
    """The CheckResult of poses of batch shape ``shape`` from ``check_pose_into``'s ``out``; where the
    reference must decide a condition number, ``jacobians(rows)`` gives the twist Jacobians
    (len(rows), 6, 6) of those poses."""
    if np.any(out.recheck):   # rare: at the limit or near singular
        rows = np.flatnonzero(out.recheck)
        values = out.cond[rows]
        _reference_conditions(robot, jacobians(rows), values)
        out.cond[rows] = values
        out.pose_flags[1, rows] = ~np.all(out.band_flags[0, rows], axis=-1) & ~(values <= robot.condition_max)
        out.ok[rows] = ~(np.any(out.band_flags[:, rows], axis=(0, 2)) | np.any(out.pose_flags[:, rows], axis=0))
    violations = {name: out.band_flags[f].reshape(shape + (6,)) for f, name in enumerate(BAND_FLAGS)}
    violations.update({name: out.pose_flags[f].reshape(shape) for f, name in enumerate(POSE_FLAGS)})
    bands = shape + (6,)
    values = {"free_length": out.free.reshape(bands), "hinge_angle": out.hinge.reshape(bands),
              "cone_angle": out.cone.reshape(bands), "drum_angle": out.drum.reshape(bands),
              "clearance": out.clearance.reshape(shape), "closest_pair": PAIRS[out.closest].reshape(shape + (2,)),
              "condition_number": out.cond.reshape(shape), "band_force": out.forces.reshape(bands)}
    ok = bool(out.ok[0]) if shape == () else out.ok.reshape(shape)
    return CheckResult(ok, {name: violations[name] for name in CONSTRAINTS}, values, robot)


def twist_jacobians(poses: NDArray[np.float64], aux: NDArray[np.float64]) -> NDArray[np.float64]:
    """Geometric twist Jacobians [u, (p − t) × u] (n, 6, 6) of poses (n, 6) with band details aux (n, 6, AUX_SIZE)."""
    J = np.empty((len(poses), 6, 6))
    _twist_jacobians(np.ascontiguousarray(poses, dtype=np.float64), np.ascontiguousarray(aux, dtype=np.float64), J)
    return J


def _reference_conditions(robot: "Robot", J: NDArray[np.float64], cond: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Where the Jacobi condition numbers cond (n,) of twist Jacobians J (n, 6, 6) decide a verdict or are
    near singular (``CONDITION_RECHECK``, ``CONDITION_SINGULAR``), replace them by the reference's
    (``conditioning.conditioning_of``); returns where."""
    near = (~(cond <= CONDITION_SINGULAR)
            | (np.abs(cond - robot.condition_max) <= CONDITION_RECHECK * robot.condition_max))
    if np.any(near):
        cond[near] = conditioning_of(J[near], robot.characteristic_length).condition_number
    return near


def condition_numbers(robot: "Robot", J: NDArray[np.float64], along: bool = False) -> NDArray[np.float64]:
    """Condition numbers (...) of twist Jacobians J (..., 6, 6) scaled by ``robot.characteristic_length``,
    as ``conditioning.conditioning_of`` gives them: by Jacobi rotations, and from the reference's SVD where
    that decides the verdict or the pose is near singular (``CONDITION_RECHECK``, ``CONDITION_SINGULAR``).
    ``along``: the Jacobians, in C order, are consecutive samples of a trajectory (warm-started)."""
    flat = np.ascontiguousarray(J.reshape(-1, 6, 6))
    cond = np.empty(len(flat))
    _condition_numbers(flat, float(robot.characteristic_length), along, cond)
    _reference_conditions(robot, flat, cond)
    return cond.reshape(J.shape[:-2])


def check(robot: "Robot", poses: ArrayLike, along: bool = False,
          evaluation: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
          static_forces: NDArray[np.float64] | None = None) -> CheckResult:
    """Check poses against every constraint of the robot file.

    Parameters
    ----------
    robot : Robot
    poses : array-like, shape (..., 6)
        [x, y, z, a, b, c] in m and rad.
    along : bool
        The poses are consecutive samples of a trajectory: the band model warm-starts from the
        samples before (``Transmission.evaluate``; same results to rounding).
    evaluation : tuple, optional
        The full transmission's ``evaluate(poses, along)`` at these poses (motor lengths, Jacobians,
        band details), for a caller that solved the band model already for another check of them.
    static_forces : ndarray (..., 6), optional
        N: the static band tensions at these poses (``static_band_forces``), for a caller that
        solved them already (``motion.dynamics.tensions_along`` gives the same values).

    Returns
    -------
    CheckResult
        ``ok`` is a plain bool for a single pose.
    """
    poses = as_batch(poses, "poses", unit="m and rad")
    shape = poses.shape[:-1]
    n = int(np.prod(shape, dtype=np.int64))
    flat_poses = np.ascontiguousarray(poses.reshape(n, 6))
    if evaluation is None and n > CHECK_CHUNK:
        return _check_in_chunks(robot, shape, flat_poses, along, static_forces)
    if evaluation is None:
        evaluation = robot.transmission("full").evaluate(poses, along, jacobian=False)
    flat_aux = np.ascontiguousarray(evaluation[2].reshape(n, 6, K.AUX_SIZE))
    out = check_arrays(n, static_forces)
    _check_kernel(flat_poses, flat_aux, check_spec(robot), out, check_scratch(), static_forces is not None, along)
    return check_result(robot, shape, out, lambda rows: twist_jacobians(flat_poses[rows], flat_aux[rows]))


def _check_in_chunks(robot: "Robot", shape: tuple[int, ...], flat_poses: NDArray[np.float64], along: bool,
                     static_forces: NDArray[np.float64] | None) -> CheckResult:
    """``check`` of many poses, CHECK_CHUNK at a time: the band details of a chunk (about 1 kB a pose)
    are dropped once its row of the results is filled, so memory holds the results and one chunk.
    A chunk starts at a multiple of WARM_RESTART, so the condition numbers warm-start as unchunked;
    ``along``, the band model restarts at each chunk (same results to rounding)."""
    n = flat_poses.shape[0]
    forces = None if static_forces is None else np.ascontiguousarray(static_forces, dtype=np.float64).reshape(n, 6)
    out = check_arrays(n, forces)
    spec, scratch, full = check_spec(robot), check_scratch(), robot.transmission("full")
    for lo in range(0, n, CHECK_CHUNK):
        hi = min(lo + CHECK_CHUNK, n)
        aux = np.ascontiguousarray(full.evaluate(flat_poses[lo:hi], along, jacobian=False)[2])
        part = check_arrays(hi - lo, None if forces is None else forces[lo:hi])
        _check_kernel(flat_poses[lo:hi], aux, spec, part, scratch, forces is not None, along)
        for whole, piece in zip(out, part):
            if whole.ndim and whole.shape[0] == n:
                whole[lo:hi] = piece
            else:                              # the flags: (kinds, n, ...)
                whole[:, lo:hi] = piece

    def jacobians(rows: NDArray[np.int64]) -> NDArray[np.float64]:
        return twist_jacobians(flat_poses[rows], np.ascontiguousarray(full.evaluate(flat_poses[rows], False,
                                                                                      jacobian=False)[2]))

    return check_result(robot, shape, out, jacobians)


def require_reachable(robot: "Robot", target: ArrayLike, what: str) -> None:
    """Raise UnreachablePoseError with the reasons from ``check`` unless ``target`` (6,) (m, rad) is reachable.

    ``what`` names the refused command for the message (``"move_to"``).
    """
    target = np.asarray(target, dtype=np.float64)
    verdict = check(robot, target)
    if not verdict.ok:
        raise UnreachablePoseError(f"{what} refused: target {target.tolist()} is not reachable", verdict.reasons())


def require_reachable_line(robot: "Robot", start: ArrayLike, target: ArrayLike, what: str,
                           asked: ArrayLike | None = None) -> None:
    """Raise UnreachablePoseError unless the straight line from ``start`` to ``target`` (m, rad),
    sampled at LINE_SAMPLES poses, passes ``check``; the message says how far along it fails.

    ``asked``: the target as the command gave it (m, rad; ``target`` is then the pose it commands,
    equal to rounding). A line whose end fails is then refused as ``require_reachable`` refuses that
    target, so one check of the line stands for both.
    """
    start, target = np.asarray(start, dtype=np.float64), np.asarray(target, dtype=np.float64)
    steps = LINE_SAMPLES - 1
    line = start + np.linspace(0.0, 1.0, LINE_SAMPLES)[:, None] * (target - start)
    along = check(robot, line, along=True)   # consecutive samples: the band model warm-starts
    if asked is not None and not along.ok[-1]:
        raise UnreachablePoseError(f"{what} refused: target {np.asarray(asked, dtype=np.float64).tolist()} is not "
                                   "reachable", along.reasons(steps))
    if not np.all(along.ok):
        k = int(np.flatnonzero(~along.ok)[0])
        raise UnreachablePoseError(f"{what} refused: the straight line leaves the workspace at {k / steps:.0%} "
                                   "of the way", along.reasons(k))
