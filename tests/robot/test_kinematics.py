"""Inverse and forward kinematics, Jacobians and conditioning of the point-to-point (ideal) model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hexaband
from hexaband.robot import ForwardResult, robot_from_dict, sample_poses
from hexaband.robot.config import parse_config
from hexaband.robot.model import Robot
from hexaband.robot.rotation import matrix_from_angles, rate_map


@pytest.fixture(scope="module")
def poses(robot):
    """1000 seeded reachable poses of the default robot."""
    return sample_poses(robot, 1000, seed=0)


@pytest.fixture
def planar_robot(raw):
    for band in raw["bands"]:
        band["base_joint"][2] = 0.0
        band["platform_joint"][2] = 0.0
    return robot_from_dict(raw, "planar")


def listing_lengths(pose, base, plat):
    """The paper's ACSPL+ listing, transcribed in plain Python (planar joints, no p_iz, b_iz terms)."""
    X, Y, Z, A, B, C = pose
    CA, SA = math.cos(A), math.sin(A)
    CB, SB = math.cos(B), math.sin(B)
    CC, SC = math.cos(C), math.sin(C)
    C00 = CA * CB
    C01 = CA * SB * SC - SA * CC
    C10 = SA * CB
    C11 = SA * SB * SC + CA * CC
    C20 = -SB
    C21 = CB * SC
    out = []
    for (BX, BY, _), (PX, PY, _) in zip(base, plat):
        DX = C00 * PX + C01 * PY + X - BX
        DY = C10 * PX + C11 * PY + Y - BY
        DZ = C20 * PX + C21 * PY + Z
        out.append(math.sqrt(abs(DX * DX + DY * DY + DZ * DZ)))
    return out


def test_inverse_matches_paper_listing(planar_robot):
    assert np.all(planar_robot.base_joints[:, 2] == 0) and np.all(planar_robot.platform_joints[:, 2] == 0)
    rng = np.random.default_rng(21)
    poses = planar_robot.home_pose + rng.uniform(-1, 1, size=(300, 6)) * [0.2, 0.2, 0.2, 0.8, 0.8, 0.8]
    got = planar_robot.inverse(poses)
    want = [listing_lengths(p, planar_robot.base_joints, planar_robot.platform_joints) for p in poses]
    assert_allclose(got, want, rtol=0, atol=1e-14)


def test_inverse_keeps_z_terms(robot):
    rng = np.random.default_rng(22)
    poses = robot.home_pose + rng.uniform(-0.3, 0.3, size=(100, 6))
    R = matrix_from_angles(poses[:, 3:])
    joints = poses[:, None, :3] + np.einsum("nij,kj->nki", R, robot.platform_joints)
    assert np.any(robot.platform_joints[:, 2] != 0)
    assert_allclose(robot.inverse(poses), np.linalg.norm(joints - robot.base_joints, axis=-1), rtol=0, atol=1e-14)


def test_inverse_batch_shapes(robot):
    rng = np.random.default_rng(23)
    poses = robot.home_pose + rng.uniform(-0.1, 0.1, size=(4, 5, 6))
    out = robot.inverse(poses)
    assert out.shape == (4, 5, 6)
    assert_allclose(out[3, 2], robot.inverse(poses[3, 2]), rtol=0, atol=0)
    single = robot.inverse(list(robot.home_pose))
    assert single.shape == (6,)
    assert robot.inverse(np.empty((0, 6))).shape == (0, 6)


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((3, 7)), 1.0, [[0.0] * 6, [0.0] * 5], "home"])
def test_inverse_rejects_bad_shape(robot, bad):
    with pytest.raises(hexaband.InputError, match="poses"):
        robot.inverse(bad)


def test_inverse_rejects_non_finite(robot):
    poses = np.tile(robot.home_pose, (3, 1))
    poses[1, 4] = np.nan
    with pytest.raises(hexaband.InputError, match=r"poses\[1, 4\].*not finite"):
        robot.inverse(poses)
    poses[1, 4] = np.inf
    with pytest.raises(hexaband.InputError, match="poses"):
        robot.inverse(poses)


