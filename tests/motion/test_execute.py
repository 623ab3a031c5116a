"""Running plans on the twin: controller-side and host-side reach the same pose; refusals move nothing."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.motion import (ExecutionError, InfeasibleMotionError, PoseLimits, circle, execute, plan_curve,
                             plan_path, plan_ptp)
from .conftest import enabled

OFFSET = np.array([0.03, 0.01, 0.02, 0.1, 0.05, 0.0])
SAME_POSE_M = 1e-7       # m: controller- and host-side end poses agree to 0.1 µm ...
SAME_POSE_RAD = 1e-6     # rad: ... and 1 µrad (measured: ~1e-11 m, ~1e-10 rad)
HOST_FF_GAP_M = 5e-6     # m: with feed-forward on the controller side only (measured 1.3 µm) ...
HOST_FF_GAP_RAD = 1e-5   # rad: ... and 3.8 µrad


def run(robot, mode, make_plan):
    ctl = enabled(robot)
    plan = make_plan(ctl.state().pose_command)
    done = execute(ctl, plan, mode, settle=0.2)
    return ctl, plan, done


@pytest.mark.parametrize("make", [lambda r, s: plan_ptp(r, s, s + OFFSET),
                                  lambda r, s: plan_curve(r, circle(s - [0.02, 0, 0, 0, 0, 0], 0.02),
                                                          PoseLimits(0.3, 3.0, 60.0, 1.0, 10.0, 200.0))],
                         ids=["ptp", "circle"])
def test_controller_side_and_host_side_reach_the_same_pose(robot_no_ff, make):
    ends, errors = {}, {}
    for mode in ("controller", "host"):
        ctl, plan, done = run(robot_no_ff, mode, lambda s: make(robot_no_ff, s))
        assert not ctl.faults and done.mode == mode
        ends[mode], errors[mode] = done.final_pose, done.max_tracking_error_m
        assert np.linalg.norm(done.final_pose[:3] - plan.end[:3]) < 50e-6      # both near the target (servo)
        if mode == "host":
            # The default connect is back: #DEFCON clear and the pose axes carry the pose again.
            assert all(ctl.variable("MFLAGS", int(a)) == 0 for a in robot_no_ff.axes)
            assert np.allclose(ctl.state().pose_command, done.final_pose, atol=5e-5)
    gap = ends["controller"] - ends["host"]
    assert np.all(np.abs(gap[:3]) < SAME_POSE_M) and np.all(np.abs(gap[3:]) < SAME_POSE_RAD)
    assert errors["host"] == pytest.approx(errors["controller"], rel=0.05, abs=1e-6)


def test_a_plan_after_a_host_side_move_joins_the_re_read_command(robot_no_ff):
    ctl, plan, _ = run(robot_no_ff, "host", lambda s: plan_ptp(robot_no_ff, s, s + OFFSET))
    back = plan_ptp(robot_no_ff, plan.end, robot_no_ff.home_pose)      # from the plan's end, not the command
    done = execute(ctl, back, "controller", settle=0.2)
    assert not ctl.faults and np.linalg.norm(done.final_pose[:3] - robot_no_ff.home_pose[:3]) < 50e-6


def test_controller_side_path_tracks_within_tens_of_micrometres(robot):
    wp = robot.home_pose + np.array([[0, 0, 0, 0, 0, 0], [0.02, 0, 0, 0, 0, 0], [0.02, 0.02, 0, 0, 0, 0]])
    ctl = enabled(robot)
    start = ctl.state().pose_command
    plan = plan_path(robot, wp - robot.home_pose + start, blend=0.005)
    fractions = []
    done = execute(ctl, plan, "controller", progress=fractions.append)
    assert not ctl.faults and done.samples > 10
    assert 0 < done.max_tracking_error_m < 100e-6
    assert fractions[-1] == 1.0 and np.all(np.diff(fractions) >= 0)
    # VEL of the pose axes is restored after the stream.
    assert ctl.variable("VEL", 0) == 100.0


def test_infeasible_plans_are_refused_before_anything_moves(robot):
    ctl = enabled(robot)
    start = ctl.state().pose_command
    plan = plan_ptp(robot, start, start + OFFSET, PoseLimits(1.0, 30.0, 2000.0, 5.0, 100.0, 5000.0),
                    on_violation="refuse")
    t0 = ctl.time
    with pytest.raises(InfeasibleMotionError) as info:
        execute(ctl, plan)
    assert any("band_force" in r for r in info.value.reasons)
    assert ctl.time == t0 and not ctl.moving and np.allclose(ctl.state().pose_command, start)


def test_host_side_on_the_default_twin_reaches_the_controller_side_pose(robot):
    """With the model feed-forward on (the default), controller-side runs with it and host-side
    streaming without it (the pose axes then carry motor lengths); both end on the target, within
    HOST_FF_GAP_M / HOST_FF_GAP_RAD of each other, without faults, and the default connect is back."""
    ends = {}
    for mode in ("controller", "host"):
        ctl, plan, done = run(robot, mode, lambda s: plan_ptp(robot, s, s + OFFSET))
        assert not ctl.faults, ctl.faults
        assert np.linalg.norm(done.final_pose[:3] - plan.end[:3]) < 50e-6
        ends[mode] = done.final_pose
    assert all(ctl.variable("MFLAGS", int(a)) == 0 for a in robot.axes) and ctl.enabled.all()
    gap = ends["controller"] - ends["host"]
    assert np.all(np.abs(gap[:3]) < HOST_FF_GAP_M) and np.all(np.abs(gap[3:]) < HOST_FF_GAP_RAD)


def test_a_plan_from_elsewhere_is_refused(robot):
    ctl = enabled(robot)
    plan = plan_ptp(robot, ctl.state().pose_command + [0.001, 0, 0, 0, 0, 0], ctl.state().pose_command + OFFSET)
    with pytest.raises(ExecutionError, match="pose command"):
        execute(ctl, plan)


def test_a_path_runs_over_a_real_link(robot):
    """A blended path streams over TCP (PATH/POINT/ENDS) and ends at its last waypoint."""
    from hexaband import connect
    from hexaband.link import TwinServer

    with TwinServer(robot, port=0, realtime=False) as server:
        link = connect(f"acs://127.0.0.1:{server.address[1]}", robot=robot)
        try:
            link.enable()
            start = link.state().pose_command
            plan = plan_path(robot, [start, start + OFFSET, start + 0.5 * OFFSET], blend=0.003)
            done = execute(link, plan, "controller", settle=0.2)
            assert not link.faults and np.linalg.norm(done.final_pose[:3] - plan.end[:3]) < 50e-6
        finally:
            link.close()
