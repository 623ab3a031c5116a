"""Band transmission: spiral winding, the tangent-departure geometry, Jacobians, counts and round trips."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import quad
from scipy.optimize import brentq

import hexaband
from hexaband.robot import LEVELS, robot_from_dict, sample_poses
from hexaband.robot import kernels
from hexaband.robot.rotation import matrix_from_angles, rate_map

LEVEL_NAMES = ("ideal", "winding", "full", "elastic")


@pytest.fixture(scope="module")
def poses(robot):
    return sample_poses(robot, 300, seed=31)


# ----- winding on the drum -----------------------------------------------------------------------

WINDINGS = [(0.025, 0.0002, 37.0), (0.025, 0.0002, 2.0), (0.01, 0.001, 80.0), (0.05, 1e-5, 300.0), (0.02, 0.0003, 0.5)]


@pytest.mark.parametrize("r0, t, theta", WINDINGS)
def test_wound_length_is_integral_of_spiral_radius(r0, t, theta):
    r = lambda phi: r0 + t * phi / (2 * math.pi)  # noqa: E731
    exact, _ = quad(r, 0.0, theta, epsabs=0.0, epsrel=1e-12)
    assert kernels.wound_length(theta, r0, t) == pytest.approx(exact, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("r0, t, theta", WINDINGS)
def test_wound_length_close_to_true_arc_length(r0, t, theta):
    """Arc length ∫√(r² + r'²)dθ exceeds ∫r dθ by at most θ·r'²/(2·r0), r' = t/2π.

    (√(r² + s²) − r ≤ s²/2r and r ≥ r0.)
    """
    rp = t / (2 * math.pi)
    arc, _ = quad(lambda phi: math.hypot(r0 + rp * phi, rp), 0.0, theta, epsabs=1e-15, epsrel=1e-13, limit=200)
    gap = arc - kernels.wound_length(theta, r0, t)
    bound = theta * rp**2 / (2 * r0)
    assert -1e-14 <= gap <= bound * (1 + 1e-9) + 1e-15
    # For the default band (0.2 mm on 25 mm, 37 rad) the gap is below 1 µm: the formula is good enough.
    if (r0, t) == (0.025, 0.0002):
        assert bound < 1e-6


def test_wound_angle_inverts_wound_length():
    rng = np.random.default_rng(32)
    for _ in range(500):
        r0, t, theta = rng.uniform(0.005, 0.06), rng.uniform(1e-5, 1e-3), rng.uniform(0, 500)
        ell = kernels.wound_length(theta, r0, t)
        assert kernels.wound_angle(ell, r0, t) == pytest.approx(theta, rel=1e-12, abs=1e-12)
        # The closed form of DOMAIN §3: θ(ℓ) = (2π/t)(√(r0² + tℓ/π) − r0), r(ℓ) = √(r0² + tℓ/π).
        closed = 2 * math.pi / t * (math.sqrt(r0 * r0 + t * ell / math.pi) - r0)
        assert kernels.wound_angle(ell, r0, t) == pytest.approx(closed, rel=1e-8)
        assert r0 + t * theta / (2 * math.pi) == pytest.approx(math.sqrt(r0 * r0 + t * ell / math.pi), rel=1e-12)


@pytest.mark.parametrize("t", [0.0, 1e-300, 1e-18, 1e-12])
def test_winding_reduces_to_constant_radius_as_thickness_vanishes(t):
    r0, theta = 0.025, 37.0
    assert kernels.wound_length(theta, r0, t) == pytest.approx(r0 * theta, rel=1e-9)
    assert kernels.wound_angle(r0 * theta, r0, t) == pytest.approx(theta, rel=1e-9)
    if t == 0.0:
        assert kernels.wound_length(theta, r0, t) == r0 * theta
        assert kernels.wound_angle(r0 * theta, r0, t) == pytest.approx(theta, rel=1e-15)


# ----- the full model against an independent geometric construction ------------------------------

def construct_band(robot, pose, i, radius):
    """Swivel angle, departure point and free length of band i by brute force (search + root refinement)."""
    b, h, e0 = robot.base_joints[i], robot.hinge_axes[i], robot.swivel_references[i]
    n = np.cross(h, e0)
    p = pose[:3] + matrix_from_angles(pose[3:]) @ robot.platform_joints[i]
    d = p - b

    def across(psi):        # in-plane direction across the hinge at swivel psi
        return math.cos(psi) * e0 + math.sin(psi) * n

    def out_of_plane(psi):  # distance of the ball joint from the drum plane
        return d @ np.cross(h, across(psi))

    grid = np.linspace(-math.pi, math.pi, 721)
    f = np.cos(grid) * (d @ n) - np.sin(grid) * (d @ e0)     # out_of_plane on the whole grid at once
    roots = [brentq(out_of_plane, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
             for k in range(len(grid) - 1) if f[k] * f[k + 1] < 0]
    roots = [x for x in roots if d @ across(x) > 0]          # the plane half that holds the joint
    assert len(roots) == 1
    psi = roots[0]
    e = across(psi)
    c = b + robot.drum_centres[i, 0] * h + robot.drum_centres[i, 1] * e

    def point(phi):
        return c + radius * (math.cos(phi) * h + math.sin(phi) * e)

    def tangency(phi):
        T = point(phi)
        return (p - T) @ (T - c)

    grid = np.linspace(-math.pi, math.pi, 3601)
    ring = c + radius * (np.cos(grid)[:, None] * h + np.sin(grid)[:, None] * e)
    g = np.einsum("ki,ki->k", p - ring, ring - c)            # tangency on the whole grid at once
    cands = [brentq(tangency, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
             for k in range(len(grid) - 1) if g[k] * g[k + 1] < 0]
    assert len(cands) == 2                                   # two tangents from an outside point
    # The band leaves on the +hinge side of the line from the drum centre to the joint.
    side = np.cross(p - c, np.cross(h, e))
    cands = [x for x in cands if (point(x) - c) @ side > 0]
    assert len(cands) == 1
    T = point(cands[0])
    wrap = math.atan2((T - c) @ e, (T - c) @ h)
    return psi, T, float(np.linalg.norm(p - T)), wrap, p


def test_full_model_matches_geometric_construction(robot, poses):
    full = robot.transmission("full")
    some = sample_poses(robot, 4, seed=33)
    swung = poses[np.argmax(np.abs(full.bands(poses).wrap_angle).max(axis=-1))]
    for pose in np.vstack([robot.home_pose, some, swung]):
        state = full.bands(pose)
        for i in range(6):
            psi, T, free, wrap, p = construct_band(robot, pose, i, state.radius[i])
            assert state.hinge_angle[i] == pytest.approx(psi, abs=1e-12)
            assert_allclose(state.departure_point[i], T, rtol=0, atol=1e-12)
            assert state.free_length[i] == pytest.approx(free, abs=1e-12)
            assert state.wrap_angle[i] == pytest.approx(wrap, abs=1e-11)
            assert_allclose(state.joint[i], p, rtol=0, atol=1e-14)
            assert_allclose(state.direction[i], (p - T) / free, rtol=0, atol=1e-12)
    # The swung pose really swings the bands: wrap angles of several degrees.
    assert np.abs(full.bands(swung).wrap_angle).max() > math.radians(5)


def test_full_model_band_length_balance(robot, poses):
    """total_length = wound(θ) + r·wrap + free, and r is the spiral radius at θ."""
    state = robot.transmission("full").bands(poses)
    wound = np.vectorize(kernels.wound_length)(state.drum_angle, robot.core_radius, robot.thickness)
    assert_allclose(wound + state.radius * state.wrap_angle + state.free_length,
                    np.broadcast_to(robot.total_length, state.free_length.shape), rtol=0, atol=1e-12)
    assert_allclose(state.radius, robot.core_radius + robot.thickness * state.drum_angle / (2 * math.pi),
                    rtol=1e-14)
    assert_allclose(state.paid_out, state.free_length + state.radius * state.wrap_angle, rtol=0, atol=1e-14)
    assert_allclose(state.motor_length, robot.motor_reference - robot.nominal_radius * state.drum_angle,
                    rtol=0, atol=1e-13)


def test_winding_model_band_length_balance(robot, poses):
    state = robot.transmission("winding").bands(poses)
    wound = np.vectorize(kernels.wound_length)(state.drum_angle, robot.core_radius, robot.thickness)
    assert_allclose(wound + state.free_length, np.broadcast_to(robot.total_length, wound.shape), rtol=0, atol=1e-12)
    assert_allclose(state.free_length, robot.inverse(poses), rtol=0, atol=1e-14)
    assert np.all(state.wrap_angle == 0)


# ----- Jacobians -----------------------------------------------------------------------------------

@pytest.mark.parametrize("level", LEVEL_NAMES)
def test_transmission_jacobian_against_finite_differences(robot, poses, level, twist_step, finite_jacobian):
    tr = robot.transmission(level)
    for pose in np.vstack([robot.home_pose, poses[:25]]):
        fd = finite_jacobian(tr.motor_lengths, pose, 1e-6, step=twist_step)
        assert_allclose(tr.jacobian(pose), fd, rtol=0, atol=2e-8)


def test_transmission_jacobian_shapes(robot, poses):
    J = robot.transmission("full").jacobian(poses[:20].reshape(4, 5, 6))
    assert J.shape == (4, 5, 6, 6)
    assert_allclose(robot.transmission("ideal").jacobian(poses[:20]), robot.jacobian(poses[:20]), rtol=0, atol=1e-15)


# ----- levels against each other ---------------------------------------------------------------

@pytest.mark.parametrize("level", ["ideal", "full"])
def test_ideal_and_full_equal_point_to_point_at_home(robot, level):
    m = robot.transmission(level).motor_lengths(robot.home_pose)
    assert_allclose(m, robot.inverse(robot.home_pose), rtol=0, atol=1e-12)


def test_winding_at_home_differs_only_by_the_departure_geometry(robot):
    # The motor coordinate is fixed by the full model; the winding model measures the band from b_i
    # instead of the tangent point, which at home is a sub-micrometre difference, not zero.
    gap = np.abs(robot.transmission("winding").motor_lengths(robot.home_pose) - robot.inverse(robot.home_pose))
    assert 1e-9 < gap.max() < 2e-6


def test_ideal_equals_inverse_everywhere(robot, poses):
    assert_allclose(robot.transmission("ideal").motor_lengths(poses), robot.inverse(poses), rtol=0, atol=1e-13)


@pytest.mark.parametrize("level", ["winding", "full"])
def test_detailed_levels_differ_from_ideal_away_from_home(robot, poses, level):
    gap = np.abs(robot.transmission(level).motor_lengths(poses) - robot.inverse(poses))
    assert gap.max() > 1e-4      # DOMAIN §3: the radius growth alone is ~0.2 mm per 100 mm of stroke
    lifted = robot.home_pose + [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
    assert np.all(np.abs(robot.transmission(level).motor_lengths(lifted) - robot.inverse(lifted)) > 1e-6)


def test_full_differs_from_winding_when_bands_swing(robot):
    swung = robot.home_pose + [0.15, 0.0, 0.0, 0.0, 0.0, 0.0]
    gap = robot.transmission("full").motor_lengths(swung) - robot.transmission("winding").motor_lengths(swung)
    assert np.abs(gap).max() > 1e-4


def test_unknown_level_rejected(robot):
    with pytest.raises(hexaband.InputError, match="level"):
        robot.transmission("exact")
    assert set(LEVELS) == set(LEVEL_NAMES)


# ----- counts ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def offset_robot(_default_raw):
    """Default robot with a zero offset and reversed counting on some bands."""
    raw = copy.deepcopy(_default_raw)
    raw["band_defaults"]["zero_offset"] = 0.4123
    for i in (1, 4):
        raw["bands"][i]["direction"] = -1
    raw["bands"][2]["counts_per_rev"] = 4096
    return robot_from_dict(raw, "offset")


@pytest.mark.parametrize("which", ["robot", "offset_robot"])
@pytest.mark.parametrize("level", LEVEL_NAMES)
def test_counts_round_trip_exact(request, which, level):
    r = request.getfixturevalue(which)
    tr = r.transmission(level)
    rng = np.random.default_rng(34)
    counts = rng.integers(-3_000_000, 3_000_000, size=(50, 6))
    m = tr.motor_lengths_from_counts(counts)
    assert m.shape == (50, 6)
    back = tr.counts_from_motor_lengths(m)
    assert back.dtype.kind == "i"
    np.testing.assert_array_equal(back, counts)
    # Counts are a linear map of motor length with the stated scale.
    assert_allclose(tr.metres_per_count, 2 * np.pi * r.nominal_radius / (r.belt_ratio * r.counts_per_rev), rtol=1e-15)
    assert_allclose(np.diff(tr.motor_lengths_from_counts(np.stack([counts[0], counts[0] + 1])), axis=0)[0],
                    r.direction * tr.metres_per_count, rtol=1e-6)


def test_counts_direction_and_offset(offset_robot):
    tr = offset_robot.transmission("full")
    m0 = tr.motor_lengths_from_counts(np.zeros(6, dtype=int))
    assert_allclose(m0, offset_robot.zero_offset, rtol=0, atol=0)
    step = tr.motor_lengths_from_counts(np.ones(6, dtype=int)) - m0
    assert np.all(np.sign(step) == offset_robot.direction)
    angles = tr.motor_angles_from_motor_lengths(m0 + step)
    assert_allclose(angles, 2 * np.pi / offset_robot.counts_per_rev, rtol=1e-6)


@pytest.mark.parametrize("which", ["robot", "offset_robot"])
@pytest.mark.parametrize("level", LEVEL_NAMES)
def test_pose_counts_pose_within_quantisation(request, which, level, poses):
    r = request.getfixturevalue(which)
    tr = r.transmission(level)
    P = poses[:100]
    counts = tr.counts(P)
    assert counts.dtype.kind == "i" and counts.shape == (100, 6)
    state_counts = tr.bands(P).counts
    np.testing.assert_array_equal(state_counts, counts)
    dm = tr.motor_lengths_from_counts(counts) - tr.motor_lengths(P)
    assert np.all(np.abs(dm) <= tr.metres_per_count / 2 * (1 + 1e-6))
    res = tr.pose_from_counts(counts, guess=P)
    assert np.all(res.converged)
    # First order: δq = J_e⁻¹·δm with |δm_i| ≤ half a count; bound it and check the prediction.
    Jt = tr.jacobian(P)
    Je = Jt.copy()
    Je[..., 3:] = Jt[..., 3:] @ rate_map(P[:, 3:])
    Jinv = np.linalg.inv(Je)
    bound = np.einsum("nij,j->ni", np.abs(Jinv), tr.metres_per_count / 2) * 1.01 + 1e-9
    err = res.pose - P
    assert np.all(np.abs(err) <= bound)
    assert_allclose(err, np.einsum("nij,nj->ni", Jinv, dm), rtol=1e-3, atol=1e-9)
    assert np.abs(err[:, :3]).max() < 20e-6     # a few µm for 5.5 µm per count


@pytest.mark.parametrize("level", LEVEL_NAMES)
def test_forward_round_trip_each_level(robot, poses, level):
    tr = robot.transmission(level)
    res = tr.forward(tr.motor_lengths(poses))
    assert np.all(res.converged)
    assert_allclose(res.pose, poses, rtol=0, atol=1e-9)
    warm = tr.forward(tr.motor_lengths(poses), guess=poses + 1e-4)
    assert np.all(warm.converged) and warm.iterations.mean() < res.iterations.mean()
    assert_allclose(warm.pose, poses, rtol=0, atol=1e-9)
    one = tr.forward(tr.motor_lengths(poses[0]))
    assert one.pose.shape == (6,) and type(one.converged) is bool


@pytest.mark.parametrize("level", LEVEL_NAMES)
def test_forward_each_level_reports_failure(robot, level):
    tr = robot.transmission(level)
    m = tr.motor_lengths(robot.home_pose)
    m[0] -= 0.5
    res = tr.forward(m)
    assert res.converged is False and np.all(np.isnan(res.pose))


def test_band_state_shapes(robot, poses):
    state = robot.transmission("full").bands(poses[:20].reshape(4, 5, 6))
    for name in ("hinge_angle", "wrap_angle", "free_length", "paid_out", "drum_angle", "radius",
                 "motor_length", "motor_angle", "counts"):
        assert getattr(state, name).shape == (4, 5, 6), name
    for name in ("departure_point", "direction", "joint"):
        assert getattr(state, name).shape == (4, 5, 6, 3), name
    assert_allclose(np.linalg.norm(state.direction, axis=-1), 1.0, rtol=1e-14)
