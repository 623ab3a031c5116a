"""Safe by construction: every motion entry point runs the planner's band-space check before anything
moves, an accepted move never slackens or overloads a band on the twin it was planned for,
disable() in motion is a stop, slack is never silent, and FCLEAR keeps a fault whose cause persists."""

from __future__ import annotations

import copy
import time

import numpy as np
import pytest

import hexaband
from hexaband.link import TwinServer
from hexaband.motion import InfeasibleMotionError, plan_ptp, quintic
from hexaband.robot import robot_from_dict
from hexaband.sim import ControllerError
from hexaband.control import codes as B
from hexaband.sim import engine as E
from hexaband.units import user_from_pose

FIRST = np.array([0, 0, 0, 0, 0.17, 0])              # m, rad from home
SECOND = np.array([0.03, -0.02, 0, 0.12, 0, 0])      # m, rad from home
TENSION_FAULTS = {"BAND_SLACK", "BAND_OVERLOAD"}


@pytest.fixture(scope="module")
def asymmetric(_default_raw) -> hexaband.Robot:
    """The default robot with its centre of mass 15 mm off in -x and 5 mm in +y: band 6 carries little."""
    raw = copy.deepcopy(_default_raw)
    raw["platform"]["centre_of_mass"] = [-0.015, 0.005, -0.02]
    return robot_from_dict(raw, source="default robot, centre of mass at (-15, 5, -20) mm")


def _at_first(robot: hexaband.Robot):
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.move_to(robot.home_pose + FIRST)
    ctl.wait()
    ctl.sleep(0.1)
    return ctl


def test_move_to_slows_down_as_the_planner_does_and_no_band_goes_slack(asymmetric, record_run):
    """The issue's reproduction: home + FIRST, then home + SECOND. Unchecked, the second move dropped
    band 6 to 0.98 N at 0.054 s and latched BAND_SLACK (MERR 5101), while plan_ptp knew it must slow
    down. Now move_to runs the planner's check and slows down by the planner's scale: the move lasts
    longer than at the axes' profile (measured 0.786 s against 0.637 s), no fault latches and every
    band stays above f_min (measured band 6 ≥ 1.99 N, limit 1 N)."""
    ctl = _at_first(asymmetric)
    start = ctl.state().pose_command
    target = asymmetric.home_pose + SECOND
    planned = plan_ptp(asymmetric, start, target)     # re-timed where band 6 binds, or slowed as a whole
    unscaled = plan_ptp(asymmetric, start, target, on_violation="refuse")
    assert not unscaled.ok and any(v.constraint == "band_force" for v in unscaled.violations)
    assert planned.ok and planned.duration > unscaled.duration, (planned.duration, unscaled.duration)
    run = record_run(ctl, lambda c: c.move_to(target) and c.wait(), 0.3)
    duration = run.time[-1] - run.time[0] - 0.3
    assert duration > unscaled.duration * 1.1
    assert ctl.faults == []
    forces = run.forces()
    assert forces.min() > asymmetric.force_limits[:, 0].max(), forces.min(axis=1)
    assert forces.max() < asymmetric.force_limits[:, 1].min()
    ctl.close()


def test_an_infeasible_stream_is_refused_with_limit_value_and_time(robot):
    """move_along of a 20 mm shift in x within 20 ms keeps to the axes' VEL per cycle nowhere near:
    the check refuses it before anything moves, naming the band, its force, the limit and the time."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.set_variable("VEL", 0, 2000.0)          # mm/s: let the stream pass the per-cycle speed check
    n = 20
    path = np.tile(robot.home_pose, (n + 1, 1))
    path[:, 0] += 0.02 * quintic(np.arange(n + 1) / n)
    before = ctl.state()
    with pytest.raises(InfeasibleMotionError) as refused:
        ctl.move_along(path[1:])
    text = str(refused.value)
    assert "move_along refused" in text and "limit" in text and "t = " in text
    assert any(v.constraint in ("band_force", "band_acceleration", "motor_torque") for v in refused.value.violations)
    assert not ctl.moving and np.array_equal(ctl.state().pose_command, before.pose_command)
    ctl.close()


def test_jog_and_ptp_of_pose_axes_are_checked(asymmetric):
    """A jog of B and an ACSPL+-style PTP of the pose axes on the asymmetric robot run the same check:
    neither latches a tension fault."""
    ctl = _at_first(asymmetric)
    ctl.jog([4], velocity=-20.0)          # B at 20 deg/s towards -b
    ctl.sleep(0.6)
    ctl.halt()
    ctl.wait()
    assert not {n for f in ctl.faults for n in f.names} & TENSION_FAULTS, ctl.faults
    target = user_from_pose(asymmetric.home_pose + SECOND)
    ctl.move_axes(list(B.POSE_AXES), list(target))
    ctl.wait()
    assert ctl.faults == []
    ctl.close()


def test_move_to_over_the_link_slows_down_too(asymmetric):
    """Over the link the client runs the same check on the controller's VEL/ACC/JERK and scales them
    for the move: the twin behind the server latches no fault and the settings are restored."""
    with TwinServer(asymmetric, port=0, realtime=False) as server:
        link = hexaband.connect(server.url, robot=asymmetric)
        try:
            link.enable()
            link.move_to(asymmetric.home_pose + FIRST)
            link.wait()
            vel = link.variable("VEL", 0)
            link.move_to(asymmetric.home_pose + SECOND)
            link.wait()
            assert link.faults == []
            assert link.variable("VEL", 0) == vel
        finally:
            link.close()


def test_disable_over_the_link_is_the_same_stop(robot):
    """LinkController.disable() mid-move: KILL ALL, standstill, then DISABLE — no fault on the twin
    behind the server; the parameter is the twin's (``force``, keyword, default False)."""
    import inspect

    from hexaband.link import LinkController
    from hexaband.sim import SimController

    assert inspect.signature(LinkController.disable) == inspect.signature(SimController.disable)
    with TwinServer(robot, port=0, realtime=True) as server:
        link = hexaband.connect(server.url, robot=robot)
        try:
            link.enable()
            link.move_to(robot.home_pose + [0.04, 0, 0, 0, 0, 0])
            time.sleep(0.2)
            assert link.moving
            link.disable()
            assert not link.enabled.any() and link.faults == []
        finally:
            link.close()


