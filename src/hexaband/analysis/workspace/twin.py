"""Dynamic feasibility confirmed on the twin: accelerate the platform from rest at a pose and watch the bands.

The model (``maps.dynamic_band_forces``) says which tensions hold the platform and give it an
acceleration [a; α] from rest, quasi-statically: f = f_static − J⁻ᵀ·M·[a; α]. The twin adds what that
leaves out — the bands' elasticity and the drums' inertia ring when the acceleration sets in — so a pose
the model passes with a small margin may still slacken a band. For each (pose, acceleration) a fresh
twin settles at the pose and follows the trajectory pose + [a; α]·σ(t): σ accelerates from rest with
unit peak acceleration (jerk-limited) to the pulse's velocity, then stops at a fifth of that
(``BRAKE``), so the stop tests little more than the start. The band tensions are recorded over the
acceleration phase; the pose is confirmed if every tension stays in [f_min, f_max] there and no fault
latches during the whole run.

Every (pose, acceleration) run is independent, so an ``Executor`` may spread them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import HexabandError, InputError, UnreachablePoseError
from ..accel.profile import scurve, scurve_samples
from ..executor import Executor, run_map
from .maps import WorkspaceMap, _accelerations, dynamic_band_forces

if TYPE_CHECKING:
    from ...robot import Robot

__all__ = ["TwinFeasibility", "confirm_on_twin", "critical_poses", "pulse", "PULSE", "BRAKE"]

# The unit pulse σ(t): velocity reached (s), peak acceleration 1, jerk 1/(10 ms) (s⁻¹); it stops at BRAKE.
PULSE = {"velocity": 0.03, "jerk": 100.0}
BRAKE = 0.2
SETTLE_S = 0.3


def pulse(cycle: float) -> tuple[NDArray[np.float64], float]:
    """σ (s², sampled every ``cycle`` s from 0) and the end of its acceleration phase (s)."""
    v, j = PULSE["velocity"], PULSE["jerk"]
    start = scurve(1.0, v, 1.0, j)                       # long enough to cruise: its first T_a is the start
    stop = scurve(1.0, v, BRAKE, BRAKE * j)
    t_a = float(start.accel_time)
    t1 = np.arange(0.0, t_a + cycle / 2, cycle)
    s1 = scurve_samples(start, t1)[0]
    t2 = float(stop.duration) - float(stop.accel_time) + np.arange(cycle, float(stop.accel_time) + cycle / 2, cycle)
    s2 = scurve_samples(stop, t2)[0]
    s0 = scurve_samples(stop, np.array([float(stop.duration) - float(stop.accel_time)]))[0][0]
    return np.concatenate([s1, s1[-1] + s2 - s0]), t_a


@dataclass(frozen=True)
class TwinFeasibility:
    """Model against twin at each (pose, acceleration).

    Attributes
    ----------
    poses : ndarray (n, 6)
        m, rad.
    accelerations : ndarray (k, 6)
        [a (m/s²), α (rad/s²)] rows.
    model_margin : ndarray (n, k)
        N, the model's smallest distance of a tension from its limits (negative: infeasible).
    twin_force_min, twin_force_max : ndarray (n, k)
        N, the tension range the twin showed over the acceleration phase (NaN if not run).
    twin_ok : ndarray of bool (n, k)
        Tensions in their limits and no fault on the twin.
    tested : ndarray of bool (n, k)
        False where the twin refuses the run (the pulse leaves the workspace, or its planner's force
        margin, ``motion.limits.FORCE_MARGIN``, rules the move out): no verdict.
    faults : list of str
    """

    poses: NDArray[np.float64]
    accelerations: NDArray[np.float64]
    model_margin: NDArray[np.float64]
    twin_force_min: NDArray[np.float64]
    twin_force_max: NDArray[np.float64]
    twin_ok: NDArray[np.bool_]
    tested: NDArray[np.bool_]
    faults: list[str]

    @property
    def agree(self) -> NDArray[np.bool_]:
        """(n, k) where the model's verdict and the twin's are the same (untested counts as agreeing)."""
        return ~self.tested | ((self.model_margin >= 0) == self.twin_ok)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (N; accelerations in m/s² and deg/s²)."""
        model_ok = self.model_margin >= 0
        return {"poses_mm_deg": [np.r_[p[:3] * 1e3, np.degrees(p[3:])].tolist() for p in self.poses],
                "accelerations_m_s2_deg_s2": [np.r_[a[:3], np.degrees(a[3:])].tolist() for a in self.accelerations],
                "model_margin_n": self.model_margin.tolist(), "twin_force_min_n": self.twin_force_min.tolist(),
                "twin_force_max_n": self.twin_force_max.tolist(), "twin_ok": self.twin_ok.tolist(),
                "tested": self.tested.tolist(), "runs": int(self.tested.sum()),
                "model_ok_twin_not": int(np.sum(model_ok & ~self.twin_ok & self.tested)),
                "twin_ok_model_not": int(np.sum(~model_ok & self.twin_ok & self.tested)),
                "faults": self.faults}


