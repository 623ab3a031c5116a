"""The elastic level: bands stretched by the static tensions, in exact agreement with the twin's plant."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexaband.robot import kernels as K
from hexaband.robot import robot_from_dict, sample_poses
from hexaband.robot.statics import tensions_at
from hexaband.robot.drive import drive_parameters
from hexaband.sim.plant import BODY_SIZE, band_forces, initial_body


@pytest.fixture(scope="module")
def poses(robot):
    return np.vstack([robot.home_pose, sample_poses(robot, 30, seed=41)])


def test_stretch_is_tension_times_free_length_over_ea(robot, poses):
    state = robot.transmission("elastic").bands(poses)
    assert_allclose(state.tension, tensions_at(robot, poses), rtol=1e-7)
    assert_allclose(state.stretch, state.tension * state.free_length / robot.stiffness_ea, rtol=1e-14)
    # ≈ 12 µm per band at home on the packaged robot, far above the encoder's resolution (the reason
    # for the level), and different from pose to pose.
    assert np.all((10e-6 < state.stretch[0]) & (state.stretch[0] < 15e-6))
    assert 0 < state.stretch.min() and state.stretch.max() < 60e-6 and np.ptp(state.stretch) > 10e-6
    # Wound further than the full model by the stretch over the drum slope.
    rigid = robot.transmission("full").bands(poses)
    slope = rigid.radius + robot.thickness * rigid.wrap_angle / (2 * np.pi)
    assert_allclose(state.drum_angle - rigid.drum_angle, state.stretch / slope, rtol=1e-4)
    assert np.all(state.motor_length < rigid.motor_length)
    assert np.all(np.isnan(rigid.tension)) and np.all(rigid.stretch == 0)


def test_twin_plant_holds_the_platform_still_at_the_elastic_drum_angles(robot, poses):
    """At the elastic level's drum angles the plant's band forces are the statics tensions, so the
    platform is in equilibrium at the commanded pose: the model and the twin's plant agree exactly."""
    drive = drive_parameters(robot)
    g = robot.kernel_geometry()
    plat_rel = robot.platform_joints - robot.centre_of_mass
    for pose in poses[:10]:
        state = robot.transmission("elastic").bands(pose)
        body = initial_body(robot, pose)
        assert body.shape == (BODY_SIZE,)
        forces = np.empty(6)
        aux = np.empty((6, K.AUX_SIZE))
        lin = np.empty((6, 6))
        slack = band_forces(state.drum_angle, np.zeros(6), body, g, plat_rel, drive.band_stiffness_ea,
                            drive.band_damping, forces, aux, lin, True)
        assert slack == 0
        assert_allclose(forces, state.tension, rtol=1e-7)
        u, joint = aux[:, K.AUX_DIRECTION:K.AUX_DIRECTION + 3], aux[:, K.AUX_JOINT:K.AUX_JOINT + 3]
        pull = -forces[:, None] * u
        arms = joint - pose[:3]
        weight = robot.mass * robot.gravity
        residual = np.concatenate([pull.sum(axis=0) + weight,
                                   np.cross(arms, pull).sum(axis=0) + np.cross(body[:3] - pose[:3], weight)])
        # What is left (the elastic drum angles move the departure points by nanometres, so the
        # tensions differ by parts in 10⁷) moves the platform, against the band stiffness
        # K = Jᵀ·diag(EA/l_f)·J, by far less than a nanometre or a nanoradian.
        J = np.concatenate([u, np.cross(arms, u)], axis=-1)
        stiffness = J.T @ np.diag(robot.stiffness_ea / state.free_length) @ J
        assert np.abs(np.linalg.solve(stiffness, residual)).max() < 1e-10
    # With the full level's drum angles the bands are not stretched: no tension holds the platform.
    rigid = robot.transmission("full").bands(poses[0])
    forces = np.empty(6)
    band_forces(rigid.drum_angle, np.zeros(6), initial_body(robot, poses[0]), g, plat_rel,
                drive.band_stiffness_ea, drive.band_damping, forces, np.empty((6, K.AUX_SIZE)), np.empty((6, 6)), True)
    assert np.abs(forces).max() < 1e-6


def test_stretch_scales_with_the_band_compliance(raw, poses, robot):
    """Six times stiffer bands (the plausible maximum of Young's modulus) stretch six times less: the
    elastic level's correction over the full level is linear in the compliance 1/EA."""
    raw["band_defaults"]["youngs_modulus"] = 1.2e12
    stiff = robot_from_dict(raw, "stiff bands")
    soft_gap = robot.transmission("full").motor_lengths(poses) - robot.transmission("elastic").motor_lengths(poses)
    stiff_gap = stiff.transmission("full").motor_lengths(poses) - stiff.transmission("elastic").motor_lengths(poses)
    assert_allclose(stiff_gap, soft_gap * 2.0e11 / 1.2e12, rtol=1e-3)
