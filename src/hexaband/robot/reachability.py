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
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import kernels as K
from .arrays import as_batch
from .jit import njit
from .statics import band_tensions

if TYPE_CHECKING:
    from .model import Robot

__all__ = ["CheckResult", "check", "CONSTRAINTS", "condition_numbers", "CONDITION_RECHECK",
           "CONDITION_SINGULAR", "segment_distances", "static_band_forces", "require_reachable",
           "require_reachable_line", "LINE_SAMPLES"]

LINE_SAMPLES = 41   # poses checked along a straight move, ends included
# A condition number within CONDITION_RECHECK (relative) of the robot's limit, above CONDITION_SINGULAR
# or not finite is taken from numpy's SVD (``model.conditioning_of``, the reference) rather than the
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


@njit(cache=True, error_model="numpy")
def _geometry_kernel(poses, aux, ball_axes, pairs, cone, gaps, J):
    """Per pose (n, 6) with its band details aux (n, 6, AUX_SIZE): each band's angle off its ball
    joint's axis (rad, into cone (n, 6)), the distances between the free bands of each pair (m, into
    gaps (n, len(pairs)); NaN without geometry) and the geometric twist Jacobian [u, (p − t) × u]
    (into J (n, 6, 6))."""
    R = np.empty((3, 3))
    for k in range(poses.shape[0]):
        K.rotation_into(poses[k, 3], poses[k, 4], poses[k, 5], R)
        for i in range(6):
            u0, u1, u2 = aux[k, i, K.AUX_DIRECTION], aux[k, i, K.AUX_DIRECTION + 1], aux[k, i, K.AUX_DIRECTION + 2]
            b = ball_axes[i]
            ball0 = R[0, 0] * b[0] + R[0, 1] * b[1] + R[0, 2] * b[2]
            ball1 = R[1, 0] * b[0] + R[1, 1] * b[1] + R[1, 2] * b[2]
            ball2 = R[2, 0] * b[0] + R[2, 1] * b[1] + R[2, 2] * b[2]
            along = -(u0 * ball0 + u1 * ball1 + u2 * ball2)
            cone[k, i] = math.acos(-1.0 if along < -1.0 else (1.0 if along > 1.0 else along))
            a0 = aux[k, i, K.AUX_JOINT] - poses[k, 0]
            a1 = aux[k, i, K.AUX_JOINT + 1] - poses[k, 1]
            a2 = aux[k, i, K.AUX_JOINT + 2] - poses[k, 2]
            J[k, i, 0], J[k, i, 1], J[k, i, 2] = u0, u1, u2
            J[k, i, 3] = a1 * u2 - a2 * u1
            J[k, i, 4] = a2 * u0 - a0 * u2
            J[k, i, 5] = a0 * u1 - a1 * u0
        for q in range(pairs.shape[0]):
            i, j = pairs[q, 0], pairs[q, 1]
            gaps[k, q] = _segment_distance(aux[k, i, K.AUX_DEPARTURE:K.AUX_DEPARTURE + 3],
                                           aux[k, i, K.AUX_JOINT:K.AUX_JOINT + 3],
                                           aux[k, j, K.AUX_DEPARTURE:K.AUX_DEPARTURE + 3],
                                           aux[k, j, K.AUX_JOINT:K.AUX_JOINT + 3])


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


@njit(cache=True, error_model="numpy")
def _condition_numbers(J, length, along, out):
    """Condition number s_max/s_min of each twist Jacobian J (n, 6, 6) with its angular columns
    divided by ``length`` (m), into out (n,): one-sided Jacobi rotations (Hestenes) orthogonalise the
    columns of a copy until every pair is orthogonal to rounding; the singular values are then the
    column norms. ``along``: the Jacobians are consecutive samples of a trajectory (warm starts, see
    WARM_RESTART). NaN where an entry is not finite, inf where a column norm is 0."""
    A, B, V = np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6))
    warm = False
    for k in range(J.shape[0]):
        finite = True
        for r in range(6):
            for c in range(6):
                B[r, c] = J[k, r, c] / length if c >= 3 else J[k, r, c]
                finite = finite and math.isfinite(B[r, c])
        if not finite:
            out[k] = math.nan
            warm = False
            continue
        if warm and k % WARM_RESTART != 0:
            for r in range(6):
                for c in range(6):
                    A[r, c] = (B[r, 0] * V[0, c] + B[r, 1] * V[1, c] + B[r, 2] * V[2, c]
                               + B[r, 3] * V[3, c] + B[r, 4] * V[4, c] + B[r, 5] * V[5, c])
        else:
            for r in range(6):
                for c in range(6):
                    A[r, c] = B[r, c]
                    V[r, c] = 1.0 if r == c else 0.0
        warm = along
        for _ in range(60):
            rotated = False
            for p in range(5):
                for q in range(p + 1, 6):
                    alpha = beta = gamma = 0.0
                    for r in range(6):
                        alpha += A[r, p] * A[r, p]
                        beta += A[r, q] * A[r, q]
                        gamma += A[r, p] * A[r, q]
                    if abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                        continue
                    rotated = True
                    zeta = (beta - alpha) / (2.0 * gamma)
                    t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                    cos = 1.0 / math.sqrt(1.0 + t * t)
                    sin = cos * t
                    for r in range(6):
                        ap, aq = A[r, p], A[r, q]
                        A[r, p] = cos * ap - sin * aq
                        A[r, q] = sin * ap + cos * aq
                    if along:
                        for r in range(6):
                            vp, vq = V[r, p], V[r, q]
                            V[r, p] = cos * vp - sin * vq
                            V[r, q] = sin * vp + cos * vq
            if not rotated:
                break
        largest, smallest = 0.0, math.inf
        for c in range(6):
            norm = math.sqrt(A[0, c] ** 2 + A[1, c] ** 2 + A[2, c] ** 2 + A[3, c] ** 2 + A[4, c] ** 2 + A[5, c] ** 2)
            largest, smallest = max(largest, norm), min(smallest, norm)
        out[k] = largest / smallest if smallest > 0.0 else math.inf


