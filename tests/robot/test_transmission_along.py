"""The trajectory variant of the band evaluation (``evaluate(poses, along=True)``): the full level's
Newton warm-starts from the samples before and must give the cold solve's results."""

import numpy as np
import pytest

from hexaband.motion.profile import jerk_limited
from hexaband.robot import kernels as K

OFFSET = np.array([0.04, -0.02, 0.02, 0.12, -0.08, 0.15])   # m and rad, a large PTP of the default robot


def _ptp(robot, offset=OFFSET):
    home = np.asarray(robot.home_pose, float)
    s = jerk_limited(home, home + offset, np.full(6, 0.1), np.full(6, 1.0), np.full(6, 10.0), 1e-3)
    return s.poses


def _assert_same(robot, level, poses):
    tr = robot.transmission(level)
    cold, warm = tr.evaluate(poses), tr.evaluate(poses, along=True)
    # Columns from AUX_WORK on are the elastic level's scratch, not results.
    for a, b in zip((cold[0], cold[1], cold[2][..., :K.AUX_WORK]), (warm[0], warm[1], warm[2][..., :K.AUX_WORK])):
        assert np.array_equal(np.isnan(a), np.isnan(b))
        assert np.nanmax(np.abs(a - b)) <= 1e-12
    drum = warm[2][..., K.AUX_DRUM_ANGLE]
    assert np.nanmax(np.abs(drum - cold[2][..., K.AUX_DRUM_ANGLE])) * robot.nominal_radius.max() <= 1e-12


@pytest.mark.parametrize("level", ["ideal", "winding", "full", "elastic"])
def test_ptp_along_equals_cold(robot, level):
    _assert_same(robot, level, _ptp(robot))


def test_circle_and_coarse_samples(robot):
    """A 35 mm circle of 5000 samples, the same circle at 50 samples (far from the previous guess),
    and a pose outside the geometry in the middle (NaN, after which the next sample starts cold)."""
    home = np.asarray(robot.home_pose, float)
    for n in (5000, 50):
        phase = np.linspace(0.0, 2 * np.pi, n)
        poses = np.tile(home, (n, 1))
        poses[:, 0] += 0.035 * np.cos(phase)
        poses[:, 1] += 0.035 * np.sin(phase)
        poses[:, 5] += 0.1 * np.sin(phase)
        _assert_same(robot, "full", poses)
    poses = _ptp(robot)[::50].copy()
    mid = poses[len(poses) // 2]
    # Move the platform until ball joint 1 sits on its base joint (on the hinge axis): no geometry.
    mid[:3] += robot.base_joints[0] - robot.transmission("full").bands(mid).joint[0]
    _assert_same(robot, "full", poses)
    assert np.isnan(robot.transmission("full").evaluate(poses, along=True)[0][len(poses) // 2]).any()


def test_bands_along_shape(robot):
    """``bands(along=True)`` keeps the (..., 6) shape of the poses, in C order along the trajectory."""
    poses = _ptp(robot)[:40].reshape(4, 10, 6)
    a, b = robot.transmission("full").bands(poses), robot.transmission("full").bands(poses, along=True)
    assert b.motor_length.shape == (4, 10, 6)
    assert np.max(np.abs(a.direction - b.direction)) <= 1e-12
    assert np.array_equal(a.counts, b.counts)
