"""Workspaces on grids: every constraint of ``check``, dynamic force feasibility, volume, slices, maps.

Two kinds of grid (cell-centred, so the volume of a fully reachable box is the box's volume):

* constant orientation: positions x, y, z (m) at one orientation [a, b, c] (rad);
* orientation: angles a, b, c (rad) at one position [x, y, z] (m).

Each pose is evaluated by ``robot.check`` (geometry, band_exhausted, free_length, hinge_range,
ball_cone, band_clearance, conditioning, band_force) and, given a set of platform accelerations
[a (m/s², base frame), α (rad/s²)], by *dynamic feasibility*: the band tensions that hold the
platform and give it each acceleration (``hexaband.robot.statics``, from rest: no velocity terms),
must all lie in [f_min, f_max]. With accelerations the ``ok`` of a pose needs both.

Everything is vectorised over the grid, evaluated in chunks (``CHUNK`` poses) so memory stays bounded
and a progress callback can report.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InputError
from ...robot.conditioning import conditioning_of
from ...robot.reachability import CONSTRAINTS
from ...robot.statics import band_tensions
from ..stiffness.matrices import linearise_bands

if TYPE_CHECKING:
    from ...robot import Robot

__all__ = ["WorkspaceMap", "position_grid", "orientation_grid", "evaluate_poses", "dynamic_band_forces",
           "constant_orientation_workspace", "orientation_workspace", "grid_volume", "centred_axis", "summary",
           "CHUNK", "DYNAMIC"]

CHUNK = 20000
DYNAMIC = "dynamic_force"          # name of the dynamic-feasibility constraint in ``violations``


@dataclass(frozen=True)
class WorkspaceMap:
    """A workspace evaluated on a grid of shape G (e.g. (nx, ny, nz)).

    Attributes
    ----------
    kind : "position" or "orientation".
    axes : the grid's coordinate vectors, names ("x", "y", "z") m or ("a", "b", "c") rad.
    poses : G + (6,) m, rad.
    ok : G bool, every constraint met (and dynamic feasibility, if accelerations were given).
    violations : name → G bool, one per constraint of ``check`` (any band) and ``dynamic_force``.
    condition_number : G, scaled Jacobian (inf at a singularity, NaN without a geometry solution).
    smallest_singular_value : G, scaled Jacobian.
    force_margin : G, N: smallest distance of any band tension to its limits over the accelerations
        (negative where infeasible); static tensions without accelerations.
    cell : per-axis spacing (m or rad).
    """

    kind: str
    axes: dict[str, NDArray[np.float64]]
    poses: NDArray[np.float64]
    ok: NDArray[np.bool_]
    violations: dict[str, NDArray[np.bool_]]
    condition_number: NDArray[np.float64]
    smallest_singular_value: NDArray[np.float64]
    force_margin: NDArray[np.float64]
    cell: NDArray[np.float64]

    @property
    def volume(self) -> float:
        """Reachable volume: m³ for a position grid, rad³ for an orientation grid."""
        return grid_volume(self.ok, self.cell)

    @property
    def fraction(self) -> float:
        """Share of grid poses that are reachable."""
        return float(np.mean(self.ok))

    def slice(self, axis: str, value: float) -> tuple[int, NDArray[np.bool_]]:
        """The grid plane nearest ``value`` (m or rad) across ``axis``: (index, ok on that plane)."""
        names = list(self.axes)
        if axis not in names:
            raise InputError(f"slice axis {axis!r} not known; allowed: {', '.join(names)}")
        k = names.index(axis)
        index = int(np.argmin(np.abs(self.axes[axis] - value)))
        return index, np.take(self.ok, index, axis=k)

    def counts(self) -> dict[str, int]:
        """Grid poses breaking each constraint."""
        return {name: int(v.sum()) for name, v in self.violations.items()}


def _axis(values: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.atleast_1d(np.asarray(values, dtype=np.float64))
    if arr.ndim != 1 or len(arr) == 0 or not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: give a finite, non-empty 1-D array of grid values")
    if len(arr) > 1 and not np.allclose(np.diff(arr), arr[1] - arr[0], rtol=1e-6, atol=1e-15):
        raise InputError(f"{name}: grid values must be evenly spaced")
    return arr


def _spacing(axis: NDArray[np.float64]) -> float:
    return float(axis[1] - axis[0]) if len(axis) > 1 else 0.0


def position_grid(x: ArrayLike, y: ArrayLike, z: ArrayLike, orientation: ArrayLike = (0.0, 0.0, 0.0)) -> NDArray:
    """Poses (nx, ny, nz, 6) at grid positions (m) and one orientation [a, b, c] (rad)."""
    x, y, z = _axis(x, "x"), _axis(y, "y"), _axis(z, "z")
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    poses = np.empty(X.shape + (6,))
    poses[..., 0], poses[..., 1], poses[..., 2] = X, Y, Z
    poses[..., 3:] = np.asarray(orientation, dtype=np.float64)
    return poses


def orientation_grid(a: ArrayLike, b: ArrayLike, c: ArrayLike, position: ArrayLike) -> NDArray:
    """Poses (na, nb, nc, 6) at grid angles (rad) and one position [x, y, z] (m)."""
    a, b, c = _axis(a, "a"), _axis(b, "b"), _axis(c, "c")
    A, B, C = np.meshgrid(a, b, c, indexing="ij")
    poses = np.empty(A.shape + (6,))
    poses[..., :3] = np.asarray(position, dtype=np.float64)
    poses[..., 3], poses[..., 4], poses[..., 5] = A, B, C
    return poses


def grid_volume(ok: ArrayLike, cell: ArrayLike) -> float:
    """Σ ok × Π cell: the volume of the reachable cells (zero spacing along an axis counts as 1)."""
    cell = np.asarray(cell, dtype=np.float64)
    return float(np.count_nonzero(ok) * np.prod(np.where(cell > 0, cell, 1.0)))


def dynamic_band_forces(robot: "Robot", poses: ArrayLike, accelerations: ArrayLike) -> NDArray[np.float64]:
    """Band tensions (N) that hold the platform and accelerate it from rest.

    Parameters
    ----------
    poses : (..., 6) m, rad.
    accelerations : (k, 6) [a (m/s², base frame, of the platform origin), α (rad/s²)].

    Returns
    -------
    forces : (..., k, 6) N; NaN where the bands cannot balance the load (singular or no geometry).
    """
    bands = linearise_bands(robot, poses)
    return _forces(robot, bands, _accelerations(accelerations))


def _accelerations(accelerations: ArrayLike) -> NDArray[np.float64]:
    acc = np.asarray(accelerations, dtype=np.float64)
    acc = acc[None] if acc.ndim == 1 else acc
    if acc.ndim != 2 or acc.shape[-1] != 6 or not np.all(np.isfinite(acc)):
        raise InputError(f"accelerations: shape {np.shape(accelerations)}; give finite (k, 6) rows "
                         "[ax, ay, az (m/s²), αx, αy, αz (rad/s²)]")
    return acc


def _forces(robot: "Robot", bands, acc: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tensions (..., k, 6) N for each acceleration row of acc (k, 6), from rest (``robot.statics``)."""
    k = acc.shape[0]
    lead = bands.poses.shape[:-1]
    poses = np.broadcast_to(bands.poses[..., None, :], lead + (k, 6))
    joints = bands.arm + bands.poses[..., None, :3]
    return band_tensions(robot, poses, bands.direction[..., None, :, :], joints[..., None, :, :],
                         np.broadcast_to(acc, lead + (k, 6)))


