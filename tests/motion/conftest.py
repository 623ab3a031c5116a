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


class LinkLike:
    """A controller without streaming: move_to and state only (as a minimal SPiiPlus host link)."""

    def __init__(self, ctl):
        self._ctl = ctl
        self.moved = []

    def __getattr__(self, name):
        if name in ("move_along", "move_axes_along"):
            raise AttributeError(name)
        return getattr(self._ctl, name)

    def move_to(self, pose, limits=None):
        self.moved.append((np.asarray(pose), dict(limits or {})))
        return self._ctl.move_to(pose, limits)
