"""Shared fixtures for the digital-twin tests: robots, fresh controllers, robot variants and run helpers."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import pytest

import hexaband
from hexaband.robot import robot_from_dict
from hexaband.sim import engine as E

MOTOR_CHANNELS = ("FVEL", "RPOS", "FPOS", "PE", "MST", "FAULT")
POSE_LETTERS = "xyzabc"


@pytest.fixture(scope="session")
def robot_variant(_default_raw):
    """``robot_variant(band, **fields)``: the default robot with fields of one band (1..6) replaced."""

    def make(band: int, **fields) -> hexaband.Robot:
        raw = copy.deepcopy(_default_raw)
        raw["bands"][band - 1].update(fields)
        return robot_from_dict(raw, source=f"default robot, band {band} with {fields}")

    return make


@pytest.fixture
def ctl(robot):
    """A fresh twin of the default robot: at home, at rest, motors disabled with brakes on."""
    controller = hexaband.connect("sim", robot=robot)
    yield controller
    controller.close()


@pytest.fixture
def enabled_ctl(ctl):
    """A fresh twin with its motors enabled and 20 ms of settling."""
    ctl.enable()
    ctl.sleep(0.02)
    return ctl


def motor_channels(robot: hexaband.Robot, variables=MOTOR_CHANNELS) -> list[str]:
    """Channel names of the given axis variables for each band's motor axis, band 1 first."""
    return [f"{v}({a})" for v in variables for a in robot.axes]


@dataclass
class Run:
    """A recorded stretch of a run: channel → samples, with stacked per-band views."""

    data: dict
    robot: hexaband.Robot

    @property
    def time(self) -> np.ndarray:
        return self.data["time"]

    def motors(self, variable: str) -> np.ndarray:
        """(6, n): an axis variable of each band's motor axis."""
        return np.stack([self.data[f"{variable}({a})"] for a in self.robot.axes])

    def forces(self) -> np.ndarray:
        """(6, n) band tensions, N."""
        return np.stack([self.data[f"band_force({k})"] for k in range(1, 7)])

    def pose_true(self) -> np.ndarray:
        """(n, 6) true platform pose, m and rad."""
        return np.stack([self.data[f"pose({c})"] for c in POSE_LETTERS], axis=1)

    def platform_velocity(self) -> np.ndarray:
        """(n, 6) platform twist [v (m/s), ω (rad/s)]."""
        return np.stack([self.data[f"velocity({c})"] for c in ("vx", "vy", "vz", "wx", "wy", "wz")], axis=1)

    def pose_command(self) -> np.ndarray:
        """(n, 6) commanded pose in user units (mm, deg) of X Y Z A B C."""
        return np.stack([self.data[f"{c}_APOS"] for c in "XYZABC"], axis=1)


ALL_CHANNELS = (["time"] + [f"band_force({k})" for k in range(1, 7)] + [f"pose({c})" for c in POSE_LETTERS]
                + [f"velocity({c})" for c in ("vx", "vy", "vz", "wx", "wy", "wz")]
                + [f"{c}_APOS" for c in "XYZABC"])


@pytest.fixture(scope="session")
def record_run():
    """``record_run(ctl, action, seconds)``: record every channel the tests use while ``action(ctl)`` runs
    (it may be None) and then ``seconds`` of simulated time more; returns a Run."""

    def run(controller, action, seconds: float) -> Run:
        channels = ALL_CHANNELS + motor_channels(controller.robot)
        recording = controller.record(channels)
        try:
            if action is not None:
                action(controller)
            controller.sleep(seconds)
        finally:
            recording.stop()
        return Run(recording.data, controller.robot)

    return run


STATE_ARRAYS = ("axr", "axi", "mot", "glob", "tables", "theta", "theta_dot", "brake", "body", "sensors")


@dataclass
class Snapshot:
    """Copies of every array that holds the twin's state: engine, servo, plant, sensors and time."""

    arrays: dict

    def changed(self, controller) -> list[str]:
        """Names of the arrays of ``controller`` that differ from the snapshot (NaN equals NaN), MERR
        aside: a refused motion command leaves its code there on purpose (sim/refusal.py)."""
        def state(name, array):
            if name != "axi":
                return array
            array = array.copy()
            array[:, E.MERR] = 0
            return array
        return [name for name, before in self.arrays.items()
                if not np.array_equal(state(name, before), state(name, getattr(controller, name)), equal_nan=True)]

    def assert_nothing_moves(self, controller, seconds: float = 0.05) -> None:
        """Nothing changed since the snapshot, and ``seconds`` later APOS and RPOS of every axis are
        still bit for bit the same with no motion running."""
        assert self.changed(controller) == [], "the twin's state changed"
        controller.sleep(seconds)
        assert not controller.moving
        for column in (E.APOS, E.RPOS):
            assert np.array_equal(controller.axr[:, column], self.arrays["axr"][:, column]), "APOS or RPOS changed"


@pytest.fixture(scope="session")
def snapshot():
    """``snapshot(ctl)``: a Snapshot of the twin's state, to show that a refused command changed nothing."""

    def take(controller) -> Snapshot:
        return Snapshot({name: np.array(getattr(controller, name), copy=True) for name in STATE_ARRAYS})

    return take


@pytest.fixture(scope="session")
def counts_per_metre(robot) -> np.ndarray:
    """Encoder counts per metre of motor length, per band (6,)."""
    return 1.0 / robot.transmission("full").metres_per_count


@pytest.fixture(scope="session")
def engine():
    """The engine module (column constants of ``axr``/``axi``)."""
    return E
