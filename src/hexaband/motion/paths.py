"""Geometric paths in pose space: lines, arcs, circles and rotations about a pivot point.

A ``Curve`` is a pose function p(u) of a parameter u ∈ [0, 1] (vectorised); ``plan_curve`` gives it a
time-optimal jerk-limited timing (``hexaband.motion.timing``), and ``Curve.waypoints(k)`` turns it into
poses for ``plan_path``; ``blended`` is the path ``plan_path`` times through waypoints with blends. Rotations are
composed on the left, in the base frame: a pose rotated by Q about a pivot q has R' = Q·R and
t' = q + Q·(t − q), so the point of the platform at the pivot stays where it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..robot.arrays import as_batch
from ..robot.rotation import angles_from_matrix, matrix_from_angles

__all__ = ["Curve", "line", "arc", "circle", "pivot_rotation", "axis_rotation", "blended"]


@dataclass(frozen=True)
class Curve:
    """A path in pose space, p(u) for u ∈ [0, 1].

    Attributes
    ----------
    at : callable
        u (m,) → poses (m, 6), m and rad.
    name : str
        For messages.
    """

    at: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    name: str

    @property
    def start(self) -> NDArray[np.float64]:
        return self.at(np.zeros(1))[0]

    @property
    def end(self) -> NDArray[np.float64]:
        return self.at(np.ones(1))[0]

    def waypoints(self, count: int) -> NDArray[np.float64]:
        """``count`` ≥ 2 poses at equal steps of u, ends included, (count, 6)."""
        if count < 2:
            raise InputError(f"count: {count}; give at least 2 waypoints")
        return self.at(np.linspace(0.0, 1.0, count))


def _pose(value: ArrayLike, name: str) -> NDArray[np.float64]:
    pose = as_batch(value, name, unit="m and rad")
    if pose.shape != (6,):
        raise InputError(f"{name}: shape {pose.shape}; give one pose of 6 values (m, rad)")
    return pose


def _vector(value: ArrayLike, name: str, unit: bool = False) -> NDArray[np.float64]:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name}: {np.asarray(value).tolist()}; give 3 finite numbers")
    if unit:
        norm = np.linalg.norm(v)
        if norm < 1e-12:
            raise InputError(f"{name}: {v.tolist()} has no direction; give a non-zero axis")
        v = v / norm
    return v


def axis_rotation(axis: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrices (m, 3, 3) about a unit ``axis`` (base frame) by ``angles`` (m,) rad (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _rotated(pose: NDArray[np.float64], pivot: NDArray[np.float64], Q: NDArray[np.float64],
             rotate_orientation: bool) -> NDArray[np.float64]:
    """Poses (m, 6) of ``pose`` turned by the rotations Q (m, 3, 3) about ``pivot`` (base frame)."""
    out = np.tile(pose, (len(Q), 1))
    out[:, :3] = pivot + np.einsum("mij,j->mi", Q, pose[:3] - pivot)
    if rotate_orientation:
        R = Q @ matrix_from_angles(pose[3:])
        out[:, 3:] = angles_from_matrix(R, near=np.broadcast_to(pose[3:], (len(Q), 3)))
    return out


def line(start: ArrayLike, end: ArrayLike) -> Curve:
    """The straight line from ``start`` to ``end`` in pose space (all six coordinates linear in u)."""
    a, b = _pose(start, "start"), _pose(end, "end")
    return Curve(lambda u: a + np.asarray(u, dtype=np.float64)[:, None] * (b - a), "line")


def arc(start: ArrayLike, centre: ArrayLike, angle: float, normal: ArrayLike = (0.0, 0.0, 1.0),
        rotate_orientation: bool = False) -> Curve:
    """An arc: the platform origin turns by ``angle`` about the axis through ``centre`` along ``normal``.

    Parameters
    ----------
    start : array-like (6,)
        Start pose, m and rad.
    centre : array-like (3,)
        m, base frame: a point on the arc's axis.
    angle : float
        rad, right-handed about ``normal``.
    normal : array-like (3,)
        Axis direction, base frame.
    rotate_orientation : bool
        False: the orientation stays that of ``start`` (a translation along the arc); True: the
        platform turns with the arc (a rotation about the axis).
    """
    pose, c, n = _pose(start, "start"), _vector(centre, "centre"), _vector(normal, "normal", unit=True)
    if not np.isfinite(angle):
        raise InputError(f"angle: {angle} rad; give a finite angle")
    return Curve(lambda u: _rotated(pose, c, axis_rotation(n, angle * np.asarray(u, dtype=np.float64)),
                                    rotate_orientation), "arc")


def circle(centre: ArrayLike, radius: float, normal: ArrayLike = (0.0, 0.0, 1.0), start_angle: float = 0.0,
           turns: float = 1.0) -> Curve:
    """A full circle (or ``turns`` of it) of the platform origin around a centre pose, orientation kept.

    Parameters
    ----------
    centre : array-like (6,)
        Pose at the circle's centre (m, rad); its orientation is kept all along.
    radius : float
        m.
    normal : array-like (3,)
        Axis of the circle's plane, base frame (default z: the base xy plane).
    start_angle : float
        rad from the in-plane reference direction (base x projected into the plane, or y if normal is x).
    turns : float
        Revolutions (sign: direction about ``normal``).
    """
    c, n = _pose(centre, "centre"), _vector(normal, "normal", unit=True)
    if not (np.isfinite(radius) and radius > 0):
        raise InputError(f"radius: {radius} m; give a finite radius > 0")
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = ref - (ref @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)

    def at(u: NDArray[np.float64]) -> NDArray[np.float64]:
        phi = start_angle + 2.0 * np.pi * turns * np.asarray(u, dtype=np.float64)
        out = np.tile(c, (len(phi), 1))
        out[:, :3] += radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
        return out

    return Curve(at, "circle")


def pivot_rotation(start: ArrayLike, pivot: ArrayLike, axis: ArrayLike, angle: float,
                   frame: str = "platform") -> Curve:
    """Rotate the platform by ``angle`` about ``axis`` through a pivot point that stays fixed in space.

    Parameters
    ----------
    start : array-like (6,)
        Start pose, m and rad.
    pivot : array-like (3,)
        m: the fixed point (a tool tip), in the platform frame (``frame="platform"``) or the base frame.
    axis : array-like (3,)
        Rotation axis in the same frame as the pivot.
    angle : float
        rad, right-handed about ``axis``.
    frame : {"platform", "base"}
    """
    pose = _pose(start, "start")
    p, k = _vector(pivot, "pivot"), _vector(axis, "axis", unit=True)
    if frame not in ("platform", "base"):
        raise InputError(f"frame: {frame!r}; allowed: platform, base")
    if frame == "platform":
        R = matrix_from_angles(pose[3:])
        p, k = pose[:3] + R @ p, R @ k
    if not np.isfinite(angle):
        raise InputError(f"angle: {angle} rad; give a finite angle")
    return Curve(lambda u: _rotated(pose, p, axis_rotation(k, angle * np.asarray(u, dtype=np.float64)), True),
                 "pivot rotation")


def _blend_integral(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """∫₀^τ β for the quintic smoothstep β = 10τ³ − 15τ⁴ + 6τ⁵ (β', β'' vanish at 0 and 1)."""
    return tau**4 * (2.5 + tau * (-3.0 + tau))


def blended(waypoints: NDArray[np.float64], radius: float, metric: NDArray[np.float64]
            ) -> tuple[Curve, NDArray[np.float64]]:
    """Straight lines through poses with each inner corner replaced by a blend, as one ``Curve``.

    The blend at corner w between directions d₁ and d₂ starts ``r`` before it on the incoming line and
    ends ``r`` after it on the outgoing one (r = min(radius, half of either neighbouring segment));
    between, the direction turns from d₁ to d₂ with the quintic smoothstep β of the distance along:
    p'(σ) = (1 − β)·d₁ + β·d₂. Position, tangent and curvature are continuous where a blend meets a
    line (a curvature step would be a pose acceleration step at speed), and the blend misses the
    corner by ≈ 0.16·r·|d₂ − d₁|. The parameter u is proportional to σ, the length along the lines
    in the ``metric`` (6,) (1 for x y z, a length per radian for a b c); the first and last lines run on
    past u = 0 and 1.

    Returns
    -------
    curve : Curve
    middles : ndarray (k − 2,)
        u at each blend's middle, nearest its corner.
    """
    points = np.asarray(waypoints, dtype=np.float64)
    steps = np.diff(points, axis=0)
    lengths = np.linalg.norm(steps * metric, axis=1)
    directions = steps / lengths[:, None]
    r = np.minimum(radius, 0.5 * np.minimum(lengths[:-1], lengths[1:]))      # per inner corner
    before = np.concatenate([[0.0], r])                  # blend length taken off each line's start
    after = np.concatenate([r, [0.0]])                   # and off its end
    starts, origins, first, second, spans, blend = [], [], [], [], [], []
    sigma = 0.0
    for j in range(len(steps)):
        line_start = points[j] + before[j] * directions[j]
        starts.append(sigma), origins.append(line_start), first.append(directions[j]), second.append(directions[j])
        spans.append(lengths[j] - before[j] - after[j]), blend.append(False)
        sigma += spans[-1]
        if j < len(steps) - 1:
            starts.append(sigma), origins.append(points[j + 1] - r[j] * directions[j])
            first.append(directions[j]), second.append(directions[j + 1]), spans.append(2.0 * r[j]), blend.append(True)
            sigma += 2.0 * r[j]
    total = sigma
    s0, o, da, db, span, is_blend = (np.array(x, dtype=np.float64) for x in (starts, origins, first, second, spans,
                                                                              blend))

    def at(u: NDArray[np.float64]) -> NDArray[np.float64]:
        at_sigma = np.asarray(u, dtype=np.float64) * total
        k = np.clip(np.searchsorted(s0, at_sigma, side="right") - 1, 0, len(s0) - 1)
        local = at_sigma - s0[k]
        tau = np.clip(local / np.where(span[k] > 0, span[k], 1.0), 0.0, 1.0)
        turned = _blend_integral(tau)[:, None]
        curved = o[k] + span[k][:, None] * (da[k] * (tau[:, None] - turned) + db[k] * turned)
        straight = o[k] + local[:, None] * da[k]
        return np.where(is_blend[k][:, None] > 0, curved, straight)

    middles = (s0[is_blend > 0] + r) / total
    return Curve(at, "blended path"), middles
