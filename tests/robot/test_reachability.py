"""Reachability: every named constraint can be triggered and is reported by name and band; statics; segments."""

from __future__ import annotations

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hexaband
from hexaband.robot import CONSTRAINTS, robot_from_dict, sample_poses
from hexaband.robot.reachability import segment_distances, static_band_forces
from hexaband.robot.rotation import matrix_from_angles

PER_POSE = {"band_clearance", "conditioning"}


def variant(raw, section, **values):
    """The default robot with some values of one table ([limits], [band_defaults], ...) replaced."""
    raw[section].update(values)
    return robot_from_dict(raw, f"variant {values}")


def assert_reported(result, name, bands=None, only=False):
    """``name`` is in violated() and in reasons(), per band where it is a per-band constraint."""
    assert result.ok is False
    violated = result.violated()
    assert name in violated
    if only:
        assert violated == [name]
    lines = [s for s in result.reasons() if s.startswith(name + ":")]
    assert lines, result.reasons()
    if name in PER_POSE:
        assert len(lines) == 1
        return lines[0]
    flagged = np.flatnonzero(result.violations[name])
    if bands is not None:
        assert set(flagged) >= set(bands)
    assert [int(re.search(r"band (\d)", s).group(1)) for s in lines] == [int(i) + 1 for i in flagged]
    return lines


def test_home_is_reachable(robot):
    result = robot.check(robot.home_pose)
    assert result.ok is True
    assert result.violated() == [] and result.reasons() == []
    assert set(result.violations) == set(CONSTRAINTS)


def test_geometry_joint_on_hinge_axis(robot):
    joint = robot.base_joints[0] + 0.05 * robot.hinge_axes[0]       # on band 1's hinge axis
    pose = np.r_[joint - robot.platform_joints[0], 0.0, 0.0, 0.0]
    result = robot.check(pose)
    assert_reported(result, "geometry", bands=[0])
    assert np.isnan(result.values["free_length"][0])
    assert not result.violations["geometry"][1:].any()


def test_geometry_joint_inside_drum(robot):
    pose = np.r_[robot.base_joints[0] + [0.0, 0.0, -0.01] - robot.platform_joints[0], 0.0, 0.0, 0.0]
    assert_reported(robot.check(pose), "geometry", bands=[0])


def test_band_exhausted(robot):
    result = robot.check(robot.home_pose + [0, 0, -1.1, 0, 0, 0])
    lines = assert_reported(result, "band_exhausted", bands=range(6))
    assert np.all(result.values["drum_angle"] < 0)
    assert "deg < 0" in lines[0]


def test_free_length_too_long(robot):
    result = robot.check(robot.home_pose + [0, 0, -0.65, 0, 0, 0])
    lines = assert_reported(result, "free_length", bands=range(6), only=True)
    assert np.all(result.values["free_length"] > 1.2)
    assert "allowed [300.00, 1200.00] mm" in lines[0]


def test_free_length_too_short(raw):
    r = variant(raw, "band_defaults", free_length=[0.5, 1.2])
    result = r.check(r.home_pose + [0, 0, 0.2, 0, 0, 0])
    assert_reported(result, "free_length", bands=range(6), only=True)
    assert np.all(result.values["free_length"] < 0.5)


def test_hinge_range(raw):
    r = variant(raw, "limits", hinge_range=[-0.05, 0.05])
    result = r.check(r.home_pose + [0.05, 0, 0, 0, 0, 0])
    assert_reported(result, "hinge_range", only=True)
    flagged = result.violations["hinge_range"]
    assert np.all(np.abs(result.values["hinge_angle"][flagged]) > 0.05)
    assert np.all(np.abs(result.values["hinge_angle"][~flagged]) <= 0.05)


def test_ball_cone_by_pose(robot):
    result = robot.check(robot.home_pose + [0, 0, 0, 0, 0, 1.0])
    assert_reported(result, "ball_cone", bands=[0])
    assert np.all(result.values["cone_angle"][result.violations["ball_cone"]] > robot.ball_cone_half_angle)


def test_ball_cone_by_limit(raw):
    r = variant(raw, "limits", ball_cone_half_angle=0.1)
    result = r.check(r.home_pose + [0, 0, 0, 0.3, 0, 0])
    assert_reported(result, "ball_cone", bands=range(6), only=True)


