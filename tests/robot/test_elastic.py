"""The elastic level: bands stretched by the static tensions, in exact agreement with the twin's plant."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexaband.robot import kernels as K
from hexaband.robot import robot_from_dict, sample_poses
from hexaband.robot.statics import tensions_at
from hexaband.robot.drive import drive_parameters
from hexaband.sim.plant import BODY_SIZE, LIN_SIZE, band_forces, initial_body, pack_geometry, plant_of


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
    geo, plant = pack_geometry(robot.kernel_geometry()), plant_of(robot, drive)
    for pose in poses[:10]:
        state = robot.transmission("elastic").bands(pose)
        body = initial_body(robot, pose)
        assert body.shape == (BODY_SIZE,)
        forces = np.empty(6)
        aux = np.empty((6, K.AUX_SIZE))
        lin = np.full((6, LIN_SIZE), np.nan)        # no earlier solve: the band geometry is solved in full
        slack = band_forces(state.drum_angle, np.zeros(6), body, geo, plant, forces, aux, lin)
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
    band_forces(rigid.drum_angle, np.zeros(6), initial_body(robot, poses[0]), geo, plant, forces,
                np.empty((6, K.AUX_SIZE)), np.full((6, LIN_SIZE), np.nan))
    assert np.abs(forces).max() < 1e-6


def test_stretch_falls_as_the_band_stiffens(raw, poses):
    # The compensation is the stretch f·l/(E·A): five times stiffer bands (the stiffest plausible
    # material) take a fifth of it, so infinitely stiff ones reduce the level to "full".
    gaps = []
    for modulus in (2.0e11, 1.0e12):
        raw["band_defaults"]["youngs_modulus"] = modulus
        robot = robot_from_dict(raw, f"bands of E = {modulus:g} Pa")
        gaps.append(robot.transmission("elastic").motor_lengths(poses) - robot.transmission("full").motor_lengths(poses))
    assert np.abs(gaps[0]).max() > 1e-6
    assert np.allclose(gaps[1], gaps[0] / 5.0, rtol=1e-3, atol=1e-12)
