"""The vectorised inverse dynamics behind the band-force and torque checks."""

from __future__ import annotations

import numpy as np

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
