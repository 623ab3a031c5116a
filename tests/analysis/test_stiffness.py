"""Stiffness, mass and modes: 1-DOF cases, the symmetric home pose by hand, the tension stiffness by
finite differences, and the closed-loop model against the lumped one where they must agree."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband as hb
from hexaband.analysis.stiffness import damped_modes, linear_model
from hexaband.analysis.stiffness import (band_stiffness, drum_masses, geometric_stiffness, linearise_bands, modes_at,
                                         natural_modes, servo_stiffness, series_stiffness)
from hexaband.errors import InputError
from hexaband.robot.rotation import matrix_from_angles
from hexaband.robot.drive import drive_parameters


@pytest.fixture(scope="module")
def stiff_robot():
    return hb.load_robot()


def test_one_dof_spring_mass_and_batches():
    k, m = 4.0e5, 2.5
    modes = natural_modes([[k]], [[m]])
    assert modes.frequencies_hz[0] == pytest.approx(np.sqrt(k / m) / (2 * np.pi), rel=1e-12)
    K = np.array([[[k]], [[4 * k]]])
    M = np.array([[[m]], [[m]]])
    f = natural_modes(K, M).frequencies_hz[:, 0]
    assert f[1] / f[0] == pytest.approx(2.0, rel=1e-12)
    # Two masses on springs, ascending and M-orthonormal shapes.
    K2 = np.array([[2 * k, -k], [-k, k]])
    M2 = np.diag([m, m])
    two = natural_modes(K2, M2)
    expected = np.sqrt(k / m * np.array([(3 - np.sqrt(5)) / 2, (3 + np.sqrt(5)) / 2])) / (2 * np.pi)
    np.testing.assert_allclose(two.frequencies_hz, expected, rtol=1e-12)
    np.testing.assert_allclose(two.shapes.T @ M2 @ two.shapes, np.eye(2), atol=1e-12)


def test_series_stiffness_and_errors():
    assert series_stiffness(2.0, 2.0) == pytest.approx(1.0)
    assert series_stiffness(3.0, np.inf) == pytest.approx(3.0)
    with pytest.raises(InputError, match="shapes"):
        natural_modes(np.eye(2), np.eye(3))
    with pytest.raises(InputError, match="drive"):
        modes_at(hb.load_robot(), hb.load_robot().home_pose, drive="magnetic")


def _home_sums(robot):
    bands = linearise_bands(robot, robot.home_pose)
    params = drive_parameters(robot)
    u_z = bands.direction[:, 2]
    twist_z = np.cross(bands.arm, bands.direction)[:, 2]
    return bands, params, u_z, twist_z


def test_home_vertical_and_twist_modes_by_hand(stiff_robot):
    """At the symmetric home pose the vertical translation and the turn about z are modes of their
    own: ω_z² = Σ k_i·u_iz² / (m + Σ m_d·u_iz²), ω_c² = Σ k_i·(a_i × u_i)_z² / (I_zz + Σ m_d·(a_i × u_i)_z²)."""
    robot = stiff_robot
    bands, params, u_z, twist_z = _home_sums(robot)
    k_band = band_stiffness(robot, bands.free_length)
    assert k_band[0] == pytest.approx(2e11 * 0.012 * 0.0002 / bands.free_length[0])
    cases = {"brake": (k_band, np.zeros(6)),
             "servo": (series_stiffness(k_band, servo_stiffness(robot, params, bands.slope)),
                       drum_masses(params, bands.slope))}
    for drive, (k, md) in cases.items():
        f_z = np.sqrt(np.sum(k * u_z**2) / (robot.mass + np.sum(md * u_z**2))) / (2 * np.pi)
        f_c = np.sqrt(np.sum(k * twist_z**2) / (robot.inertia[2, 2] + np.sum(md * twist_z**2))) / (2 * np.pi)
        modes = modes_at(robot, robot.home_pose, drive=drive, geometric=False, params=params)
        dominant = np.argmax(np.abs(modes.shapes), axis=0)
        got_z = modes.frequencies_hz[list(dominant).index(2)]
        got_c = modes.frequencies_hz[list(dominant).index(5)]
        assert got_z == pytest.approx(f_z, rel=2e-3), drive
        assert got_c == pytest.approx(f_c, rel=2e-3), drive


def test_servo_stiffness_from_the_gains(stiff_robot):
    """k_s = (N/s)(r_nom/s)·K_V·(K_P + K_I): the in-phase part of the cascade's dynamic stiffness."""
    robot = stiff_robot
    bands, params, _, _ = _home_sums(robot)
    s = bands.slope
    omega = 2 * np.pi * np.array([5.0, 50.0, 500.0])
    for w in omega:
        Z = (params.belt / s) * (robot.nominal_radius / s) * params.velocity_gain * (
            1 + params.velocity_integrator / (1j * w)) * (params.position_gain + 1j * w)
        np.testing.assert_allclose(Z.real, servo_stiffness(robot, params, s), rtol=1e-12)


