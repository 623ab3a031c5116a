"""The one band-tension solver: hand calculations, the dynamics by finite differences, the singular rule."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from numba import njit

from hexaband.errors import InputError
from hexaband.robot import statics
from hexaband.robot.rotation import matrix_from_angles
from hexaband.robot.statics import band_tensions, pack_platform, tensions_at, tensions_into

# Three pairs of bands along x, y, z with unit arms, platform at the origin (see the hand solutions).
CUBE_U = np.array([[1, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1]], dtype=float)
CUBE_JOINTS = np.array([[0, 1, 0], [0, 0, 1], [0, 0, 1], [1, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
ORIGIN = np.zeros(6)


def cube_platform(inertia=np.eye(3)):
    """A 2 kg body, centre of mass at the origin, gravity 10 m/s² down."""
    return SimpleNamespace(mass=2.0, centre_of_mass=np.zeros(3), inertia=np.asarray(inertia, float),
                           gravity=np.array([0.0, 0.0, -10.0]), characteristic_length=0.5)


# For the cube, with F the force and M the moment the bands must supply, the six equations are
# f0 + f1 = Fx, f2 + f3 = Fy, f4 + f5 = Fz, f5 − f2 = Mx, f1 − f4 = My, f3 − f0 = Mz; solved by hand:
@pytest.mark.parametrize("acceleration, omega, inertia, expected", [
    # at rest: F = m·g = (0, 0, −20), M = 0 → f0 = 10
    ((0, 0, 0, 0, 0, 0), (0, 0, 0), np.eye(3), (10, -10, -10, 10, -10, -10)),
    # a = (1, 0, 0): F = m(g − a) = (−2, 0, −20) → f1 − f0 = −20, f0 + f1 = −2
    ((1, 0, 0, 0, 0, 0), (0, 0, 0), np.eye(3), (9, -11, -9, 9, -11, -9)),
    # α = (0, 0, 2), I = diag(1, 1, 3): M = −I·α = (0, 0, −6) → f3 = f0 − 6, −2·f0 + 6 = −20
    ((0, 0, 0, 0, 0, 2), (0, 0, 0), np.diag([1.0, 1.0, 3.0]), (13, -13, -7, 7, -13, -7)),
    # ω = (1, 1, 0), I = diag(1, 2, 3): ω × I·ω = (0, 0, 1), M = (0, 0, −1) → f0 = 10.5
    ((0, 0, 0, 0, 0, 0), (1, 1, 0), np.diag([1.0, 2.0, 3.0]), (10.5, -10.5, -9.5, 9.5, -10.5, -9.5)),
])
def test_hand_solutions_of_the_cube(acceleration, omega, inertia, expected):
    body = cube_platform(inertia)
    f = band_tensions(body, ORIGIN, CUBE_U, CUBE_JOINTS, acceleration, np.concatenate([[0, 0, 0], omega]))
    np.testing.assert_allclose(f, expected, rtol=0, atol=1e-12)


def test_offset_centre_of_mass_hand_solution():
    # Centre of mass at (0, 0, 0.5): the weight's moment R·c × m·g = (0, 0, 0.5) × (0, 0, −20) = 0, but
    # an acceleration a = (1, 0, 0) gives −R·c × m·a = −(0, 0, 0.5) × (2, 0, 0) = (0, −1, 0):
    # F = (−2, 0, −20), My = −1 → f1 − f4 = −1 on top of the earlier case: f0 = 9.5.
    body = cube_platform()
    body.centre_of_mass = np.array([0.0, 0.0, 0.5])
    f = band_tensions(body, ORIGIN, CUBE_U, CUBE_JOINTS, [1, 0, 0, 0, 0, 0])
    f0 = 9.5
    np.testing.assert_allclose(f, [f0, -2 - f0, -f0, f0, -2 - f0 + 1, -f0], atol=1e-12)


def test_singular_pose_rule():
    body = cube_platform()
    twin = CUBE_U.copy()
    twin[5] = twin[4]                           # bands 4 and 5 parallel with arms that make no moment about x
    joints = CUBE_JOINTS.copy()
    joints[5] = joints[4]
    assert np.all(np.isnan(band_tensions(body, ORIGIN, twin, joints)))
    broken = CUBE_U.copy()
    broken[2] = np.nan                          # no band geometry
    assert np.all(np.isnan(band_tensions(body, ORIGIN, broken, CUBE_JOINTS)))
    # Just off singular (pivot ratio 1e-9 ≫ SINGULAR_PIVOT_RATIO) it still solves, exactly.
    near = joints.copy()
    near[5] = [1.0, 1e-9, 0.0]
    f = band_tensions(body, ORIGIN, twin, near)
    assert np.all(np.isfinite(f))
    A = np.concatenate([twin, np.cross(near, twin)], axis=-1).T
    np.testing.assert_allclose(A @ f, [0, 0, -20, 0, 0, 0], atol=1e-6)


@njit
def _from_numba(pose, u, joints, platform, motion, f):
    work = np.empty((6, 7))
    return tensions_into(pose, u, joints, platform, motion, 1.0, work, f)


def test_scalar_kernel_from_numba_code_matches_the_vectorised_api(robot):
    pose = robot.home_pose + [0.02, -0.01, 0.01, 0.05, -0.03, 0.1]
    state = robot.transmission("full").bands(pose)
    motion = np.array([0.3, -0.2, 1.0, 2.0, -1.0, 0.5, 0.4, 0.1, -0.3])
    f = np.empty(6)
    assert _from_numba(pose, state.direction, state.joint, pack_platform(robot), motion, f)
    expected = band_tensions(robot, pose, state.direction, state.joint, motion[:6],
                             np.concatenate([[0, 0, 0], motion[6:]]))
    np.testing.assert_allclose(f, expected, rtol=1e-13, atol=1e-12)
    singular = np.zeros((6, 3))
    assert not _from_numba(pose, singular, state.joint, pack_platform(robot), motion, f)
    assert np.all(np.isnan(f))


def _trajectory(robot, t):
    """A smooth pose trajectory (m, rad) around home."""
    amp = np.array([0.02, -0.015, 0.01, 0.08, -0.06, 0.12])
    freq = np.array([1.3, 0.9, 1.7, 1.1, 1.9, 0.7]) * 2 * np.pi
    return robot.home_pose + amp * np.sin(freq * np.asarray(t)[..., None] + np.arange(6))


def test_newton_euler_by_finite_differences_of_the_motion(robot):
    """The tensions reproduce the momentum's rate: Σ pulls + m·g = d(m·v_c)/dt, moments about the
    centre of mass = dH/dt with H = R·I_c·Rᵀ·ω, every derivative a central difference of the pose."""
    h = 1e-4
    t0 = 0.37
    times = t0 + h * np.arange(-2, 3)
    poses = _trajectory(robot, times)
    R = matrix_from_angles(poses[:, 3:])
    com = poses[:, :3] + R @ robot.centre_of_mass

    def rate(x):   # central difference at the three inner samples
        return (x[2:] - x[:-2]) / (2 * h)

    Rdot = rate(R)
    W = Rdot @ np.swapaxes(R[1:-1], -1, -2)
    omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1)            # samples 1, 2, 3
    alpha = (omega[2] - omega[0]) / (2 * h)
    acc = (poses[3, :3] - 2 * poses[2, :3] + poses[1, :3]) / h**2
    pose = poses[2]
    state = robot.transmission("full").bands(pose)
    f = band_tensions(robot, pose, state.direction, state.joint, np.concatenate([acc, alpha]),
                      np.concatenate([[0, 0, 0], omega[1]]))
    pull = -f[:, None] * state.direction
    com_acc = (com[3] - 2 * com[2] + com[1]) / h**2
    np.testing.assert_allclose(pull.sum(axis=0) + robot.mass * robot.gravity, robot.mass * com_acc,
                               rtol=0, atol=2e-5 * robot.mass)
    H = np.einsum("nij,jk,nlk,nl->ni", R[1:-1], robot.inertia, R[1:-1], omega)
    moment = np.cross(state.joint - com[2], pull).sum(axis=0)
    np.testing.assert_allclose(moment, (H[2] - H[0]) / (2 * h), rtol=0, atol=1e-4 * np.abs(moment).max())
    # The velocity terms matter here: leaving ω out changes the moments well beyond the tolerance.
    still = band_tensions(robot, pose, state.direction, state.joint, np.concatenate([acc, alpha]))
    assert np.abs(still - f).max() > 100 * 2e-5 * robot.mass


def test_linear_in_the_load_and_quadratic_in_time_scaling(robot):
    poses = _trajectory(robot, np.linspace(0, 1, 7))
    state = robot.transmission("full").bands(poses)
    acc = np.tile([0.5, -0.3, 0.8, 1.5, -2.0, 1.0], (7, 1))
    vel = np.tile([0.1, 0.2, 0.0, 0.6, -0.4, 0.3], (7, 1))
    total = band_tensions(robot, poses, state.direction, state.joint, acc, vel)
    static = band_tensions(robot, poses, state.direction, state.joint)
    dynamic = band_tensions(robot, poses, state.direction, state.joint, acc, vel, gravity_scale=0.0)
    np.testing.assert_allclose(total, static + dynamic, rtol=1e-12, atol=1e-10)
    s = 1.7   # the same path s times faster: acceleration s², angular velocity s
    faster = band_tensions(robot, poses, state.direction, state.joint, s**2 * acc, s * vel, gravity_scale=0.0)
    np.testing.assert_allclose(faster, s**2 * dynamic, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(tensions_at(robot, poses), static, rtol=1e-13)
    assert np.allclose(static, robot.check(poses).values["band_force"], rtol=1e-13)


def test_payload_shifts_mass_centre_and_inertia(robot):
    mp, cp = 0.4, np.array([0.01, -0.02, 0.03])
    packed = pack_platform(robot, mp, cp)
    m = robot.mass + mp
    c = (robot.mass * robot.centre_of_mass + mp * cp) / m
    assert packed[statics.PLATFORM_MASS] == pytest.approx(m)
    np.testing.assert_allclose(packed[statics.PLATFORM_COM:statics.PLATFORM_COM + 3], c, rtol=1e-14)
    # Parallel axes: the inertia about the combined centre of the body and a point mass.
    d0, d1 = robot.centre_of_mass - c, cp - c
    expected = (robot.inertia + robot.mass * (d0 @ d0 * np.eye(3) - np.outer(d0, d0))
                + mp * (d1 @ d1 * np.eye(3) - np.outer(d1, d1)))
    np.testing.assert_allclose(packed[statics.PLATFORM_INERTIA:statics.PLATFORM_INERTIA + 9].reshape(3, 3),
                               expected, rtol=1e-13, atol=1e-16)
    # Statically the payload is a heavier platform with the combined centre of mass.
    heavier = SimpleNamespace(mass=m, centre_of_mass=c, inertia=robot.inertia, gravity=robot.gravity,
                              characteristic_length=robot.characteristic_length)
    pose = robot.home_pose + [0.01, 0.0, -0.01, 0.0, 0.05, 0.0]
    state = robot.transmission("full").bands(pose)
    np.testing.assert_allclose(band_tensions(robot, pose, state.direction, state.joint, platform=packed),
                               band_tensions(heavier, pose, state.direction, state.joint), rtol=1e-12)
    with pytest.raises(InputError, match="payload_mass"):
        pack_platform(robot, -1.0)


def test_one_factorisation_gives_each_solve_bit_for_bit():
    """``static_and_dynamic_into`` equals ``static_tensions_into`` and ``tensions_into(…, 0.0, …)``
    exactly, on random band geometry and motions, and is NaN for both at a singular system."""
    import hexaband

    robot = hexaband.load_robot()
    platform = pack_platform(robot)
    rng = np.random.default_rng(5)
    for _ in range(50):
        pose = robot.home_pose + rng.uniform(-1, 1, 6) * [0.03, 0.03, 0.03, 0.2, 0.2, 0.2]
        state = robot.transmission("full").bands(pose)
        u, p = np.ascontiguousarray(state.direction), np.ascontiguousarray(state.joint)
        motion = rng.normal(size=statics.MOTION_SIZE)
        static, dynamic, one, other = (np.empty(6) for _ in range(4))
        assert statics.static_and_dynamic_into(pose, u, p, platform, motion, np.empty((6, 8)), static, dynamic)
        statics.static_tensions_into(pose, u, p, platform, np.empty((6, 7)), one)
        tensions_into(pose, u, p, platform, motion, 0.0, np.empty((6, 7)), other)
        assert np.array_equal(static, one) and np.array_equal(dynamic, other)
    parallel = np.tile([0.0, 0.0, 1.0], (6, 1))          # six parallel bands carry no moment about z
    static, dynamic = np.empty(6), np.empty(6)
    assert not statics.static_and_dynamic_into(robot.home_pose, parallel, p, platform, motion, np.empty((6, 8)),
                                               static, dynamic)
    assert np.isnan(static).all() and np.isnan(dynamic).all()