def condition_numbers(robot: "Robot", J: NDArray[np.float64], along: bool = False) -> NDArray[np.float64]:
    """Condition numbers (...) of twist Jacobians J (..., 6, 6) scaled by ``robot.characteristic_length``,
    as ``model.conditioning_of`` gives them: by Jacobi rotations, and from the reference's SVD where
    that decides the verdict or the pose is near singular (``CONDITION_RECHECK``, ``CONDITION_SINGULAR``).
    ``along``: the Jacobians, in C order, are consecutive samples of a trajectory (warm-started)."""
    from .model import conditioning_of

    flat = np.ascontiguousarray(J.reshape(-1, 6, 6))
    cond = np.empty(len(flat))
    _condition_numbers(flat, float(robot.characteristic_length), along, cond)
    near = (~(cond <= CONDITION_SINGULAR)
            | (np.abs(cond - robot.condition_max) <= CONDITION_RECHECK * robot.condition_max))
    if np.any(near):
        cond[near] = conditioning_of(flat[near], robot.characteristic_length).condition_number
    return cond.reshape(J.shape[:-2])


def check(robot: "Robot", poses: ArrayLike, along: bool = False,
          evaluation: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None
          ) -> CheckResult:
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

    Returns
    -------
    CheckResult
        ``ok`` is a plain bool for a single pose.
    """
    poses = as_batch(poses, "poses", unit="m and rad")
    _, _, aux = robot.transmission("full").evaluate(poses, along) if evaluation is None else evaluation
    geometry = ~np.isfinite(aux[..., K.AUX_FREE_LENGTH])
    free = aux[..., K.AUX_FREE_LENGTH]
    hinge = aux[..., K.AUX_HINGE_ANGLE]
    drum = aux[..., K.AUX_DRUM_ANGLE]
    u = aux[..., K.AUX_DIRECTION:K.AUX_DIRECTION + 3]
    joint = aux[..., K.AUX_JOINT:K.AUX_JOINT + 3]

    shape = poses.shape[:-1]
    n = int(np.prod(shape, dtype=np.int64))
    cone, gaps, J = np.empty((n, 6)), np.empty((n, len(PAIRS))), np.empty((n, 6, 6))
    _geometry_kernel(np.ascontiguousarray(poses.reshape(n, 6)), np.ascontiguousarray(aux.reshape(n, 6, K.AUX_SIZE)),
                     robot.ball_axes, PAIRS, cone, gaps, J)
    cone, gaps, J = cone.reshape(shape + (6,)), gaps.reshape(shape + (len(PAIRS),)), J.reshape(shape + (6, 6))
    gaps = np.where(np.isnan(gaps), np.inf, gaps)
    closest = np.argmin(gaps, axis=-1)
    clearance = np.take_along_axis(gaps, closest[..., None], axis=-1)[..., 0]
    cond = condition_numbers(robot, J, along)
    forces = static_band_forces(robot, poses, u, joint)

    with np.errstate(invalid="ignore"):
        violations = {
            "geometry": geometry,
            "band_exhausted": ~geometry & (drum < 0.0),
            "free_length": ~geometry & ((free < robot.free_length_limits[:, 0]) | (free > robot.free_length_limits[:, 1])),
            "hinge_range": ~geometry & ((hinge < robot.hinge_range[0]) | (hinge > robot.hinge_range[1])),
            "ball_cone": ~geometry & (cone > robot.ball_cone_half_angle),
            "band_clearance": clearance < robot.band_clearance,
            "conditioning": ~np.all(geometry, axis=-1) & ~(cond <= robot.condition_max),
            "band_force": ~geometry & ~((forces >= robot.force_limits[:, 0]) & (forces <= robot.force_limits[:, 1])),
        }
    bad = np.zeros(poses.shape[:-1], dtype=bool)
    for name, flags in violations.items():
        bad |= flags if flags.shape == bad.shape else np.any(flags, axis=-1)
    values = {"free_length": free, "hinge_angle": hinge, "cone_angle": cone, "drum_angle": drum,
              "clearance": clearance, "closest_pair": PAIRS[closest], "condition_number": cond,
              "band_force": forces}
    ok = bool(~bad) if bad.shape == () else ~bad
    return CheckResult(ok, violations, values, robot)


def require_reachable(robot: "Robot", target: ArrayLike, what: str) -> None:
    """Raise UnreachablePoseError with the reasons from ``check`` unless ``target`` (6,) (m, rad) is reachable.

    ``what`` names the refused command for the message (``"move_to"``).
    """
    from ..errors import UnreachablePoseError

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
    from ..errors import UnreachablePoseError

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