def test_geometric_stiffness_matches_finite_differences(stiff_robot):
    """K_g = −∂w/∂x of the band and weight wrench with fixed tensions and departure points."""
    robot = stiff_robot
    pose = robot.home_pose + np.array([0.02, -0.01, 0.03, 0.1, -0.05, 0.08])
    bands = linearise_bands(robot, pose)
    tx = robot.transmission("full").bands(pose)
    departure, f = tx.departure_point, bands.tension

    def wrench(twist: np.ndarray) -> np.ndarray:
        R = _rotation(twist[3:]) @ matrix_from_angles(pose[3:])
        t = pose[:3] + twist[:3]
        joint = t + robot.platform_joints @ R.T
        u = (joint - departure) / np.linalg.norm(joint - departure, axis=1, keepdims=True)
        arm = joint - t
        band = -(f[:, None] * np.hstack([u, np.cross(arm, u)])).sum(0)
        weight = robot.mass * robot.gravity
        return band + np.r_[weight, np.cross(R @ robot.centre_of_mass, weight)]

    h = 1e-6
    fd = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd[:, j] = -(wrench(e) - wrench(-e)) / (2 * h)
    np.testing.assert_allclose(geometric_stiffness(robot, bands), fd, atol=2e-3 * np.abs(fd).max())


def _rotation(phi: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(phi)
    if angle == 0:
        return np.eye(3)
    k = phi / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_batched_modes_equal_scipy_eigh(stiff_robot):
    from scipy import linalg

    from hexaband.analysis.stiffness import mass_matrix, stiffness_matrix

    robot = stiff_robot
    bands = linearise_bands(robot, robot.home_pose)
    params = drive_parameters(robot)
    K, M = stiffness_matrix(robot, bands, params), mass_matrix(robot, bands, params)
    lam, vec = linalg.eigh(K, M)
    modes = natural_modes(K, M)
    np.testing.assert_allclose(modes.frequencies_hz, np.sqrt(lam) / (2 * np.pi), rtol=1e-10)
    np.testing.assert_allclose(np.abs(modes.shapes), np.abs(vec), atol=1e-8 * np.abs(vec).max())


def test_tension_stiffness_is_small_and_modes_map_over_poses(stiff_robot):
    robot = stiff_robot
    with_g = modes_at(robot, robot.home_pose, geometric=True).frequencies_hz
    without = modes_at(robot, robot.home_pose, geometric=False).frequencies_hz
    np.testing.assert_allclose(with_g, without, rtol=5e-3)
    poses = robot.home_pose + np.array([[0, 0, 0, 0, 0, 0], [0, 0, 0.1, 0, 0, 0], [0.05, 0, 0, 0, 0, 0]])
    batch = modes_at(robot, poses).frequencies_hz
    assert batch.shape == (3, 6) and np.all(np.diff(batch, axis=-1) >= 0)
    np.testing.assert_allclose(batch[0], with_g, rtol=1e-12)


def test_closed_loop_brake_model_agrees_with_the_lumped_model(stiff_robot):
    """With the drums locked the state-space model is the 6-DOF one plus light band damping."""
    robot = stiff_robot
    lumped = modes_at(robot, robot.home_pose, drive="brake").frequencies_hz
    for discrete in (False, True):
        loop = damped_modes(linear_model(robot, robot.home_pose, "brake"), discrete=discrete)
        np.testing.assert_allclose(loop.natural_hz, lumped, rtol=2e-3)
        assert np.all(loop.damping_ratio < 0.05)
    servo = damped_modes(linear_model(robot, robot.home_pose, "servo"))
    assert np.all(servo.damping_ratio > 0) and np.all(np.diff(servo.natural_hz) >= 0)
