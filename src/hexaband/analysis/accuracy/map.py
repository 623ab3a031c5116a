"""The accuracy map: where the twin's platform really is after a move, against the command, per level.

For each compensation level of the twin's built-in CONNECT and each pose of a workspace grid, a fresh
twin starts at home, moves to the pose (a synchronised PTP with gentle limits, ``MOVE_LIMITS``), settles
for ``settle`` seconds, and its displacement sensors give the true pose (``state().pose_true``). The error
is true − commanded pose: the distance |Δp| (m) and the rotation angle of R_cmdᵀ·R_true (rad), so
neither depends on the frame the components are read in.

What the levels leave is the model's omission: ``ideal`` and ``winding`` miss the drum geometry, ``full``
treats the bands as inextensible (the stretch f/k under the static tension, ≈ 15 µm), ``elastic``
compensates that stretch. What no level compensates the twin shows too: the drums'
Coulomb friction leaves each axis where the servo's integrator and the friction balance, so a pose
approached from the other side sits elsewhere — ``hysteresis`` reruns every pose of the last level
coming from beyond it (``OVERSHOOT`` of its offset from home, where the twin can rest there) and
reports that difference.

Every (level, pose) run is independent and deterministic, so an ``Executor`` may spread them over
processes or a cluster with results equal to the serial run.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import HexabandError, InputError
from ...robot.model import Robot
from ...robot.rotation import matrix_from_angles
from ..executor import Executor, run_map

__all__ = ["LevelAccuracy", "AccuracyMap", "TwinReading", "twin_levels", "twin_can_rest", "accuracy_poses",
           "measure_pose", "accuracy_map", "pose_error"]

SETTLE_S = 1.0           # s of rest after the move before the true pose is read
OVERSHOOT = 0.2          # hysteresis run: come from beyond the pose by this fraction of its offset from home
# Gentle moves (user units: mm, deg): the map asks where the platform rests, and near the edge of the
# workspace the static tension leaves little margin for the inertial part of a brisk PTP.
MOVE_LIMITS = {"translation_velocity": 50.0, "translation_acceleration": 100.0, "translation_jerk": 1000.0,
               "rotation_velocity": 10.0, "rotation_acceleration": 20.0, "rotation_jerk": 200.0}


def twin_levels() -> tuple[str, ...]:
    """Compensation levels the twin's built-in CONNECT accepts (``connect("sim", compensation=...)``)."""
    from ...sim.controller import SimController

    return SimController.compensation_levels


def _connect(robot: Robot, level: str, plant: Robot | None = None, temperature=None):
    from ...backends import connect

    # The map runs a calibrated file at every level on purpose: the twin's warning that it was fitted
    # for another one would only repeat what the map's rows show.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return connect("sim", robot=robot, compensation=level, plant=plant, temperature=temperature)