def evaluate_poses(robot: "Robot", poses: ArrayLike, accelerations: ArrayLike | None = None):
    """Every constraint at poses (..., 6), flat results: (ok, violations, cond, smallest sv, margin).

    See ``WorkspaceMap`` for the meaning of each; violations are per pose (any band).
    """
    poses = np.asarray(poses, dtype=np.float64)
    verdict = robot.check(poses)
    violations = {name: (v if v.shape == poses.shape[:-1] else np.any(v, axis=-1))
                  for name, v in verdict.violations.items()}
    ok = np.asarray(verdict.ok, dtype=bool).copy()
    bands = linearise_bands(robot, poses)
    cond = conditioning_of(bands.jacobian, robot.characteristic_length)
    lo, hi = robot.force_limits[:, 0], robot.force_limits[:, 1]
    if accelerations is None:
        f = bands.tension
        margin = np.min(np.minimum(f - lo, hi - f), axis=-1)
        violations[DYNAMIC] = np.zeros(ok.shape, dtype=bool)
    else:
        f = _forces(robot, bands, _accelerations(accelerations))
        margin = np.min(np.minimum(f - lo, hi - f), axis=(-2, -1))
        dynamic = ~(margin >= 0)
        violations[DYNAMIC] = dynamic
        ok &= ~dynamic
    return ok, violations, cond.condition_number, cond.smallest_singular_value, margin