def _mid_move(robot: hexaband.Robot):
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.move_to(robot.home_pose + [0.04, 0, 0, 0, 0, 0])
    ctl.sleep(0.25)                         # at cruise, 100 mm/s
    return ctl


def test_disable_in_motion_is_a_stop_inside_the_force_limits(robot, record_run):
    """The issue's reproduction: disable() mid-move let every band fall to 0 N for half a second and
    rise to 83 N, with no fault. Now it stops the robot as one inside the force limits, holds until
    standstill, then disables: no fault, every band inside [f_min, f_max], motors off, brakes on,
    the platform still."""
    ctl = _mid_move(robot)
    run = record_run(ctl, lambda c: c.disable(), 0.5)
    assert ctl.faults == []
    assert not ctl.enabled.any() and ctl.brake.all() and not ctl.moving
    forces = run.forces()
    assert forces.min() > robot.force_limits[:, 0].max() and forces.max() < robot.force_limits[:, 1].min(), \
        (forces.min(axis=1), forces.max(axis=1))
    assert np.all(np.abs(run.motors("FVEL")[:, -1]) <= E.STANDSTILL_VEL)
    ctl.close()


def test_forced_disable_in_motion_latches_band_slack(robot):
    """disable(force=True) — the controller's DISABLE — mid-move lets the bands go slack: the monitor
    latches BAND_SLACK (MERR 5101) although the drives are off; slack is never silent."""
    ctl = _mid_move(robot)
    ctl.disable(force=True)
    ctl.sleep(0.5)
    slack = [f for f in ctl.faults if "BAND_SLACK" in f.names]
    assert slack and all(f.code == B.MERR_BAND_SLACK for f in slack), ctl.faults
    ctl.close()


def test_fclear_refuses_while_a_band_is_still_slack(robot):
    """Right after the forced disable a band is still slack: clear_faults() refuses with the band,
    its tension and f_min, and changes nothing; once the platform, swinging on its braked drums, has
    calmed down (measured: every band above 7 N 3.5 s after the disable) the same call clears."""
    ctl = _mid_move(robot)
    ctl.disable(force=True)
    for _ in range(200):
        ctl.sleep(ctl.cycle_time)
        if ctl.faults:
            break
    force = ctl.state().band_force
    assert ctl.faults and force.min() < robot.force_limits[:, 0].max()
    with pytest.raises(ControllerError) as refused:
        ctl.clear_faults()
    assert refused.value.code == B.COMMAND_REFUSED
    assert "still present" in str(refused.value) and "below f_min" in str(refused.value)
    assert ctl.faults
    for _ in range(16):
        ctl.sleep(0.5)
        if ctl.state().band_force.min() > 5.0:
            break
    ctl.clear_faults()
    assert ctl.faults == []
    ctl.close()


def test_fclear_refuses_while_a_software_limit_is_still_crossed(robot):
    """A software limit the move crossed: FCLEAR (here from an ACSPL+ buffer) fails while the motor
    stands beyond the limit — it would latch again at the next ENABLE — and clears once the limit is
    moved back."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    axis = int(robot.axes[2])
    original = ctl.variable("SRLIMIT", axis)
    tx = robot.transmission("full")
    target = robot.home_pose + [0.04, 0, 0, 0, 0, 0]
    midway = 0.5 * (tx.motor_lengths(robot.home_pose) + tx.motor_lengths(target))[2] * 1e3
    ctl.set_variable("SRLIMIT", axis, midway)
    ctl.move_to(target)
    ctl.wait()
    assert any("SRL" in f.names for f in ctl.faults), ctl.faults
    ctl.load_program(1, "FCLEAR\nSTOP\n")
    ctl.start(1)
    ctl.wait_program(1, timeout=0.1)
    status = ctl.program_status(1)
    assert status["error"] and "SRLIMIT" in status["error"], status
    assert ctl.faults
    ctl.set_variable("SRLIMIT", axis, original)
    ctl.clear_faults()
    assert ctl.faults == []
    ctl.close()