def pose_error(command: ArrayLike, true: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Distance (m) and rotation angle (rad) from commanded to true poses (..., 6)."""
    command = np.asarray(command, dtype=np.float64)
    true = np.asarray(true, dtype=np.float64)
    distance = np.linalg.norm(true[..., :3] - command[..., :3], axis=-1)
    R = np.swapaxes(matrix_from_angles(command[..., 3:]), -1, -2) @ matrix_from_angles(true[..., 3:])
    # The skew part keeps small angles accurate where arccos of the trace would not.
    skew = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    cos = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    return distance, np.arctan2(np.linalg.norm(skew, axis=-1) / 2.0, cos)


def twin_can_rest(robot: Robot, poses: ArrayLike) -> NDArray[np.bool_]:
    """Poses (..., 6) the twin moves to and rests at: the twin's own rule
    (``motion.feasibility.statically_feasible``: every constraint of ``check`` and static tensions
    inside the planner's force margin), with the poses' leading shape."""
    from ...motion.feasibility import statically_feasible

    poses = np.asarray(poses, dtype=np.float64)
    return statically_feasible(robot, poses.reshape(-1, 6)).reshape(poses.shape[:-1])


def accuracy_poses(robot: Robot, position_range: float = 0.06, angle_range: float = float(np.radians(8.0)),
                   points: int = 3) -> NDArray[np.float64]:
    """The reachable poses of the map's grid around home.

    A ``points``³ grid of positions (±``position_range`` m) at the home orientation, and the home
    position turned by ±``angle_range`` rad about each of a, b, c, and the grid's corners turned by
    +``angle_range`` about all three at once; poses the twin cannot rest at (``twin_can_rest``) are left out.
    """
    if int(points) < 2 or not (np.isfinite(position_range) and position_range > 0) \
            or not (np.isfinite(angle_range) and angle_range >= 0):
        raise InputError(f"accuracy grid: points {points} (≥ 2), position range {position_range} m (> 0) and "
                         f"angle range {angle_range} rad (≥ 0)")
    axis = np.linspace(-position_range, position_range, int(points))
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    offsets = [np.r_[p, 0.0, 0.0, 0.0] for p in grid]
    if angle_range > 0:
        for k in range(3, 6):
            for sign in (1.0, -1.0):
                d = np.zeros(6)
                d[k] = sign * angle_range
                offsets.append(d)
        corner = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * position_range
        offsets += [np.r_[c, angle_range, angle_range, angle_range] for c in corner]
    poses = robot.home_pose + np.array(offsets)
    return poses[twin_can_rest(robot, poses)]


@dataclass(frozen=True)
class TwinReading:
    """What one run of ``measure_pose`` read after settling.

    Attributes
    ----------
    true : ndarray (6,)
        True pose (displacement sensors), m and rad; NaN if the run faulted.
    counts : ndarray of int (6,)
        Encoder counts of the six motors.
    faults : tuple of str
        Faults latched or the refusal that stopped the run; empty when none.
    skipped : bool
        True when no fault latched but the pose has no figure: the move there was refused, or there is
        no room to approach it from beyond (a skipped pose, not a fault).
    """

    true: NDArray[np.float64]
    counts: NDArray[np.int64]
    faults: tuple[str, ...]
    skipped: bool = False


def measure_pose(robot: Robot, settle: float, item: tuple[str, NDArray[np.float64], float],
                 plant: Robot | None = None, temperature=None) -> TwinReading:
    """One run of the map, ``item`` = (level, pose, overshoot): a fresh twin at ``level`` moves home → pose
    (from beyond it by ``overshoot`` of its offset from home when > 0), settles ``settle`` s, and reports the
    true pose (m, rad). ``plant``: the machine as built (default ``robot`` itself); the controller
    knows only ``robot``; ``temperature``: the plant's (``SimController``), default its reference."""
    level, pose, overshoot = item
    targets = [pose]
    if overshoot > 0:
        beyond = pose + overshoot * (pose - robot.home_pose)
        if not bool(twin_can_rest(robot, beyond)):       # no room to come from the other side: no figure
            return TwinReading(np.full(6, np.nan), np.zeros(6, dtype=np.int64), ("no room beyond the pose",), True)
        targets = [beyond, pose]
    with _connect(robot, level, plant, temperature) as ctl:
        ctl.enable()
        try:
            for target in targets:
                ctl.move_to(target, limits=MOVE_LIMITS)
                ctl.wait()
            ctl.sleep(settle)
        except HexabandError as exc:         # a refused move or latched faults: this pose has no figure
            return TwinReading(np.full(6, np.nan), np.zeros(6, dtype=np.int64), (str(exc),), not ctl.faults)
        state = ctl.state()
        faults = tuple(str(f) for f in ctl.faults)
    true = np.asarray(state.pose_true, dtype=np.float64) if state.pose_true is not None else np.full(6, np.nan)
    return TwinReading(np.full(6, np.nan) if faults else true, np.asarray(state.motor_counts, dtype=np.int64), faults)


@dataclass(frozen=True)
class LevelAccuracy:
    """True against commanded pose at every pose of the map for one compensation level.

    Attributes
    ----------
    level : str
    true_poses : ndarray (n, 6)
        m, rad; NaN where the twin faulted.
    position_error : ndarray (n,)
        m, |true − commanded position|.
    angle_error : ndarray (n,)
        rad, rotation angle from the commanded to the true orientation.
    faults : list of str
        Faults latched on any run (none expected).
    skipped : list of str
        Why poses have no figure without a fault (a refused move, no room to approach from beyond).
    """

    level: str
    true_poses: NDArray[np.float64]
    position_error: NDArray[np.float64]
    angle_error: NDArray[np.float64]
    faults: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)

    def figures(self) -> dict[str, float]:
        """max and rms of both errors in µm and µrad, and in mm and deg for people."""
        p, a = self.position_error, self.angle_error
        ok = np.isfinite(p) & np.isfinite(a)
        if not ok.any():
            nan = float("nan")
            return {k: nan for k in ("max_position_um", "rms_position_um", "max_angle_urad", "rms_angle_urad",
                                     "max_position_mm", "rms_position_mm", "max_angle_deg", "rms_angle_deg")}
        p, a = p[ok], a[ok]
        out = {"max_position_um": float(p.max() * 1e6), "rms_position_um": float(np.sqrt(np.mean(p ** 2)) * 1e6),
               "max_angle_urad": float(a.max() * 1e6), "rms_angle_urad": float(np.sqrt(np.mean(a ** 2)) * 1e6)}
        out.update(max_position_mm=out["max_position_um"] / 1e3, rms_position_mm=out["rms_position_um"] / 1e3,
                   max_angle_deg=float(np.degrees(a.max())), rms_angle_deg=float(np.degrees(np.sqrt(np.mean(a ** 2)))))
        return out


@dataclass(frozen=True)
class AccuracyMap:
    """The map: commanded poses, one ``LevelAccuracy`` per level, and the hysteresis of the last level.

    Attributes
    ----------
    poses : ndarray (n, 6)
        Commanded poses, m and rad.
    levels : dict of str to LevelAccuracy
    settle_s : float
    hysteresis : LevelAccuracy or None
        The last level's poses approached from beyond (``OVERSHOOT``); its errors are the distance and
        angle between the two approaches' true poses.
    executor : dict
        What ran it (``Executor.describe``).
    """

    poses: NDArray[np.float64]
    levels: dict[str, LevelAccuracy]
    settle_s: float
    hysteresis: LevelAccuracy | None
    executor: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: ``levels.<name>.max_position_um`` etc., per-pose errors in µm and µrad, poses in mm/deg."""
        def level(acc: LevelAccuracy) -> dict[str, Any]:
            measured = int(np.sum(np.isfinite(acc.position_error) & np.isfinite(acc.angle_error)))
            return {**acc.figures(), "poses_measured": measured,
                    "position_error_um": (acc.position_error * 1e6).tolist(),
                    "angle_error_urad": (acc.angle_error * 1e6).tolist(), "faults": acc.faults,
                    "skipped": acc.skipped}

        out = {"poses_mm_deg": [np.r_[p[:3] * 1e3, np.degrees(p[3:])].tolist() for p in self.poses],
               "settle_s": self.settle_s, "levels": {n: level(a) for n, a in self.levels.items()},
               "executor": self.executor}
        if self.hysteresis is not None:
            out["hysteresis"] = {"level": self.hysteresis.level, **level(self.hysteresis)}
        return out


def _faults_and_skips(readings: list[TwinReading]) -> tuple[list[str], list[str]]:
    """The distinct faults of the runs that faulted, and the reasons of the poses skipped."""
    return (sorted({f for r in readings if not r.skipped for f in r.faults}),
            sorted({f for r in readings if r.skipped for f in r.faults}))


def accuracy_map(robot: Robot, poses: ArrayLike | None = None, levels: tuple[str, ...] | None = None,
                 settle: float = SETTLE_S, hysteresis: bool = True, executor: Executor | None = None,
                 plant: Robot | None = None, temperature=None) -> AccuracyMap:
    """Run the accuracy map on the twin.

    Parameters
    ----------
    robot : Robot
        What the controller knows (its robot file).
    poses : array-like (n, 6), optional
        Commanded poses (m, rad); default ``accuracy_poses(robot)``. Each must be reachable.
    levels : tuple of str, optional
        Compensation levels; default every level the twin accepts (``twin_levels``).
    settle : float
        s of rest before the true pose is read.
    hysteresis : bool
        Also approach every pose from beyond it with the last level (see ``AccuracyMap.hysteresis``).
    executor : Executor, optional
        Where the runs execute; default serially in this process.
    plant : Robot, optional
        The machine as built, whose true pose is read (default ``robot``: a twin that is its file).
    temperature : float, callable or path, optional
        The plant's temperature, °C (``SimController``); default its reference temperature.
    """
    poses = accuracy_poses(robot) if poses is None else np.atleast_2d(np.asarray(poses, dtype=np.float64))
    if poses.ndim != 2 or poses.shape[-1] != 6 or len(poses) == 0 or not np.all(np.isfinite(poses)):
        raise InputError(f"accuracy map poses: shape {poses.shape}; give finite (n, 6) poses in m and rad")
    ok = twin_can_rest(robot, poses)
    if not np.all(ok):
        k = int(np.flatnonzero(~ok)[0])
        raise InputError(f"accuracy map: pose {k} {poses[k].tolist()} is not reachable with the planner's "
                         "force margin")
    available = twin_levels()
    levels = available if levels is None else tuple(levels)
    unknown = [lv for lv in levels if lv not in available]
    if unknown or not levels:
        raise InputError(f"compensation levels {list(levels)}: the twin accepts {', '.join(available)}")
    if not (np.isfinite(settle) and settle >= 0):
        raise InputError(f"settle {settle} s: give a finite time ≥ 0")
    n = len(poses)
    items = [(lv, p, 0.0) for lv in levels for p in poses]
    items += [(levels[-1], p, OVERSHOOT) for p in poses] if hysteresis else []
    runs = run_map(executor, partial(measure_pose, robot, float(settle), plant=plant, temperature=temperature), items)
    extra = runs[len(levels) * n:]
    out = {}
    for j, lv in enumerate(levels):
        chunk = runs[j * n:(j + 1) * n]
        true = np.stack([r.true for r in chunk])
        dp, da = pose_error(poses, true)
        out[lv] = LevelAccuracy(lv, true, dp, da, *_faults_and_skips(chunk))
    loop = None
    if extra:
        first = out[levels[-1]].true_poses
        true = np.stack([r.true for r in extra])
        dp, da = pose_error(first, true)
        loop = LevelAccuracy(levels[-1], true, dp, da, *_faults_and_skips(extra))
    described = executor.describe() if executor is not None else {"kind": "serial", "workers": 1}
    return AccuracyMap(poses, out, float(settle), loop, described)
