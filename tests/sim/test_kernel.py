"""The cycle engine's own band model and plant geometry against the robot's kernels, the plant's
linearisation between full solves, and the fault table the detectors are generated from."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import hexaband
from hexaband.control import faults as F
from hexaband.errors import InputError
from hexaband.robot import kernels as K
from hexaband.sim import engine as E
from hexaband.sim import plant as P

POSES = np.array([[0.03, -0.02, 0.01, 0.10, 0.05, -0.08], [-0.05, 0.04, -0.02, -0.12, 0.1, 0.14],
                  [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.02, 0.05, 0.04, 0.0, -0.14, 0.05]])


@pytest.fixture(scope="module")
def twin_parts(robot):
    ctl = hexaband.connect("sim", robot=robot)
    return ctl.machine.geo, ctl.machine.record


def test_packed_departure_is_the_robot_kernels_departure(robot, twin_parts):
    """plant.departure on the packed geometry gives kernels.drum_departure's stretch and band details
    to the last bits (1e-15 m), at several poses and drum angles around the taut one."""
    geo, _ = twin_parts
    g = robot.kernel_geometry()
    state = robot.transmission("full").bands(robot.home_pose + POSES)
    for k in range(len(POSES)):
        for i in range(6):
            for dtheta in (0.0, 1e-3, -2e-2):
                theta = state.drum_angle[k, i] + dtheta
                ref = np.full(K.AUX_SIZE, np.nan)
                p = state.joint[k, i].copy()
                expected = K.drum_departure(p, g, i, theta, ref)
                aux = np.full(K.AUX_SIZE, np.nan)
                got = P.departure(geo, i, p[0], p[1], p[2], theta, aux)
                assert got == pytest.approx(expected, abs=1e-15)
                used = [c for c in range(K.AUX_JOINT) if c != K.AUX_HINGE_ANGLE]
                assert np.allclose(aux[used], ref[used], rtol=1e-15, atol=1e-15)
                assert np.array_equal(aux[K.AUX_JOINT:K.AUX_JOINT + 3], p)


@pytest.mark.parametrize("level", ["ideal", "winding", "full"])
def test_connect_lengths_are_the_transmissions(robot, twin_parts, level):
    """The built-in CONNECT's motor lengths equal robot.transmission(level).motor_lengths within 1e-12 m,
    solved cold and warm-started from a pose 0.1 mm and 1 mrad away."""
    geo, plant = twin_parts
    for pose in robot.home_pose + POSES:
        expected = robot.transmission(level).motor_lengths(pose)
        values, aux = np.empty(6), np.full((6, K.AUX_SIZE), np.nan)
        assert E.band_lengths(pose, geo, E.COMPENSATION[level], plant, np.empty((3, 3)), values, aux)
        assert np.allclose(values, expected, rtol=0, atol=1e-12)
        near = pose + np.array([1e-4, -1e-4, 1e-4, 1e-3, -1e-3, 1e-3])
        assert E.band_lengths(near, geo, E.COMPENSATION[level], plant, np.empty((3, 3)), values, aux)
        assert np.allclose(values, robot.transmission(level).motor_lengths(near), rtol=0, atol=1e-12)


def test_elastic_connect_is_the_robots_elastic_level(robot, twin_parts):
    """The twin's elastic CONNECT and robot.transmission("elastic") command the same motor lengths
    within 1e-10 m (one statics solver, one stiffness E·A/l_f); they differ from full by 12–18 µm."""
    geo, plant = twin_parts
    for pose in robot.home_pose + POSES:
        values, aux = np.empty(6), np.full((6, K.AUX_SIZE), np.nan)
        assert E.band_lengths(pose, geo, E.LEVEL_ELASTIC, plant, np.empty((3, 3)), values, aux)
        assert np.allclose(values, robot.transmission("elastic").motor_lengths(pose), rtol=0, atol=1e-10)
        assert np.abs(values - robot.transmission("full").motor_lengths(pose)).min() > 5e-6


def test_plant_stretch_between_solves_stays_within_a_nanometre(robot, twin_parts):
    """Moving the platform up to REFRESH_DISTANCE from the last full solve (and turning the drums by
    up to that much band), the plant's held-departure stretch matches a full solve within 1 nm: the
    band forces agree within k·1 nm (≈ 1 mN)."""
    geo, plant = twin_parts
    pose = robot.home_pose + POSES[0]
    state = robot.transmission("full").bands(pose)
    body = P.initial_body(robot, pose)
    theta = state.drum_angle + 15e-6 / state.radius          # some 15 µm of stretch
    zeros = np.zeros(6)
    rng = np.random.default_rng(1)
    lin = np.full((6, P.LIN_SIZE), np.nan)
    aux = np.full((6, K.AUX_SIZE), np.nan)
    forces = np.empty(6)
    P.band_forces(theta, zeros, body, geo, plant, forces, aux, lin)     # the full solve
    for _ in range(20):
        moved = body.copy()
        step = rng.normal(size=3)
        moved[P.BODY_POS:P.BODY_POS + 3] += 0.9 * P.REFRESH_DISTANCE * step / np.linalg.norm(step) / 1.5
        turned = theta + rng.uniform(-0.5, 0.5, 6) * P.REFRESH_DISTANCE / state.radius
        held = np.empty(6)
        P.band_forces(turned, zeros, moved, geo, plant, held, aux.copy(), lin.copy())
        exact = np.empty(6)
        P.band_forces(turned, zeros, moved, geo, plant, exact, np.full((6, K.AUX_SIZE), np.nan),
                      np.full((6, P.LIN_SIZE), np.nan))
        stiffness = plant.ea / state.free_length
        assert np.all(np.abs(held - exact) <= stiffness * 1e-9), (held - exact) / stiffness


def test_unknown_compensation_is_refused(robot):
    with pytest.raises(InputError, match="compensation 'stiff' not known; allowed: ideal, winding, full, elastic"):
        hexaband.connect("sim", robot=robot, compensation="stiff")


def test_elastic_compensation_puts_the_true_pose_on_the_command(robot):
    """With compensation="elastic" the displacement sensors read the commanded pose within 2 µm and
    10 µrad after 1 s of settling (measured 0.1 µm, 0.8 µrad); the same move with "full" leaves more
    than 5 µm (the bands' stretch), so the test tells the two apart. The encoder feedback pose,
    forward kinematics at the elastic level, agrees with the true pose within 0.5 µm."""
    target = robot.home_pose + np.array([0.04, -0.03, 0.02, 0.1, -0.08, 0.12])
    errors = {}
    for level in ("full", "elastic"):
        ctl = hexaband.connect("sim", robot=robot, compensation=level)
        ctl.enable()
        ctl.move_to(target)
        ctl.wait()
        ctl.sleep(1.0)
        s = ctl.state()
        assert not s.faults
        errors[level] = s.pose_true - target
        if level == "elastic":
            assert np.all(np.abs(s.pose_feedback[:3] - s.pose_true[:3]) <= 0.5e-6)
    assert np.abs(errors["elastic"][:3]).max() <= 2e-6 and np.abs(errors["elastic"][3:]).max() <= 10e-6, errors
    assert np.abs(errors["full"][:3]).max() > 5e-6, errors


def test_elastic_stretch_is_the_plants_stretch(robot):
    """The stretch the elastic level winds in, f_i·l_f/(E·A), is the plant's: at rest the band's
    stretch in the plant (its geometry solved at the true joint and drum angle) equals the model's
    within 1 % (and the measured tension is the model's static one within 0.02 N)."""
    target = robot.home_pose + np.array([-0.03, 0.02, 0.03, -0.05, 0.1, 0.0])
    ctl = hexaband.connect("sim", robot=robot, compensation="elastic")
    ctl.enable()
    ctl.move_to(target)
    ctl.wait()
    ctl.sleep(1.0)
    full = robot.transmission("full")
    bands = full.bands(target)
    model = (full.motor_lengths(target) - ctl.motor_references(target))        # m of motor length
    slope = bands.radius + robot.thickness * bands.wrap_angle / (2 * np.pi)
    model_band = model * slope / robot.nominal_radius                         # m of band
    plant_stretch = np.empty(6)
    for i in range(6):
        aux = np.full(K.AUX_SIZE, np.nan)
        p = ctl._work.band_aux[i, K.AUX_JOINT:K.AUX_JOINT + 3].copy()
        plant_stretch[i] = P.departure(ctl.machine.geo, i, p[0], p[1], p[2], ctl.theta[i], aux)
    assert np.allclose(plant_stretch, model_band, rtol=0.01), (plant_stretch, model_band)
    tension = model_band * ctl.machine.record.ea / bands.free_length
    assert np.allclose(ctl.state().band_force, tension, rtol=0, atol=0.02)


def test_fault_lists_come_from_the_one_table():
    """Bits and codes are unique; names, texts, injectable kinds and detector rows are the table's."""
    bits = [f.bit for f in F.FAULTS]
    codes = [f.merr for f in F.FAULTS if f.merr]
    assert len(set(bits)) == len(bits) and len(set(codes)) == len(codes)
    assert F.fault_names(sum(bits)) == [f.name for f in F.FAULTS]
    assert set(E.INJECT_BITS) | {"estop"} == {f.inject for f in F.FAULTS if f.inject}
    rows = E.detector_rows()
    assert [int(b) for b in rows[:, E.D_BIT]] == [f.bit for f in F.FAULTS if f.detect]
    from hexaband.control import codes as B

    assert B.FAULT_CPE == F.bit("CPE") and B.MERR_BAND_SLACK == F.code("BAND_SLACK")


def test_a_fault_class_is_one_entry(robot):
    """A table with one more detected class (position error beyond TARGRAD, code 5020) makes the twin
    latch it in a move with that code and name; a rule that does not parse is refused by name."""
    extra = dataclasses.replace(F.BY_NAME["PE"], merr=5020, detect="|PE| > TARGRAD", enabled_only=True)
    table = tuple(extra if f.name == "PE" else f for f in F.FAULTS)
    ctl = hexaband.connect("sim", robot=robot)
    ctl._work = ctl._work._replace(detect=E.detector_rows(table))
    for axis in robot.axes:
        ctl.set_variable("TARGRAD", int(axis), 1e-4)
    ctl.enable()
    ctl.move_to(robot.home_pose + np.array([0.03, 0, 0, 0, 0, 0]))
    ctl.wait()
    faults = ctl.faults
    assert faults and all("PE" in f.names and f.code == 5020 for f in faults), faults
    bad = (dataclasses.replace(F.BY_NAME["PE"], detect="|PE| >> TARGRAD"),)
    with pytest.raises(InputError, match="fault PE: rule '\\|PE\\| >> TARGRAD'"):
        E.detector_rows(bad)