def _evaluate_grid(robot: "Robot", kind: str, axes: dict[str, NDArray], poses: NDArray,
                   accelerations: ArrayLike | None, progress: Callable[[int, int], None] | None) -> WorkspaceMap:
    shape = poses.shape[:-1]
    flat = poses.reshape(-1, 6)
    total = len(flat)
    ok = np.empty(total, dtype=bool)
    cond = np.empty(total)
    sv = np.empty(total)
    margin = np.empty(total)
    violations = {name: np.empty(total, dtype=bool) for name in (*CONSTRAINTS, DYNAMIC)}
    for start in range(0, total, CHUNK):
        part = slice(start, min(start + CHUNK, total))
        o, v, c, s, m = evaluate_poses(robot, flat[part], accelerations)
        ok[part], cond[part], sv[part], margin[part] = o, c, s, m
        for name in violations:
            violations[name][part] = v[name]
        if progress is not None:
            progress(part.stop, total)
    cell = np.array([_spacing(v) for v in axes.values()])
    return WorkspaceMap(kind, axes, poses, ok.reshape(shape), {k: v.reshape(shape) for k, v in violations.items()},
                        cond.reshape(shape), sv.reshape(shape), margin.reshape(shape), cell)


def constant_orientation_workspace(robot: "Robot", x: ArrayLike, y: ArrayLike, z: ArrayLike,
                                   orientation: ArrayLike = (0.0, 0.0, 0.0),
                                   accelerations: ArrayLike | None = None,
                                   progress: Callable[[int, int], None] | None = None) -> WorkspaceMap:
    """The positions (grid x, y, z in m) reachable at one orientation [a, b, c] (rad).

    ``accelerations`` (k, 6) adds dynamic feasibility; ``progress(done, total)`` is called per chunk.
    """
    poses = position_grid(x, y, z, orientation)
    axes = {"x": _axis(x, "x"), "y": _axis(y, "y"), "z": _axis(z, "z")}
    return _evaluate_grid(robot, "position", axes, poses, accelerations, progress)


def orientation_workspace(robot: "Robot", position: ArrayLike, a: ArrayLike, b: ArrayLike, c: ArrayLike,
                          accelerations: ArrayLike | None = None,
                          progress: Callable[[int, int], None] | None = None) -> WorkspaceMap:
    """The orientations (grid a, b, c in rad) reachable at one position [x, y, z] (m)."""
    poses = orientation_grid(a, b, c, position)
    axes = {"a": _axis(a, "a"), "b": _axis(b, "b"), "c": _axis(c, "c")}
    return _evaluate_grid(robot, "orientation", axes, poses, accelerations, progress)


def centred_axis(centre: float, half_width: float, n: int) -> NDArray[np.float64]:
    """n cell centres spanning [centre − half_width, centre + half_width] (cell-centred grid)."""
    if n < 1 or half_width < 0:
        raise InputError(f"grid: n = {n} ≥ 1 and half width {half_width} ≥ 0 required")
    step = 2.0 * half_width / n
    return centre - half_width + step * (np.arange(n) + 0.5)



def summary(ws: WorkspaceMap) -> dict[str, object]:
    """JSON-ready numbers of a workspace map (units in the keys)."""
    unit = "m3" if ws.kind == "position" else "rad3"
    finite = ws.condition_number[ws.ok & np.isfinite(ws.condition_number)]
    return {"kind": ws.kind, "grid": [len(v) for v in ws.axes.values()], "poses": int(ws.ok.size),
            "reachable": int(ws.ok.sum()), "fraction": ws.fraction, f"volume_{unit}": ws.volume,
            "violations": ws.counts(),
            "condition_number_reachable_max": float(finite.max()) if len(finite) else None,
            "condition_number_reachable_median": float(np.median(finite)) if len(finite) else None}

