"""Check an acceleration-range result on the digital twin: run the reference move and measure the
residual vibration at the accelerometer after it ends, and the band-force range during it.

Unshaped moves run as ``move_to`` with the acceleration and jerk as the move's limits (ruckig plans the
same double-S profile as ``profile``); shaped moves run as ``move_along`` of the double-S profile
sampled at the controller cycle and convolved with the shaper (``hexaband.motion.apply_shaper``).
The residual is the largest |specific force − its value at rest| (m/s²) from the end of the command
over ``window`` seconds; at rest the accelerometer reads −Rᵀ·g.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...backends import connect
from ...control.codes import POSE_AXES
from ...errors import ControllerRefused, InputError, UnreachablePoseError
from ...motion import apply_shaper, shaper
from ...robot.model import Robot
from ...robot.rotation import matrix_from_angles
from ..executor import Executor, SerialExecutor
from .profile import scurve, scurve_samples
from .range import AXES, AccelProblem, AccelRangeResult, AccelSettings, AxisRange, problem_result

__all__ = ["TwinCheck", "twin_residual", "check_row", "verified_acceleration_range"]


@dataclass(frozen=True)
class TwinCheck:
    """What the twin measured.

    Attributes
    ----------
    residual : float
        m/s², largest accelerometer deviation from rest after the command ended.
    force_min, force_max : float
        N, band tension range during the run.
    duration_s : float
        Length of the commanded motion.
    faults : list of str
        Latched faults, as text; a move the twin's own check refused (a band would leave its force
        limits) is one entry "refused: …", with NaN figures since nothing ran.
    """

    residual: float
    force_min: float
    force_max: float
    duration_s: float
    faults: list[str]


def _command(robot: Robot, ctl, start: NDArray, axis: int, distance: float, velocity: float,
             acceleration: float, jerk: float, kind: str, freq_hz: float, damping: float) -> float:
    """Start the move on the twin and return the commanded duration (s)."""
    rotation = axis >= 3
    scale = np.degrees(1.0) if rotation else 1e3        # user units: deg or mm
    target = start.copy()
    target[axis] += distance
    if kind == "none":
        prefix = "rotation" if rotation else "translation"
        limits = {f"{prefix}_velocity": velocity * scale, f"{prefix}_acceleration": acceleration * scale,
                  f"{prefix}_jerk": jerk * scale}
        return ctl.move_to(target, limits=limits)
    profile = scurve(distance, velocity, acceleration, jerk)
    cycle = robot.config.controller.cycle_time
    times = np.arange(0.0, float(profile.duration) + cycle, cycle)
    path = np.tile(start, (len(times), 1))
    path[:, axis] += scurve_samples(profile, times)[0]
    amplitudes, impulse_times = shaper(kind, freq_hz, damping)
    shaped = apply_shaper(path, cycle, amplitudes, impulse_times)
    ctl.set_variable("VEL", POSE_AXES[axis], max(ctl.variable("VEL", POSE_AXES[axis]),
                                                  1.5 * velocity * scale))
    return ctl.move_along(shaped[1:])


def twin_residual(robot: Robot, axis: str, distance: float, velocity: float, acceleration: float, jerk: float,
                  shaper_kind: str = "none", shaper_frequency_hz: float = float("nan"),
                  shaper_damping: float = 0.0, pose: ArrayLike | None = None, window: float = 0.3,
                  settle: float = 0.5) -> TwinCheck:
    """Run one reference move on a fresh twin and measure its residual vibration.

    Parameters
    ----------
    robot : Robot
    axis : str
        Pose axis moved, one of x, y, z, a, b, c.
    distance, velocity, acceleration, jerk : float
        The move, m or rad per s, s², s³.
    shaper_kind : str
        "none", "zv", "zvd" or "ei"; with a shaper, ``shaper_frequency_hz`` and ``shaper_damping``.
    pose : array-like (6,), optional
        Start pose (m, rad); default home. The twin goes there slowly and settles first.
    window : float
        s after the command's end over which the residual is measured.
    settle : float
        s of rest at the start pose before the move.
    """
    if axis not in AXES:
        raise InputError(f"axis {axis!r}: choose from {', '.join(AXES)}")
    k = AXES.index(axis)
    start = robot.home_pose.copy() if pose is None else np.asarray(pose, dtype=np.float64)
    channels = ["time", "accel(x)", "accel(y)", "accel(z)"] + [f"band_force({i})" for i in range(1, 7)]
    with connect("sim", robot=robot) as ctl:
        ctl.enable()
        if not np.allclose(start, robot.home_pose):
            ctl.move_to(start)
            ctl.wait()
        ctl.sleep(settle)
        recording = ctl.record(channels)
        t0 = ctl.time
        try:
            duration = _command(robot, ctl, start, k, distance, velocity, acceleration, jerk, shaper_kind,
                                shaper_frequency_hz, shaper_damping)
        except (UnreachablePoseError, ControllerRefused) as exc:
            # The twin checks a move in band space before it runs it; a refusal is a result of the
            # check (the optimum is too aggressive there), which the search answers with tighter limits.
            recording.stop()
            reason = str(exc).splitlines()[0]
            return TwinCheck(float("nan"), float("nan"), float("nan"), 0.0, [f"refused: {reason}"])
        ctl.wait()
        ctl.sleep(max(window - (ctl.time - t0 - duration), 0.0) + 0.01)
        recording.stop()
        faults = [f"{f.text} (band {f.band})" for f in ctl.faults]
    data = recording.data
    t = np.asarray(data["time"]) - t0
    accel = np.stack([data["accel(x)"], data["accel(y)"], data["accel(z)"]], axis=1)
    target = start.copy()
    target[k] += distance
    rest = -matrix_from_angles(target[3:]).T @ robot.gravity
    after = (t >= duration - 1e-9) & (t <= duration + window)
    residual = float(np.linalg.norm(accel[after] - rest, axis=1).max()) if after.any() else float("nan")
    forces = np.stack([data[f"band_force({i})"] for i in range(1, 7)])
    return TwinCheck(residual, float(forces.min()), float(forces.max()), float(duration), faults)


def check_row(problem: AccelProblem, row: AxisRange) -> list[TwinCheck]:
    """Twin checks of one axis's result, one per pose of the problem."""
    distance, velocity = problem.settings.move(row.axis)
    return [twin_residual(problem.robot, row.axis, distance, velocity, row.acceleration, row.jerk, row.shaper,
                          row.shaper_frequency_hz, row.shaper_damping, pose)
            for pose in problem.poses]