def test_band_clearance(robot, raw):
    poses = sample_poses(robot, 2000, seed=41)
    clearance = robot.check(poses).values["clearance"]
    pose = poses[np.argmin(clearance)]
    assert clearance.min() < 0.0770 < robot.check(robot.home_pose).values["clearance"]
    r = variant(raw, "limits", band_clearance=0.0770)
    result = r.check(pose)
    line = assert_reported(result, "band_clearance", only=True)
    a, b = result.values["closest_pair"]
    assert f"bands {a + 1} and {b + 1}" in line
    assert result.values["clearance"] == pytest.approx(clearance.min(), abs=1e-15)


def test_band_clearance_against_sampled_bands(robot):
    """The reported clearance is the smallest distance between free bands, found here by sampling."""
    pose = sample_poses(robot, 1, seed=42)[0]
    state = robot.transmission("full").bands(pose)
    T, J = state.departure_point, state.joint
    found = [(brute_segment_distance(T[i], J[i], T[k], J[k]), (i, k)) for i in range(6) for k in range(i + 1, 6)]
    (fine, fine_slack, coarse, coarse_slack), pair = min(found)
    result = robot.check(pose)
    got = result.values["clearance"]
    assert coarse - coarse_slack <= got <= fine + 1e-12
    assert got >= fine - fine_slack and fine_slack < 1e-4
    assert tuple(result.values["closest_pair"]) == pair


def test_conditioning(raw):
    r = variant(raw, "limits", condition_max=4.4)
    result = r.check(r.home_pose + [0, 0, -0.1, 0, 0, 0])
    line = assert_reported(result, "conditioning", only=True)
    assert result.values["condition_number"] > 4.4
    assert "allowed at most 4.4" in line


def test_band_force_slack_band(robot):
    result = robot.check(robot.home_pose + [0.3, 0, 0, 0, 0, 0])
    assert_reported(result, "band_force", bands=[2, 5], only=True)
    assert np.all(result.values["band_force"][result.violations["band_force"]] < 1.0)


def test_band_force_above_limit(raw):
    r = variant(raw, "band_defaults", force=[1.0, 9.5])
    result = r.check(r.home_pose + [0.02, 0, 0, 0, 0, 0])
    lines = assert_reported(result, "band_force", bands=[0], only=True)
    assert np.all(result.values["band_force"][result.violations["band_force"]] > 9.5)
    assert "allowed [1, 9.5] N" in lines[0]


@pytest.mark.parametrize("section, values, name", [
    ("limits", {"hinge_range": [-1e-6, 1e-6]}, "hinge_range"),
    ("limits", {"ball_cone_half_angle": 1e-3}, "ball_cone"),
    ("limits", {"band_clearance": 0.5}, "band_clearance"),
    ("limits", {"condition_max": 4.0}, "conditioning"),
    ("band_defaults", {"force": [9.1, 300.0]}, "band_force"),
    ("band_defaults", {"free_length": [0.7, 1.2]}, "free_length"),
])
def test_variant_with_unreachable_home_is_config_error(raw, section, values, name):
    with pytest.raises(hexaband.ConfigError) as info:
        variant(raw, section, **values)
    assert info.value.problems[0][0] == "home_pose"
    assert f"{name}:" in str(info.value)


def test_static_forces_at_home_hold_the_weight(robot):
    pose = robot.home_pose
    result = robot.check(pose)
    state = robot.transmission("full").bands(pose)
    f, u = result.values["band_force"], state.direction
    weight = robot.mass * robot.gravity
    assert_allclose(f @ u, weight, rtol=0, atol=1e-10)          # Σ f_i u_i = m g
    arms = state.joint - pose[:3]
    com = matrix_from_angles(pose[3:]) @ robot.centre_of_mass
    assert_allclose(np.cross(arms, u).T @ f, np.cross(com, weight), rtol=0, atol=1e-10)
    assert np.all(f > 0)
    assert f.sum() == pytest.approx(robot.mass * 9.81 / np.mean(-u[:, 2]), rel=0.02)


