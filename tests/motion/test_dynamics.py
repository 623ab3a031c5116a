"""The vectorised inverse dynamics behind the band-force and torque checks."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.motion.dynamics import angular_motion, band_tensions, drive_of
from hexaband.robot.rotation import matrix_from_angles

RNG = np.random.default_rng(5)


def random_states(robot, n=20):
    poses = robot.home_pose + RNG.uniform(-1, 1, (n, 6)) * [0.03, 0.03, 0.03, 0.1, 0.1, 0.1]
    rates = RNG.uniform(-1, 1, (n, 6)) * [0.1, 0.1, 0.1, 0.5, 0.5, 0.5]
    accelerations = RNG.uniform(-1, 1, (n, 6)) * [1.0, 1.0, 1.0, 3.0, 3.0, 3.0]
    return poses, rates, accelerations


def test_newton_euler_balance_with_velocity(robot):
    """Σ band forces + weight = m·a_c and the moments about the centre of mass = I·α + ω × I·ω."""
    poses, rates, accelerations = random_states(robot)
    state = robot.transmission("full").bands(poses)
    static, dynamic = band_tensions(robot, poses, rates, accelerations, state)
    f = static + dynamic
    omega, alpha = angular_motion(poses, rates, accelerations)
    R = matrix_from_angles(poses[:, 3:])
    rc = np.einsum("nij,j->ni", R, robot.centre_of_mass)
    a_c = accelerations[:, :3] + np.cross(alpha, rc) + np.cross(omega, np.cross(omega, rc))
    pull = -f[..., None] * state.direction                      # band forces on the platform (towards the drums)
    total = pull.sum(axis=1) + robot.mass * robot.gravity
    assert np.allclose(total, robot.mass * a_c, atol=1e-9)
    com = poses[:, :3] + rc
    moment = np.cross(state.joint - com[:, None], pull).sum(axis=1)
    inertia = R @ robot.inertia @ np.swapaxes(R, -1, -2)
    expected = np.einsum("nij,nj->ni", inertia, alpha) + np.cross(omega, np.einsum("nij,nj->ni", inertia, omega))
    assert np.allclose(moment, expected, atol=1e-9)


def test_angular_velocity_matches_finite_differences_of_the_rotation(robot):
    poses, rates, accelerations = random_states(robot, 5)
    h = 1e-6
    omega, alpha = angular_motion(poses, rates, accelerations)
    R0 = matrix_from_angles(poses[:, 3:])
    R1 = matrix_from_angles(poses[:, 3:] + h * rates[:, 3:])
    W = (R1 - R0) / h @ np.swapaxes(R0, -1, -2)
    assert np.allclose(np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1), omega, atol=1e-5)
    later = poses + h * rates
    omega_later, _ = angular_motion(later, rates + h * accelerations, accelerations)
    assert np.allclose((omega_later - omega) / h, alpha, atol=1e-4)


def test_holding_torque_is_tension_times_radius_over_belt(robot):
    drive = drive_of(robot)
    state = robot.transmission("full").bands(robot.home_pose[None])
    f = robot.check(robot.home_pose[None]).values["band_force"]
    torque = drive.torques(np.zeros((1, 6)), np.zeros((1, 6)), f, state.radius)
    assert np.allclose(torque, f * state.radius / robot.belt_ratio)


def test_motion_check_at_the_elastic_level(robot):
    """The planner's feasibility check can run on the elastic level's motor lengths."""
    from hexaband.motion.feasibility import check_motion

    times = np.linspace(0.0, 1.0, 101)
    poses = robot.home_pose + np.outer(np.sin(np.pi * times) ** 2, [0.01, -0.005, 0.01, 0.02, 0.0, 0.03])
    rates = np.gradient(poses, times, axis=0)
    accelerations = np.gradient(rates, times, axis=0)
    rigid = check_motion(robot, times, poses, rates, accelerations)
    elastic = check_motion(robot, times, poses, rates, accelerations, level="elastic")
    np.testing.assert_allclose(elastic.motor_lengths, robot.transmission("elastic").motor_lengths(poses), rtol=0,
                               atol=1e-15)
    stretch = rigid.motor_lengths - elastic.motor_lengths
    assert np.all((stretch > 1e-6) & (stretch < 1e-4))       # the bands' stretch, micrometres
    assert elastic.ok == rigid.ok


def test_tensions_along_equal_the_statics_with_the_euler_rate_map(robot):
    """The one-pass tensions of a trajectory equal ``statics.band_tensions`` with ω = E·ė and
    α = E·ë + Ė·ė from ``rotation.rate_map`` (numpy), to rounding."""
    from hexaband.robot import statics
    from hexaband.robot.rotation import rate_map

    poses, rates, accelerations = random_states(robot, 40)
    state = robot.transmission("full").bands(poses)
    E = rate_map(poses[:, 3:])
    a, b = poses[:, 3], poses[:, 4]
    da, db, dc = rates[:, 3], rates[:, 4], rates[:, 5]
    dcol1 = np.stack([-np.cos(a) * da, -np.sin(a) * da, 0.0 * a], axis=-1)
    dcol2 = np.stack([-np.sin(a) * np.cos(b) * da - np.cos(a) * np.sin(b) * db,
                      np.cos(a) * np.cos(b) * da - np.sin(a) * np.sin(b) * db, -np.cos(b) * db], axis=-1)
    omega = np.einsum("nij,nj->ni", E, rates[:, 3:])
    alpha = np.einsum("nij,nj->ni", E, accelerations[:, 3:]) + dcol1 * db[:, None] + dcol2 * dc[:, None]
    static = statics.band_tensions(robot, poses, state.direction, state.joint)
    dynamic = statics.band_tensions(robot, poses, state.direction, state.joint,
                                    np.concatenate([accelerations[:, :3], alpha], axis=-1),
                                    np.concatenate([rates[:, :3], omega], axis=-1), gravity_scale=0.0)
    got_static, got_dynamic = band_tensions(robot, poses, rates, accelerations, state)
    np.testing.assert_array_equal(got_static, static)
    np.testing.assert_allclose(got_dynamic, dynamic, rtol=1e-12, atol=1e-9)
    got_omega, got_alpha = angular_motion(poses, rates, accelerations)
    np.testing.assert_allclose(got_omega, omega, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got_alpha, alpha, rtol=0, atol=1e-14)


@pytest.mark.parametrize("times", [np.arange(9) * 1e-3, np.linspace(0.0, 0.01, 9),
                                   np.cumsum([0.0, 1e-3, 2e-3, 1e-3, 1.5e-3, 1e-3, 3e-3])],
                         ids=["cycles", "uniform", "uneven"])
def test_band_space_derivative_is_numpy_gradient_to_the_bit(times):
    """The check's derivative is ``np.gradient(values, times, axis=0)`` exactly, on uneven, uniform
    and cycle-sampled times (whose steps differ by rounding)."""
    from hexaband.motion.feasibility import _derivative

    values = np.random.default_rng(3).normal(size=(len(times), 6))
    np.testing.assert_array_equal(_derivative(values, times), np.gradient(values, times, axis=0))
    np.testing.assert_array_equal(_derivative(values[:2], times[:2]), np.zeros((2, 6)))
