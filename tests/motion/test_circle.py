"""The quintic-scaled circle used by `hexaband demo`: ends at rest, stays within its speed bound."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband
from hexaband.motion import QUINTIC_PEAK_RATE, circle_duration, circle_poses, quintic

HOME = np.array([0.0, 0.0, -0.6, 0.0, 0.0, 0.0])


def test_quintic_ends_and_peak_rate():
    tau = np.linspace(0.0, 1.0, 100_001)
    s = quintic(tau)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(s) >= 0.0)
    rate = np.gradient(s, tau)
    assert rate.max() == pytest.approx(QUINTIC_PEAK_RATE, rel=1e-6)
    assert abs(rate[0]) < 1e-6 and abs(rate[-1]) < 1e-6


def test_circle_stays_on_the_circle_and_under_the_speed():
    radius, cycle, speed = 0.035, 1e-3, 0.08
    poses = circle_poses(HOME, radius, cycle, speed)
    assert len(poses) - 1 == int(np.ceil(circle_duration(radius, speed) / cycle))
    assert np.allclose(np.hypot(poses[:, 0] - HOME[0], poses[:, 1] - HOME[1]), radius)
    assert np.all(poses[:, 2:] == HOME[2:])
    assert np.allclose(poses[0], HOME + [radius, 0, 0, 0, 0, 0]) and np.allclose(poses[-1], poses[0])
    step = np.abs(np.diff(poses[:, :2], axis=0)).max()
    assert step <= speed * cycle and step > 0.95 * speed * cycle
    # It starts and ends at rest: the first and last steps are tiny.
    assert np.abs(poses[1, :2] - poses[0, :2]).max() < 1e-3 * speed * cycle


def test_circle_is_reachable_on_the_packaged_robot():
    robot = hexaband.load_robot()
    poses = circle_poses(robot.home_pose, 0.035, 1e-3, 0.08)
    assert robot.check(poses[::50]).ok.all()


@pytest.mark.parametrize("kwargs", [{"radius": 0.0}, {"max_speed": -1.0}, {"cycle_time": 0.0},
                                    {"turns": float("nan")}])
def test_bad_arguments_name_themselves(kwargs):
    args = {"centre": HOME, "radius": 0.03, "cycle_time": 1e-3, "max_speed": 0.08, **kwargs}
    with pytest.raises(hexaband.InputError, match=next(iter(kwargs))):
        circle_poses(**args)
