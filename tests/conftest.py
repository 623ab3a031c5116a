"""Suite-wide set-up: compile the numba kernels once, before any test measures time.

On a fresh clone the kernels are compiled on first use (tens of seconds on a small machine) and
cached; tests that run the twin against the wall clock (the link server, the watchdog) would
otherwise pay that inside their timeouts.
"""

from __future__ import annotations

import pytest

import hexaband


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    robot = hexaband.load_robot()
    robot.forward(robot.inverse(robot.home_pose))
    robot.transmission("full").pose_from_counts(robot.transmission("full").counts(robot.home_pose))
    with hexaband.connect("sim", robot=robot) as ctl:
        ctl.enable()
        ctl.move_to(robot.home_pose + [0.001, 0, 0, 0, 0, 0])
        ctl.record(["time", "FPOS(0)"]).stop()
        ctl.halt()
        ctl.wait()
