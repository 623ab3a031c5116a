"""Suite-wide fixtures: the packaged robot and its file as a dict; the numba kernels compiled once, first.

On a fresh clone the kernels are compiled on first use (tens of seconds on a small machine) and
cached; tests that run the twin against the wall clock (the link server, the watchdog) would
otherwise pay that inside their timeouts. A run whose every test is marked ``no_kernels`` (the
source-only tests, such as the layer test) skips the compile.
"""

from __future__ import annotations

import copy
import tomllib

import pytest

import hexaband
from hexaband.robot import default_robot_path


@pytest.fixture(autouse=True)
def _scratch_directory(tmp_path, monkeypatch):
    """Every test runs in a scratch directory: what a command writes by default (out/...) never lands in
    the checkout (tests name the checkout's files from their own path, never from the working directory)."""
    monkeypatch.chdir(tmp_path)


@pytest.fixture(scope="session")
def robot() -> hexaband.Robot:
    """The packaged default robot."""
    return hexaband.load_robot()


@pytest.fixture(scope="session")
def _default_raw() -> dict:
    return tomllib.loads(default_robot_path().read_text(encoding="utf-8"))


@pytest.fixture
def raw(_default_raw) -> dict:
    """A fresh deep copy of the default robot file as a dict, free to edit."""
    return copy.deepcopy(_default_raw)


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels(request) -> None:
    if all(item.get_closest_marker("no_kernels") for item in request.session.items):
        return
    robot = hexaband.load_robot()
    robot.forward(robot.inverse(robot.home_pose))
    robot.transmission("full").pose_from_counts(robot.transmission("full").counts(robot.home_pose))
    with hexaband.connect("sim", robot=robot) as ctl:
        ctl.enable()
        ctl.move_to(robot.home_pose + [0.001, 0, 0, 0, 0, 0])
        ctl.record(["time", "FPOS(0)"]).stop()
        ctl.halt()
        ctl.wait()