def test_forward_rejects_bad_lengths_and_guess(robot):
    L = robot.inverse(robot.home_pose)
    with pytest.raises(hexaband.InputError, match="lengths"):
        robot.forward(L[:5])
    with pytest.raises(hexaband.InputError, match="lengths"):
        robot.forward(np.r_[L[:5], np.nan])
    with pytest.raises(hexaband.InputError, match="guess"):
        robot.forward(L, guess=np.zeros(4))
    with pytest.raises(hexaband.InputError, match="guess"):
        robot.forward(np.tile(L, (3, 1)), guess=np.zeros((2, 6)))
    with pytest.raises(hexaband.InputError, match="guess"):
        robot.forward(L, guess=np.r_[robot.home_pose[:5], np.inf])
    with pytest.raises(hexaband.InputError):
        robot.jacobian(np.zeros(3))
    with pytest.raises(hexaband.InputError):
        robot.conditioning([np.nan] * 6)


def test_forward_round_trip_from_home(robot, poses):
    res = robot.forward(robot.inverse(poses))
    assert isinstance(res, ForwardResult)
    assert res.pose.shape == (1000, 6) and res.converged.shape == (1000,)
    assert np.all(res.converged)
    assert_allclose(res.pose[:, :3], poses[:, :3], rtol=0, atol=1e-9)
    assert_allclose(res.pose[:, 3:], poses[:, 3:], rtol=0, atol=1e-9)
    assert np.all(res.residual <= 1e-10)
    assert res.iterations.dtype.kind == "i"
    assert np.all(res.iterations >= 1) and np.all(res.iterations <= 60)


def test_forward_error_within_conditioning_bound(robot, poses):
    """The pose error is what the final length residual allows: |δq| ≤ |J_e⁻¹|·|δl|."""
    res = robot.forward(robot.inverse(poses))
    Jinv = np.linalg.inv(robot.jacobian_euler(poses))
    bound = np.einsum("nij->ni", np.abs(Jinv)) * res.residual[:, None] * 1.5 + 1e-14
    assert np.all(np.abs(res.pose - poses) <= bound)


def test_forward_warm_start(robot, poses):
    rng = np.random.default_rng(24)
    L = robot.inverse(poses)
    near = poses + rng.uniform(-1e-3, 1e-3, size=poses.shape)   # 1 mm and 1 mrad away
    warm = robot.forward(L, guess=near)
    cold = robot.forward(L)
    assert np.all(warm.converged)
    assert_allclose(warm.pose, poses, rtol=0, atol=1e-9)
    # A guess a millimetre away needs fewer Newton steps than one from home.
    assert warm.iterations.mean() < cold.iterations.mean()
    assert np.all(warm.iterations <= cold.iterations)
    # Starting at the answer: no step at all.
    exact = robot.forward(L[:10], guess=poses[:10])
    assert np.all(exact.iterations == 0) and np.all(exact.converged)
    assert_allclose(exact.pose, poses[:10], rtol=0, atol=0)


def test_forward_follows_angle_turns_of_guess(robot):
    pose = robot.home_pose + [0.01, 0.0, 0.0, 2 * np.pi + 0.1, 0.0, -2 * np.pi]
    res = robot.forward(robot.inverse(pose), guess=pose + [0, 0, 0, 1e-3, 0, 0])
    assert res.converged
    assert_allclose(res.pose, pose, rtol=0, atol=1e-9)


def test_forward_scalar_and_batch_types(robot, poses):
    L = robot.inverse(poses[0])
    one = robot.forward(L)
    assert one.pose.shape == (6,)
    assert type(one.converged) is bool and type(one.iterations) is int and type(one.residual) is float
    batch = robot.forward(robot.inverse(poses[:20]).reshape(4, 5, 6))
    assert batch.pose.shape == (4, 5, 6)
    assert batch.converged.shape == batch.iterations.shape == batch.residual.shape == (4, 5)
    assert batch.converged.dtype == np.bool_
    assert_allclose(batch.pose.reshape(20, 6), poses[:20], rtol=0, atol=1e-9)