def verified_acceleration_range(robot: Robot, poses: ArrayLike | None = None, axes: tuple[str, ...] = AXES,
                                settings: AccelSettings | None = None, seed: int = 0, maxiter: int = 40,
                                popsize: int = 10, rounds: int = 5,
                                progress: Callable[[str, int], None] | None = None,
                                executor: Executor | None = None) -> AccelRangeResult:
    """``safe_acceleration_range`` with each axis's optimum run on the digital twin, and corrected.

    Per axis: optimise on the model; run the optimum on the twin from every pose; if the twin's
    residual exceeds the threshold, hold the model to a tighter limit, threshold·(model / twin)·0.9,
    and if a band left its force limits (or a fault latched, or the twin's check refused the move),
    cap the acceleration at 0.85 of the optimum; repeat up to ``rounds`` times. The rows carry the twin's figures and the rounds used;
    ``feasible`` is True only for a result the twin confirmed.

    The axes are independent runs: ``executor`` (see ``hexaband.analysis.executor``) may spread them
    over processes or a cluster, with the same result as in this process (``progress`` is only
    called for an in-process executor).
    """
    settings = AccelSettings() if settings is None else settings
    if not axes or any(a not in AXES for a in axes):
        raise InputError(f"axes {list(axes)}: choose from {', '.join(AXES)}")
    problem = AccelProblem.build(robot, poses, settings, seed, maxiter, popsize, progress)
    executor = executor or SerialExecutor()
    task = partial(_verify_axis, problem if executor.in_process else replace(problem, progress=None), rounds)
    return problem_result(problem, executor.map(task, list(axes)))


def _verify_axis(problem: AccelProblem, rounds: int, axis: str) -> AxisRange:
    """One axis of ``verified_acceleration_range``: optimise, check on the twin, tighten, repeat."""
    settings, robot = problem.settings, problem.robot
    lo, hi = robot.force_limits[:, 0].max(), robot.force_limits[:, 1].min()
    threshold, cap = settings.threshold, np.inf
    for attempt in range(1, rounds + 1):
        row = problem.optimise(axis, threshold, cap)
        if row.acceleration <= 0:
            break
        checks = check_row(problem, row)
        ran = [c for c in checks if np.isfinite(c.residual)]        # the twin refused none of these
        residual = max((c.residual for c in ran), default=float("nan"))
        f_min = min((c.force_min for c in ran), default=float("nan"))
        f_max = max((c.force_max for c in ran), default=float("nan"))
        forces_ok = len(ran) == len(checks) and f_min >= lo and f_max <= hi and not any(c.faults for c in checks)
        confirmed = residual <= settings.threshold and forces_ok
        row = replace(row, twin_residual=residual, twin_force_min=f_min, twin_force_max=f_max,
                      twin_rounds=attempt, feasible=confirmed and row.feasible)
        if confirmed:
            break
        if residual > settings.threshold:
            threshold = threshold * 0.9 * min(row.residual / residual, 1.0)
        if not forces_ok:
            cap = 0.85 * row.acceleration
    return row