def test_static_forces_balance_everywhere(robot):
    poses = sample_poses(robot, 200, seed=43)
    state = robot.transmission("full").bands(poses)
    f = static_band_forces(robot, poses, state.direction, state.joint)
    assert_allclose(f, robot.check(poses).values["band_force"], rtol=0, atol=0)
    weight = robot.mass * robot.gravity
    assert_allclose(np.einsum("ni,nij->nj", f, state.direction), np.tile(weight, (200, 1)), rtol=0, atol=1e-9)
    arms = state.joint - poses[:, None, :3]
    com = np.einsum("nij,j->ni", matrix_from_angles(poses[:, 3:]), robot.centre_of_mass)
    assert_allclose(np.einsum("ni,nij->nj", f, np.cross(arms, state.direction)), np.cross(com, weight),
                    rtol=0, atol=1e-9)


def brute_segment_distance(p0, p1, q0, q1, n=201):
    """Smallest distance between two segments by sampling, then sampling again around the best sample.

    Returns (fine, fine_slack, coarse, coarse_slack): the two sampled minima and how far below each
    the true minimum can be, from the Lipschitz constants |p1 − p0|, |q1 − q0| of the distance in
    (s, t). The coarse bound is rigorous; the fine one holds when the minimum lies in the refined cell.
    """
    def grid(s_lo, s_hi, t_lo, t_hi):
        s = np.linspace(s_lo, s_hi, n)
        t = np.linspace(t_lo, t_hi, n)
        P = p0 + s[:, None] * (p1 - p0)
        Q = q0 + t[:, None] * (q1 - q0)
        d = np.linalg.norm(P[:, None] - Q[None], axis=-1)
        k = np.unravel_index(np.argmin(d), d.shape)
        return d[k], s[k[0]], t[k[1]], s[1] - s[0], t[1] - t[0]

    def slack(ds, dt):
        return (np.linalg.norm(p1 - p0) * ds + np.linalg.norm(q1 - q0) * dt) / 2

    coarse, s0, t0, ds, dt = grid(0.0, 1.0, 0.0, 1.0)
    coarse_slack = slack(ds, dt)
    fine, _, _, ds, dt = grid(max(s0 - ds, 0.0), min(s0 + ds, 1.0), max(t0 - dt, 0.0), min(t0 + dt, 1.0))
    return fine, slack(ds, dt), coarse, coarse_slack


def test_segment_distances_against_sampling():
    rng = np.random.default_rng(44)
    cases = [rng.normal(size=(4, 3)) for _ in range(150)]
    base = rng.normal(size=(2, 3))
    d = base[1] - base[0]
    off = np.cross(d, [0.0, 0.0, 1.0])
    off *= 0.3 / np.linalg.norm(off)                                                          # 0.3 m square to d
    cases += [
        np.array([base[0], base[1], base[0] + off, base[1] + off]),                           # parallel, overlapping
        np.array([base[0], base[1], base[1] + 0.5 * d, base[1] + 2 * d]),                     # collinear, apart
        np.array([base[0], base[1], base[0] + 0.2 * d, base[0] + 0.7 * d]),                   # collinear, inside
        np.array([base[0], base[1], base[1] + [0.1, 0.2, 0] + d, base[1] + [0.1, 0.2, 0] + 3 * d]),  # parallel, apart
        np.array([[0, 0, 0], [1, 0, 0], [0.5, -1, 0], [0.5, 1, 0]]),                           # crossing
        np.array([[0, 0, 0], [1, 0, 0], [0.5, -1, 0.2], [0.5, 1, 0.2]]),                       # skew
        np.array([[0, 0, 0], [1, 0, 0], [1.5, 0.5, 0.0], [3, 2, 0.0]]),                        # endpoints closest
    ]
    arr = np.array(cases)
    got = segment_distances(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3])
    assert got.shape == (len(cases),)
    for k, (p0, p1, q0, q1) in enumerate(arr):
        fine, fine_slack, coarse, coarse_slack = brute_segment_distance(p0, p1, q0, q1)
        assert coarse - coarse_slack - 1e-12 <= got[k] <= fine + 1e-12, k
        assert got[k] >= fine - fine_slack - 1e-12, k
    assert got[-3] == pytest.approx(0.0, abs=1e-15)
    assert got[-2] == pytest.approx(0.2, abs=1e-15)
    assert got[-1] == pytest.approx(np.hypot(0.5, 0.5), abs=1e-15)
    assert got[150] == pytest.approx(0.3, rel=1e-12)
    assert got[151] == pytest.approx(0.5 * np.linalg.norm(d), rel=1e-12)
    assert got[152] == pytest.approx(0.0, abs=1e-15)