def test_forward_one_pose_same_answer_from_any_array_kind(robot, poses):
    """The single-pose path takes C-contiguous writable float64 arrays; a read-only, strided, long double
    or list argument gets the same answer through the general path, and never a second compiled
    specialisation of the single-pose kernel (which would slow every later call's dispatch)."""
    from hexaband.robot.forward import forward_single

    L, guess = robot.inverse(poses[3]), poses[3] + 1e-4
    fast = robot.forward(L, guess=guess)
    assert isinstance(fast, ForwardResult) and fast.converged and fast.iterations <= 3
    frozen = L.copy()
    frozen.setflags(write=False)
    strided = np.repeat(guess, 2)[::2]
    kinds = [(frozen, guess), (L, strided), (L.astype(np.longdouble), guess), (L.tolist(), guess.tolist())]
    for lengths, start in kinds:
        res = robot.forward(lengths, guess=start)
        assert res.converged and type(res.iterations) is int
        assert_allclose(res.pose, fast.pose, rtol=0, atol=1e-12)
    pose, converged, iterations, residual = fast   # a named tuple: unpacks, and stays immutable
    assert converged is True and residual <= 1e-10 and np.array_equal(pose, fast.pose)
    with pytest.raises(AttributeError):
        fast.converged = False
    assert len(getattr(forward_single, "signatures", [None])) == 1


def impossible_lengths(robot):
    L = robot.inverse(robot.home_pose)
    one_tiny = L.copy()
    one_tiny[0] = 0.01
    # |l1 − l2| ≤ |b1 − b2| + |p1 − p2| for any pose (triangle inequality); break it.
    gap = (np.linalg.norm(robot.base_joints[0] - robot.base_joints[1])
           + np.linalg.norm(robot.platform_joints[0] - robot.platform_joints[1]))
    split = L.copy()
    split[0], split[1] = 0.4, 0.4 + gap + 0.3
    return {"one band 0.01 m": one_tiny, "triangle inequality broken": split}


@pytest.mark.parametrize("case", ["one band 0.01 m", "triangle inequality broken"])
def test_forward_impossible_lengths_not_converged(robot, case):
    res = robot.forward(impossible_lengths(robot)[case])
    assert res.converged is False
    assert np.all(np.isnan(res.pose))
    assert res.residual > 1e-3
    assert 0 <= res.iterations <= 60


def test_forward_batch_mixes_converged_and_not(robot, poses):
    L = np.stack([robot.inverse(poses[0]), impossible_lengths(robot)["one band 0.01 m"], robot.inverse(poses[1])])
    res = robot.forward(L)
    assert res.converged.tolist() == [True, False, True]
    assert np.all(np.isnan(res.pose[1])) and np.all(np.isfinite(res.pose[[0, 2]]))
    assert_allclose(res.pose[[0, 2]], poses[:2], rtol=0, atol=1e-9)


def test_jacobian_rows_are_unit_direction_and_moment(robot, poses):
    P = poses[:50]
    J = robot.jacobian(P)
    R = matrix_from_angles(P[:, 3:])
    arms = np.einsum("nij,kj->nki", R, robot.platform_joints)
    d = P[:, None, :3] + arms - robot.base_joints
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    assert_allclose(J[..., :3], u, rtol=0, atol=1e-14)
    assert_allclose(J[..., 3:], np.cross(arms, u), rtol=0, atol=1e-14)


def test_jacobian_against_finite_differences(robot, poses, twist_step, finite_jacobian):
    for pose in poses[:40]:
        fd = finite_jacobian(robot.inverse, pose, 1e-6, step=twist_step)
        assert_allclose(robot.jacobian(pose), fd, rtol=0, atol=1e-8)


def test_jacobian_euler_against_finite_differences(robot, poses, finite_jacobian):
    for pose in poses[:40]:
        fd = finite_jacobian(robot.inverse, pose, 1e-6)
        assert_allclose(robot.jacobian_euler(pose), fd, rtol=0, atol=1e-8)


def test_jacobian_batch_shapes(robot, poses):
    P = poses[:20].reshape(4, 5, 6)
    J, Je = robot.jacobian(P), robot.jacobian_euler(P)
    assert J.shape == Je.shape == (4, 5, 6, 6)
    assert_allclose(J[1, 2], robot.jacobian(P[1, 2]), rtol=0, atol=0)
    assert_allclose(Je[..., 3:], J[..., 3:] @ rate_map(P[..., 3:]), rtol=0, atol=1e-15)
    assert robot.jacobian(poses[0]).shape == (6, 6)


