"""Plans executed over the text-protocol link (PATH/POINT/ENDS streaming) against the twin server."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband
from hexaband.link import TwinServer
from hexaband.motion import execute, plan_ptp

OFFSET = np.array([0.02, 0.01, 0.015, 0.05, 0.0, 0.03])


@pytest.fixture
def link(robot):
    with TwinServer(robot, port=0, realtime=False) as server:
        ctl = hexaband.connect(server.url, robot=robot)
        ctl.enable()
        yield ctl
        ctl.close()


@pytest.mark.parametrize("mode", ["controller", "host"])
def test_streamed_over_the_link_the_move_ends_where_the_in_process_one_does(robot, link, mode):
    """Controller-side (pose axes) and host-side (motor lengths with #DEFCON) streaming over TCP end on
    the target within 50 µm, without faults, with the default connect restored, and after 2 s of
    settling within 1 µm / 2 µrad of the same plan run in process (measured 0.2 µm / 0.5 µrad; right
    after a 0.2 s settle the servo's integrator is still creeping by up to 14 µm)."""
    start = link.state().pose_command
    plan = plan_ptp(robot, start, start + OFFSET)
    done = execute(link, plan, mode, settle=0.2)
    assert not link.faults, link.faults
    assert np.linalg.norm(done.final_pose[:3] - plan.end[:3]) < 50e-6
    assert all(link.variable("MFLAGS", int(a)) == 0 for a in robot.axes)
    with hexaband.connect("sim", robot=robot) as local:
        local.enable()
        execute(local, plan_ptp(robot, local.state().pose_command, start + OFFSET), mode, settle=0.2)
        local.sleep(2.0)
        here_pose = local.state().pose_feedback
    done_pose = link.state().pose_feedback
    gap = done_pose - here_pose
    assert np.all(np.abs(gap[:3]) < 1e-6) and np.all(np.abs(gap[3:]) < 2e-6), gap
