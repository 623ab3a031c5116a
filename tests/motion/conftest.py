"""Shared fixtures of the motion tests: the packaged robot, a copy without the twin's model
feed-forward (for host-side streaming), and enabled twins."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import hexaband
from hexaband.robot import Robot, default_robot_path
from hexaband.robot.model import robot_from_dict


@pytest.fixture(scope="session")
def robot() -> Robot:
    return hexaband.load_robot()


@pytest.fixture(scope="session")
def robot_no_ff() -> Robot:
    """The packaged robot with ``[controller] model_feedforward = false`` (host-side streaming on the twin)."""
    raw = tomllib.loads(default_robot_path().read_text(encoding="utf-8"))
    raw["controller"] = {"model_feedforward": False}
    return robot_from_dict(raw, "default without model feed-forward")


def enabled(robot: Robot):
    """A fresh twin of ``robot``, motors enabled, at home."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    return ctl