def test_conditioning_matches_own_svd(robot, poses):
    P = np.vstack([robot.home_pose, poses[:30]])
    cond = robot.conditioning(P)
    J = robot.jacobian(P) / np.r_[[1.0] * 3, [robot.characteristic_length] * 3]
    sv = np.linalg.svd(J, compute_uv=False)
    assert_allclose(cond.smallest_singular_value, sv[:, -1], rtol=1e-12)
    assert_allclose(cond.condition_number, sv[:, 0] / sv[:, -1], rtol=1e-10)
    home = robot.conditioning(robot.home_pose)
    assert np.isfinite(home.condition_number) and 1.0 < home.condition_number < robot.condition_max
    assert home.smallest_singular_value > 0.1


def test_conditioning_infinite_with_parallel_bands(raw):
    """Base joints straight above the platform joints: at home all six bands are vertical."""
    for band in raw["bands"]:
        band["base_joint"] = [band["platform_joint"][0], band["platform_joint"][1], 0.0]
        for key in ("hinge_axis", "swivel_reference", "ball_axis"):
            del band[key]
    with pytest.raises(hexaband.ConfigError, match="conditioning"):
        robot_from_dict(raw, "parallel")
    singular = Robot(parse_config(raw))
    J = singular.jacobian(singular.home_pose)
    assert_allclose(J[:, :3], np.tile([0.0, 0.0, -1.0], (6, 1)), atol=1e-15)  # no x, y stiffness at all
    cond = singular.conditioning(singular.home_pose)
    assert cond.smallest_singular_value < 1e-12
    assert not cond.condition_number < 1e12


def test_forward_stops_at_singular_configuration(raw):
    for band in raw["bands"]:
        band["base_joint"] = [band["platform_joint"][0], band["platform_joint"][1], 0.0]
        for key in ("hinge_axis", "swivel_reference", "ball_axis"):
            del band[key]
    singular = Robot(parse_config(raw))
    target = singular.inverse(singular.home_pose + [0.0, 0.0, -0.01, 0.0, 0.0, 0.0])
    res = singular.forward(target)
    assert res.converged is False and np.all(np.isnan(res.pose))


def test_forward_all_bands_5m_hangs_5m_down(robot):
    """Six equal 5 m lengths are geometrically possible (the platform hangs about 5 m down), so forward
    kinematics converges; it is reachability, not forward kinematics, that rejects the pose."""
    res = robot.forward(np.full(6, 5.0))
    assert res.converged is True
    assert res.pose[2] == pytest.approx(-5.0, abs=0.01)
    assert_allclose(robot.inverse(res.pose), 5.0, rtol=0, atol=1e-10)
    assert robot.check(res.pose).violated() == ["band_exhausted", "free_length"]


def test_forward_guess_per_item(robot, poses):
    P = poses[:20].reshape(4, 5, 6)
    res = robot.forward(robot.inverse(P), guess=P + 1e-4)
    assert res.pose.shape == (4, 5, 6) and np.all(res.converged)
    assert_allclose(res.pose, P, rtol=0, atol=1e-9)


def test_sample_poses_seeded_reachable_and_in_box(robot):
    a = sample_poses(robot, 300, seed=5, position_range=0.1, angle_range=0.3)
    b = sample_poses(robot, 300, seed=5, position_range=0.1, angle_range=0.3)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (300, 6)
    assert not np.array_equal(a, sample_poses(robot, 300, seed=6, position_range=0.1, angle_range=0.3))
    assert np.all(robot.check(a).ok)
    assert np.all(np.abs(a - robot.home_pose) <= [0.1] * 3 + [0.3] * 3)
    free = sample_poses(robot, 500, seed=5, position_range=0.5, angle_range=1.5, reachable=False)
    assert free.shape == (500, 6) and not np.all(robot.check(free).ok)


def test_sample_poses_zero(robot):
    # n = 0 is allowed (the check only refuses n < 0): an empty batch, not an exception.
    assert sample_poses(robot, 0).shape == (0, 6)


def test_sample_poses_reports_mostly_unreachable_box(robot):
    with pytest.raises(hexaband.InputError, match="reachable poses"):
        sample_poses(robot, 1000, seed=1, position_range=3.0, angle_range=3.0, batch=10)
    with pytest.raises(hexaband.InputError):
        sample_poses(robot, -1)
