"""Run a checked plan on a controller, controller-side or host-side, and measure how well it was tracked.

``controller`` mode streams the pose samples to the pose axes X Y Z A B C (``move_along``); the
controller's CONNECT turns them into motor references. ``host`` mode runs the inverse kinematics on
the host (``robot.transmission("full").motor_lengths``) and streams motor lengths (mm) to the motor
axes with MFLAGS.#DEFCON set (``move_axes_along``), restoring the default CONNECT (#DEFCON = 0, with
the motors disabled for the switch) afterwards, also when something fails.

Every back end of the Controller contract streams (``move_along``, ``move_axes_along``); where it
has no true-pose sensor (``capabilities.true_pose`` False: a controller over the link) the tracking
error is NaN.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Any, Callable, Iterator, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import HexabandError
from ..units import user_from_pose
from .plan import Plan

__all__ = ["MODES", "Execution", "ExecutionError", "execute", "mode_problem", "START_TOLERANCE", "POLL_S"]

MODES = ("controller", "host")
START_TOLERANCE = 1e-6   # m and rad: how far a plan's start may lie from the controller's pose command
BRIDGE_TOLERANCE = 1e-4  # m and rad: a start this close is joined by a short quintic bridge (servo residue)
BRIDGE_S = 0.05          # s: duration of that bridge
POLL_S = 0.01            # s of controller time between progress and tracking samples
HOST_SETTLE_S = 0.2      # s host mode waits after the stream before disabling to restore CONNECT (brakes hold
                         # the drums where they are: a motor still catching up would leave the platform off)
_VEL_MARGIN = 1.05


Progress = Callable[[float], None] | None


class ExecutionError(HexabandError):
    """A plan cannot run on this controller in this mode, or the controller faulted while running it."""


@dataclass(frozen=True)
class Execution:
    """What running a plan did.

    Attributes
    ----------
    mode : str
    duration : float
        s of controller time from the command to the end of the motion.
    max_tracking_error_m : float
        Largest distance between the platform's true position and the plan's at the same time (m);
        NaN where the controller has no true-pose sensor (a real controller over the link).
    max_tracking_error_rad : float
        Largest orientation-angle difference (rad, per angle), NaN likewise.
    final_pose : ndarray (6,)
        True pose at the end (feedback pose where no true pose is known), m and rad.
    samples : int
        Tracking samples taken (every ``POLL_S``).
    """

    mode: str
    duration: float
    max_tracking_error_m: float
    max_tracking_error_rad: float
    final_pose: NDArray[np.float64]
    samples: int


@contextmanager
def _velocity_at_least(ctl: Any, axes: Sequence[int], needed: NDArray[np.float64]) -> Iterator[None]:
    """Raise VEL (user units/s) of axes to what a stream needs for its duration, restoring it afterwards."""
    saved = {int(a): ctl.variable("VEL", int(a)) for a in axes}
    try:
        for a, v in zip(axes, needed):
            if v * _VEL_MARGIN > saved[int(a)]:
                ctl.set_variable("VEL", int(a), float(v * _VEL_MARGIN))
        yield
    finally:
        for a, v in saved.items():
            ctl.set_variable("VEL", a, v)


def _peak_speed(user: NDArray[np.float64], cycle_time: float) -> NDArray[np.float64]:
    return np.abs(np.diff(user, axis=0)).max(axis=0) / cycle_time if len(user) > 1 else np.zeros(user.shape[1])


def _track(ctl: Any, plan: Plan, progress: Progress, settle: float) -> tuple[float, float, float, int]:
    """Run the started motion to its end, sampling the true pose against the plan every POLL_S, then
    let it settle for ``settle`` s; returns (duration s, position error m, angle error rad, samples)."""
    t0 = ctl.time
    pos_err, ang_err, samples = 0.0, 0.0, 0
    while ctl.moving:
        ctl.sleep(POLL_S)
        state = ctl.state()
        elapsed = ctl.time - t0
        # Sample k of the plan is the command at cycle k + 1 after the start.
        k = int(np.clip(round(elapsed / plan.cycle_time) - 1, 0, len(plan.poses) - 1))
        true = state.pose_true
        if true is not None and np.all(np.isfinite(true)):
            pos_err = max(pos_err, float(np.linalg.norm(true[:3] - plan.poses[k, :3])))
            ang_err = max(ang_err, float(np.abs(true[3:] - plan.poses[k, 3:]).max()))
        else:
            pos_err = ang_err = math.nan
        samples += 1
        if progress is not None:
            progress(min(elapsed / max(plan.duration, plan.cycle_time), 1.0))
        if state.faults:
            raise ExecutionError("motion stopped by faults: " + "; ".join(str(f) for f in state.faults))
    duration = ctl.time - t0
    if settle > 0:
        ctl.sleep(settle)
    return duration, pos_err, ang_err, samples


def _from_command(ctl: Any, plan: Plan) -> Plan:
    """The plan, joined to the controller's present pose command.

    A start within START_TOLERANCE runs as it is; within BRIDGE_TOLERANCE (what a servo leaves after a
    host-side move, whose end re-reads the command from the encoders) a quintic bridge of BRIDGE_S
    is put in front; farther is refused.
    """
    from .profile import quintic

    command = np.asarray(ctl.state().pose_command, dtype=np.float64)
    gap = plan.start - command
    if np.all(np.abs(gap) <= START_TOLERANCE):
        return plan
    if not np.all(np.abs(gap) <= BRIDGE_TOLERANCE):
        raise ExecutionError(f"the plan starts at {plan.start.tolist()} but the controller's pose command is "
                             f"{command.tolist()} (m, rad); plan from ctl.state().pose_command")
    n = max(int(round(BRIDGE_S / plan.cycle_time)), 2)
    bridge = command + quintic(np.arange(n) / n)[:, None] * gap
    poses = np.vstack([bridge, plan.poses])
    times = np.arange(len(poses)) * plan.cycle_time
    pad = np.zeros((n, 6))
    return replace(plan, times=times, poses=poses, rates=np.vstack([pad, plan.rates]),
                   accelerations=np.vstack([pad, plan.accelerations]))


def _run_controller(ctl: Any, plan: Plan, progress: Progress, settle: float) -> tuple[float, float, float, int]:
    user = user_from_pose(plan.poses)
    axes = [int(a) for a in ctl.pose_axes]
    with _velocity_at_least(ctl, axes, _peak_speed(user, plan.cycle_time)):
        ctl.move_along(plan.poses)
        return _track(ctl, plan, progress, settle)


def mode_problem(ctl: Any, mode: str, kind: str = "ptp") -> str | None:
    """Why a plan of ``kind`` cannot run on ``ctl`` in ``mode`` (a sentence), or None if it can."""
    if mode not in MODES:
        return f"mode {mode!r} not known; allowed: {', '.join(MODES)}"
    return None


def _run_host(ctl: Any, plan: Plan, progress: Progress, settle: float) -> tuple[float, float, float, int]:
    robot = ctl.robot
    axes = [int(a) for a in robot.axes]
    lengths = robot.transmission("full").motor_lengths(plan.poses) * 1e3          # mm
    if not np.all(np.isfinite(lengths)):
        raise ExecutionError("host-side: the band model has no solution at some plan sample")
    ctl.disable()
    try:
        for a in axes:
            ctl.set_defcon(a, 1)
        ctl.enable()
        reference = np.array([ctl.variable("RPOS", a) for a in axes])
        offset = reference - lengths[0]
        if np.any(np.abs(offset) > 1e-3):
            raise ExecutionError(f"host-side: motor references {reference.tolist()} mm differ from the plan's start "
                                 f"{lengths[0].tolist()} mm by more than 1 µm")
        with _velocity_at_least(ctl, axes, _peak_speed(lengths, plan.cycle_time)):
            ctl.move_axes_along(axes, lengths)
            return _track(ctl, plan, progress, max(settle, HOST_SETTLE_S))
    finally:
        ctl.disable()
        for a in axes:
            ctl.set_defcon(a, 0)
        if not ctl.faults:
            ctl.enable()


def execute(ctl: Any, plan: Plan, mode: str = "controller", progress: Callable[[float], None] | None = None,
            settle: float = 0.0) -> Execution:
    """Run a plan to its end on a controller and report the tracking error.

    Parameters
    ----------
    ctl : Controller
        Enabled, not moving, with its pose command at ``plan.start``.
    plan : Plan
        From ``plan_ptp``, ``plan_path``, ``plan_curve`` or ``shape_plan``; refused unless ``plan.ok``.
    mode : {"controller", "host"}
    progress : callable, optional
        Called with the fraction done (0..1) every ``POLL_S`` of controller time.
    settle : float
        s to let the controller run after the motion before the final pose is read (host mode: at
        least ``HOST_SETTLE_S``, before the default CONNECT is restored).

    Returns
    -------
    Execution

    Raises
    ------
    InfeasibleMotionError
        The plan was refused by the planner.
    ExecutionError
        The mode is not available on this controller, the plan does not start at the present
        command, or a fault stopped the motion.
    """
    problem = mode_problem(ctl, mode, plan.kind)
    if problem is not None:
        raise ExecutionError(problem)
    plan.require("execute")
    if ctl.moving:
        raise ExecutionError("execute refused: motion in progress")
    plan = _from_command(ctl, plan)
    run = _run_controller if mode == "controller" else _run_host
    duration, pos_err, ang_err, samples = run(ctl, plan, progress, settle)
    state = ctl.state()
    final = state.pose_true if state.pose_true is not None and np.all(np.isfinite(state.pose_true)) \
        else state.pose_feedback
    if progress is not None:
        progress(1.0)
    return Execution(mode, float(duration), pos_err, ang_err, np.asarray(final, dtype=np.float64), samples)
