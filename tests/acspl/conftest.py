"""Fixtures of the ACSPL+ tests: a fresh twin, and the paper's inverse-kinematics listing with its constants."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband
from hexaband.acspl.paper import paper_listing, paper_program

PAPER_LISTING = paper_listing()


@pytest.fixture(scope="session")
def acspl_robot() -> hexaband.Robot:
    """The packaged default robot (the ACSPL+ tests' own copy)."""
    return hexaband.load_robot()


@pytest.fixture
def acspl_ctl(acspl_robot):
    """A fresh twin for one ACSPL+ test: at home, motors disabled."""
    controller = hexaband.connect("sim", robot=acspl_robot)
    yield controller
    controller.close()


@pytest.fixture(scope="session")
def acspl_paper_joints(acspl_robot) -> tuple[np.ndarray, np.ndarray]:
    """Planar joints (mm, shape (6, 2)) for the paper's listing: the packaged robot's x, y."""
    return acspl_robot.platform_joints[:, :2] * 1e3, acspl_robot.base_joints[:, :2] * 1e3


@pytest.fixture(scope="session")
def acspl_paper_listing() -> str:
    """The paper's listing as printed (no declarations)."""
    return PAPER_LISTING


@pytest.fixture(scope="session")
def acspl_paper_program():
    """``acspl_paper_program(platform_mm, base_mm)``: the listing with its declarations and constants."""
    return paper_program