def _pulse_run(robot: "Robot", settle: float, item: tuple[NDArray, NDArray]) -> tuple[bool, float, float, tuple]:
    """(tested, force min, force max, faults) of one pulse at a pose on a fresh twin."""
    from ...backends import connect
    from ...control.codes import POSE_AXES
    from ..accuracy.map import MOVE_LIMITS

    pose, acc = item
    cycle = robot.config.controller.cycle_time
    sigma, accel_time = pulse(cycle)
    path = pose + sigma[:, None] * acc
    if not bool(np.all(robot.check(path).ok)):
        return False, float("nan"), float("nan"), ()
    channels = ["time"] + [f"band_force({i})" for i in range(1, 7)]
    with connect("sim", robot=robot) as ctl:
        ctl.enable()
        try:
            if not np.allclose(pose, robot.home_pose):
                ctl.move_to(pose, limits=MOVE_LIMITS)
                ctl.wait()
            ctl.sleep(settle)
            peak = np.abs(acc) * PULSE["velocity"] * 1.5          # velocity limit of each axis, SI
            for k, a in enumerate(POSE_AXES):
                scale = 1e3 if k < 3 else np.degrees(1.0)
                ctl.set_variable("VEL", a, max(ctl.variable("VEL", a), peak[k] * scale))
            recording = ctl.record(channels)
            t0 = ctl.time
            ctl.move_along(path[1:])
            ctl.wait()
            recording.stop()
        except UnreachablePoseError:       # the twin's own planner refuses (its force margin): no verdict
            return False, float("nan"), float("nan"), ()
        except HexabandError as exc:
            return True, float("nan"), float("nan"), (str(exc),)
        faults = tuple(str(f) for f in ctl.faults)
    data = recording.data
    t = np.asarray(data["time"]) - t0
    phase = (t >= 0) & (t <= accel_time + 2 * cycle)
    forces = np.stack([np.asarray(data[f"band_force({i})"]) for i in range(1, 7)])[:, phase]
    return True, float(forces.min()), float(forces.max()), faults


def critical_poses(robot: "Robot", ws: WorkspaceMap, count: int) -> NDArray[np.float64]:
    """The ``count`` feasible poses of a map with the smallest dynamic margin that the twin can rest at
    (``accuracy.map.twin_can_rest``): the ones worth confirming."""
    from ..accuracy.map import twin_can_rest

    poses = np.asarray(ws.poses).reshape(-1, 6)
    ok = np.asarray(ws.ok).ravel() & twin_can_rest(robot, poses)
    margin = np.asarray(ws.force_margin).ravel()
    index = np.flatnonzero(ok & np.isfinite(margin))
    return poses[index[np.argsort(margin[index], kind="stable")][:int(count)]]


def confirm_on_twin(robot: "Robot", poses: ArrayLike, accelerations: ArrayLike, settle: float = SETTLE_S,
                    executor: Executor | None = None) -> TwinFeasibility:
    """Run each acceleration from rest at each pose on the twin and compare with the model.

    Parameters
    ----------
    robot : Robot
    poses : array-like (n, 6)
        Reachable poses, m and rad.
    accelerations : array-like (k, 6)
        [ax, ay, az (m/s²), αx, αy, αz (rad/s²)] rows, as for the workspace map.
    settle : float
        s of rest at the pose before the pulse.
    executor : Executor, optional
        Where the runs execute; default serially in this process.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=np.float64))
    acc = _accelerations(accelerations)
    if poses.ndim != 2 or poses.shape[-1] != 6 or len(poses) == 0 or not np.all(np.isfinite(poses)):
        raise InputError(f"poses: shape {poses.shape}; give finite (n, 6) poses in m and rad")
    if not np.all(robot.check(poses).ok):
        raise InputError("confirm_on_twin: every pose must be reachable")
    forces = dynamic_band_forces(robot, poses, acc)                    # (n, k, 6)
    lo, hi = robot.force_limits[:, 0], robot.force_limits[:, 1]
    margin = np.min(np.minimum(forces - lo, hi - forces), axis=-1)
    items = [(p, a) for p in poses for a in acc]
    runs = run_map(executor, partial(_pulse_run, robot, float(settle)), items)
    shape = (len(poses), len(acc))
    tested = np.array([r[0] for r in runs]).reshape(shape)
    f_min = np.array([r[1] for r in runs]).reshape(shape)
    f_max = np.array([r[2] for r in runs]).reshape(shape)
    faulted = np.array([bool(r[3]) for r in runs]).reshape(shape)
    twin_ok = tested & ~faulted & (f_min >= lo.max()) & (f_max <= hi.min())
    return TwinFeasibility(poses, acc, margin, f_min, f_max, twin_ok, tested, sorted({f for r in runs for f in r[3]}))