def test_check_batch_shapes(robot):
    poses = np.broadcast_to(robot.home_pose, (4, 5, 6)).copy()
    poses[1, 2] += [0.3, 0, 0, 0, 0, 0]
    poses[3, 4] += [0, 0, -0.65, 0, 0, 0]
    result = robot.check(poses)
    assert result.ok.shape == (4, 5)
    for name in CONSTRAINTS:
        assert result.violations[name].shape == ((4, 5) if name in PER_POSE else (4, 5, 6)), name
    for name in ("free_length", "hinge_angle", "cone_angle", "drum_angle", "band_force"):
        assert result.values[name].shape == (4, 5, 6), name
    assert result.values["clearance"].shape == (4, 5) and result.values["condition_number"].shape == (4, 5)
    assert result.values["closest_pair"].shape == (4, 5, 2)
    expected = np.ones((4, 5), dtype=bool)
    expected[1, 2] = expected[3, 4] = False
    np.testing.assert_array_equal(result.ok, expected)
    assert result.violated((1, 2)) == ["band_force"]
    assert result.violated((3, 4)) == ["free_length"]
    assert result.violated((0, 0)) == [] and result.reasons((0, 0)) == []
    assert len(result.reasons((3, 4))) == 6
    flat = robot.check(poses.reshape(20, 6))
    assert flat.violated(7) == ["band_force"]


def test_check_rejects_bad_input(robot):
    with pytest.raises(hexaband.InputError, match="poses"):
        robot.check(np.zeros((2, 5)))
    with pytest.raises(hexaband.InputError, match="poses"):
        robot.check([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])


def test_check_geometry_equals_the_vectorised_formulas(robot):
    """The check's one pass over poses (cone angles, clearance of every band pair, the Jacobian's
    condition number) equals the same quantities from vectorised numpy formulas, to rounding, at
    reachable and unreachable poses alike; a segment with a point that is not finite has no distance."""
    from itertools import combinations

    from hexaband.robot import kernels as K
    from hexaband.robot.conditioning import conditioning_of
    from hexaband.robot.rotation import matrix_from_angles

    rng = np.random.default_rng(8)
    poses = robot.home_pose + rng.uniform(-1, 1, (300, 6)) * [0.4, 0.4, 0.5, 0.8, 0.8, 0.8]
    result = robot.check(poses)
    aux = robot.transmission("full").evaluate(poses)[2]
    u, joint, T = (aux[..., c:c + 3] for c in (K.AUX_DIRECTION, K.AUX_JOINT, K.AUX_DEPARTURE))
    ball = np.einsum("nij,kj->nki", matrix_from_angles(poses[:, 3:]), robot.ball_axes)
    cone = np.arccos(np.clip(-np.einsum("nki,nki->nk", u, ball), -1.0, 1.0))
    np.testing.assert_allclose(result.values["cone_angle"], cone, rtol=0, atol=1e-13)
    pairs = np.array(list(combinations(range(6), 2)))
    gaps = segment_distances(T[:, pairs[:, 0]], joint[:, pairs[:, 0]], T[:, pairs[:, 1]], joint[:, pairs[:, 1]])
    clearance = np.where(np.isnan(gaps), np.inf, gaps).min(axis=1)
    np.testing.assert_allclose(result.values["clearance"], clearance, rtol=0, atol=1e-15)
    J = np.concatenate([u, np.cross(joint - poses[:, None, :3], u)], axis=-1)
    cond = conditioning_of(J, robot.characteristic_length).condition_number
    np.testing.assert_allclose(result.values["condition_number"], cond, rtol=1e-12)
    assert np.any(result.ok) and not np.all(result.ok)
    assert np.isnan(segment_distances(np.zeros(3), np.ones(3), np.full(3, np.nan), np.ones(3)))


