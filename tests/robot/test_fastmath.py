"""The vectorisable sincos against numpy, and batch inverse kinematics built on it against a numpy
reference, over ordinary, large, huge and special angles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hexaband
from hexaband.robot import kernels
from hexaband.robot.fastmath import SINCOS_MAX, sincos
from hexaband.robot.jit import njit
from hexaband.robot.rotation import matrix_from_angles


@njit(cache=True)
def _sincos_many(x, s, c):
    for j in range(x.shape[0]):
        s[j], c[j] = sincos(x[j])


def sincos_of(x) -> tuple[np.ndarray, np.ndarray]:
    x = np.ascontiguousarray(x, dtype=np.float64)
    s, c = np.empty_like(x), np.empty_like(x)
    _sincos_many(x, s, c)
    return s, c


def ulps(value, exact) -> np.ndarray:
    """|value − exact| in units of the last place of exact (of the smallest normal near zero)."""
    return np.abs(value - exact) / np.spacing(np.maximum(np.abs(exact), np.finfo(float).tiny))


def reference_lengths(robot, poses) -> np.ndarray:
    """|t + R·p_i − b_i| with numpy's sin and cos."""
    R = matrix_from_angles(poses[:, 3:])
    joints = poses[:, None, :3] + np.einsum("nij,kj->nki", R, robot.platform_joints)
    return np.linalg.norm(joints - robot.base_joints, axis=-1)


angles = st.one_of(st.floats(-10.0, 10.0), st.floats(-SINCOS_MAX, SINCOS_MAX),
                   st.sampled_from([0.0, -0.0, math.pi / 2, -math.pi, 3 * math.pi / 4, 5e-324, -1e-300]))


@settings(max_examples=300, deadline=None)
@given(st.lists(angles, min_size=1, max_size=64))
def test_sincos_within_two_ulps_of_numpy(xs):
    x = np.array(xs)
    s, c = sincos_of(x)
    assert np.all(np.abs(s - np.sin(x)) <= 2.3e-16) and np.all(np.abs(c - np.cos(x)) <= 2.3e-16)
    small = np.abs(x) <= 1e3   # where the reduction is exact, within one ulp relative as well
    assert np.all(ulps(s, np.sin(x))[small] <= 1.0) and np.all(ulps(c, np.cos(x))[small] <= 1.0)


def test_sincos_dense_sweep_and_special_values():
    x = np.random.default_rng(4).uniform(-SINCOS_MAX, SINCOS_MAX, 200_000)
    x = np.r_[x, np.linspace(-7.0, 7.0, 100_001), np.arange(-2000, 2001) * (math.pi / 4)]
    s, c = sincos_of(x)
    assert np.max(ulps(s, np.sin(x))) <= 2.0 and np.max(ulps(c, np.cos(x))) <= 2.0
    s, c = sincos_of([0.0, -0.0, 1e-310, -1e-310])
    assert np.array_equal(np.signbit(s), [False, True, False, True]) and np.all(c == 1.0)
    s, c = sincos_of([np.nan, np.inf, -np.inf])
    assert np.all(np.isnan(s)) and np.all(np.isnan(c))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05),
                          angles, angles, st.one_of(angles, st.floats(-1e12, 1e12))), min_size=1, max_size=40))
def test_inverse_equals_numpy_reference(robot, rows):
    """Angles of any size, huge ones (past SINCOS_MAX, the library fallback) too, to 1e-12 m."""
    poses = robot.home_pose + np.array(rows)
    assert np.max(np.abs(robot.inverse(poses) - reference_lengths(robot, poses))) <= 1e-12


def test_batch_kernels_agree_and_flag_non_finite(robot):
    """The parallel and the serial kernel give identical lengths, blocks and their remainders alike;
    both report a non-finite length, and inverse then names the pose value."""
    rng = np.random.default_rng(7)
    n = 3 * kernels.IK_BLOCK * 5 + 17
    poses = robot.home_pose + np.c_[rng.uniform(-0.05, 0.05, (n, 3)), rng.uniform(-4.0, 4.0, (n, 3))]
    poses[[5, 700], 4] = [2e6, -3e7]   # beyond SINCOS_MAX: library sin and cos for those poses
    parallel, serial = np.empty_like(poses), np.empty_like(poses)
    assert not kernels.lengths_kernel(poses, robot.base_joints, robot.platform_joints, parallel)
    assert not kernels.lengths_serial(poses, robot.base_joints, robot.platform_joints, serial)
    assert np.array_equal(parallel, serial)
    assert np.max(np.abs(parallel - reference_lengths(robot, poses))) <= 1e-12
    poses[n - 3, 1] = np.inf
    assert kernels.lengths_kernel(poses, robot.base_joints, robot.platform_joints, parallel)
    assert kernels.lengths_serial(poses[n - 10:], robot.base_joints, robot.platform_joints, serial[n - 10:])
    with pytest.raises(hexaband.InputError, match=rf"poses\[{n - 3}, 1\] = inf"):
        robot.inverse(poses)
    with pytest.raises(hexaband.InputError, match=r"poses\[1, 3\] = nan"):
        robot.inverse(np.array([robot.home_pose, [0.0, 0.0, -0.5, np.nan, 0.0, 0.0]]))