def test_condition_numbers_take_the_reference_at_the_limit(robot, raw):
    """The check's condition numbers equal ``conditioning_of``'s SVD to 1e-13; within CONDITION_RECHECK
    of the limit they are the SVD's own values (so the verdict is the reference's), and so are those
    of a singular Jacobian (a vanishing column); a non-finite entry reads NaN."""
    from hexaband.robot.conditioning import conditioning_of
    from hexaband.robot.reachability import condition_numbers

    poses = robot.home_pose + np.random.default_rng(9).uniform(-1, 1, (50, 6)) * [0.1, 0.1, 0.1, 0.3, 0.3, 0.3]
    J = robot.transmission("full").jacobian(poses)
    reference = conditioning_of(J, robot.characteristic_length).condition_number
    assert_allclose(condition_numbers(robot, J), reference, rtol=1e-13)
    k = int(np.argmax(reference))     # the worst pose, above home's, so that home stays reachable
    at_limit = variant(raw, "limits", condition_max=float(reference[k]))
    assert condition_numbers(at_limit, J)[k] == reference[k]
    odd = np.stack([J[0], J[0], J[0]])
    odd[1][:, 2] = 0.0
    odd[2][0, 0] = np.nan
    got = condition_numbers(robot, odd)
    assert got[1] == conditioning_of(odd[1], robot.characteristic_length).condition_number > 1e15
    assert np.isnan(got[2])


def test_stream_check_reports_the_check_of_its_samples(robot, raw):
    """A stream's band-space check solves the band model, the statics and the workspace check in one
    pass along its samples (``dynamics.band_space_along``): its verdict equals ``robot.check`` of the
    samples bit for bit, unreachable samples included; a sample at ``condition_max`` takes the
    reference SVD's value of its twist Jacobian (from a cold solve of its band model)."""
    from hexaband.motion.plan import stream_feasibility
    from hexaband.robot.conditioning import conditioning_of
    from hexaband.robot.reachability import twist_jacobians

    t = np.linspace(0.0, 1.0, 400)[:, None]
    poses = robot.home_pose + np.sin(np.pi * t) * [0.25, 0.1, 0.05, 0.6, 0.3, 0.2]   # leaves the workspace
    verdict, alone = stream_feasibility(robot, poses, 1e-3).reachability, robot.check(poses, along=True)
    assert np.any(verdict.ok) and not np.all(verdict.ok)
    assert np.array_equal(verdict.ok, alone.ok)
    for name in alone.violations:
        assert np.array_equal(verdict.violations[name], alone.violations[name]), name
    for name in alone.values:
        assert np.array_equal(verdict.values[name], alone.values[name], equal_nan=True), name

    k = int(np.argmax(np.where(alone.ok, alone.values["condition_number"], 0.0)))
    at_limit = variant(raw, "limits", condition_max=float(alone.values["condition_number"][k]))
    got = stream_feasibility(at_limit, poses, 1e-3).reachability.values["condition_number"][k]
    aux = at_limit.transmission("full").evaluate(poses[k:k + 1], jacobian=False)[2]
    assert got == conditioning_of(twist_jacobians(poses[k:k + 1], aux), at_limit.characteristic_length).condition_number[0]


@pytest.mark.parametrize("along", [False, True])
def test_a_large_batch_is_checked_in_chunks_with_the_same_verdicts(monkeypatch, along):
    from hexaband.robot import reachability

    robot = hexaband.load_robot()
    rng = np.random.default_rng(7)
    poses = robot.home_pose + rng.normal(0.0, 1.0, (1000, 6)) * [0.05, 0.05, 0.05, 0.1, 0.1, 0.1]
    whole = robot.check(poses, along=along)
    monkeypatch.setattr(reachability, "CHECK_CHUNK", 128)         # 8 chunks (a multiple of WARM_RESTART)
    chunked = robot.check(poses.reshape(10, 100, 6), along=along)
    assert chunked.ok.shape == (10, 100) and np.array_equal(chunked.ok.ravel(), whole.ok)
    assert 0 < whole.ok.sum() < len(poses)                        # both verdicts occur
    for name in CONSTRAINTS:
        assert np.array_equal(chunked.violations[name].reshape(whole.violations[name].shape), whole.violations[name])
    for name, value in whole.values.items():
        assert_allclose(chunked.values[name].reshape(value.shape), value, rtol=1e-9, atol=1e-12)
