"""Rotation convention R = Rz(a)·Ry(b)·Rx(c): matrices, angle recovery, gimbal lock and the rate map."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from hexaband.robot.rotation import angles_from_matrix, matrix_from_angles, rate_map

HALF_PI = math.pi / 2


def listing_matrix(a: float, b: float, c: float) -> np.ndarray:
    """The paper's ACSPL+ listing terms, written out one by one."""
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    return np.array([
        [ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
        [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
        [-sb, cb * sc, cb * cc],
    ])


def elementary(a: float, b: float, c: float) -> np.ndarray:
    """Rz(a)·Ry(b)·Rx(c) as a product of the three elementary rotations."""
    Rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    Ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    Rx = np.array([[1, 0, 0], [0, math.cos(c), -math.sin(c)], [0, math.sin(c), math.cos(c)]])
    return Rz @ Ry @ Rx


angle = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)


@settings(max_examples=200, derandomize=True, deadline=None, database=None)
@given(angle, angle, angle)
def test_matrix_matches_listing_terms(a, b, c):
    R = matrix_from_angles([a, b, c])
    assert R.shape == (3, 3)
    assert_allclose(R, listing_matrix(a, b, c), rtol=0, atol=1e-15)
    assert_allclose(R, elementary(a, b, c), rtol=0, atol=1e-14)
    assert_allclose(R @ R.T, np.eye(3), rtol=0, atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


def test_matrix_batch_shape_and_values():
    rng = np.random.default_rng(11)
    angles = rng.uniform(-4, 4, size=(4, 5, 3))
    R = matrix_from_angles(angles)
    assert R.shape == (4, 5, 3, 3)
    for idx in np.ndindex(4, 5):
        assert_allclose(R[idx], listing_matrix(*angles[idx]), rtol=0, atol=1e-15)


def test_matrix_is_active_rotation_about_named_axes():
    # Rz(π/2) turns the base x axis into y; Ry(π/2) turns z into x; Rx(π/2) turns y into z.
    assert_allclose(matrix_from_angles([HALF_PI, 0, 0]) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    assert_allclose(matrix_from_angles([0, HALF_PI, 0]) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    assert_allclose(matrix_from_angles([0, 0, HALF_PI]) @ [0, 1, 0], [0, 0, 1], atol=1e-15)


@settings(max_examples=200, derandomize=True, deadline=None, database=None)
@given(st.floats(-math.pi, math.pi - 1e-9), st.floats(-HALF_PI + 1e-6, HALF_PI - 1e-6),
       st.floats(-math.pi, math.pi - 1e-9))
def test_angles_round_trip_principal(a, b, c):
    out = angles_from_matrix(matrix_from_angles([a, b, c]))
    assert_allclose(out, [a, b, c], rtol=0, atol=1e-9)


def test_angles_round_trip_batch():
    rng = np.random.default_rng(3)
    n = 2000
    angles = np.column_stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-HALF_PI + 1e-3, HALF_PI - 1e-3, n),
                              rng.uniform(-math.pi, math.pi, n)]).reshape(4, 500, 3)
    out = angles_from_matrix(matrix_from_angles(angles))
    assert out.shape == (4, 500, 3)
    assert_allclose(out, angles, rtol=0, atol=1e-12)
    # Default range: a, c in [−π, π), b in [−π/2, π/2].
    assert np.all(out[..., [0, 2]] >= -math.pi) and np.all(out[..., [0, 2]] < math.pi)


def test_angles_near_keeps_a_and_c_within_pi_of_reference():
    rng = np.random.default_rng(5)
    n = 1000
    truth = np.column_stack([rng.uniform(-20, 20, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-20, 20, n)])
    # References within ±(π − margin) of the truth: the nearest turn is then the truth itself.
    near = truth + rng.uniform(-3.0, 3.0, size=(n, 3))
    out = angles_from_matrix(matrix_from_angles(truth), near=near)
    assert_allclose(out, truth, rtol=0, atol=1e-9)
    # Any reference: a and c within π of it, and the same rotation.
    near = rng.uniform(-50, 50, size=(n, 3))
    out = angles_from_matrix(matrix_from_angles(truth), near=near)
    assert np.all(np.abs(out[:, [0, 2]] - near[:, [0, 2]]) <= math.pi + 1e-12)
    assert_allclose(out[:, 1], truth[:, 1], rtol=0, atol=1e-9)
    assert_allclose(matrix_from_angles(out), matrix_from_angles(truth), rtol=0, atol=1e-12)


def test_angles_near_broadcasts_one_reference():
    truth = np.array([[7.0, 0.2, -7.0], [6.5, -0.3, -6.5]])
    out = angles_from_matrix(matrix_from_angles(truth), near=[7.0, 0.0, -7.0])
    assert_allclose(out, truth, rtol=0, atol=1e-12)


@pytest.mark.parametrize("b", [HALF_PI, -HALF_PI])
def test_gimbal_lock_reproduces_matrix(b):
    rng = np.random.default_rng(7)
    for a, c, near_c in rng.uniform(-3, 3, size=(50, 3)):
        R = matrix_from_angles([a, b, c])
        out = angles_from_matrix(R, near=[0.0, 0.0, near_c])
        assert out[1] == pytest.approx(b, abs=1e-7)
        assert out[2] == pytest.approx(near_c, abs=1e-12), "at gimbal lock c is taken from near"
        assert_allclose(matrix_from_angles(out), R, rtol=0, atol=1e-12)
        # Only a ∓ c is defined: it must be preserved modulo 2π.
        combo = (out[0] - out[2], a - c) if b > 0 else (out[0] + out[2], a + c)
        assert math.remainder(combo[0] - combo[1], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def vee(W: np.ndarray) -> np.ndarray:
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2.0


def test_rate_map_against_finite_differences():
    rng = np.random.default_rng(9)
    h = 1e-6
    for _ in range(100):
        angles = np.array([rng.uniform(-3, 3), rng.uniform(-1.4, 1.4), rng.uniform(-3, 3)])
        rates = rng.normal(size=3)
        R = matrix_from_angles(angles)
        dR = (matrix_from_angles(angles + h * rates) - matrix_from_angles(angles - h * rates)) / (2 * h)
        W = dR @ R.T
        assert_allclose(W, -W.T, rtol=0, atol=1e-8)     # Ṙ·Rᵀ is skew
        assert_allclose(rate_map(angles) @ rates, vee(W), rtol=0, atol=1e-8)


def test_rate_map_batch_shape_and_singularity():
    angles = np.random.default_rng(2).uniform(-1, 1, size=(4, 5, 3))
    E = rate_map(angles)
    assert E.shape == (4, 5, 3, 3)
    assert_allclose(E[2, 3], rate_map(angles[2, 3]), rtol=0, atol=0)
    # At b = ±π/2 the z and x rotation axes line up: E is singular.
    assert abs(np.linalg.det(rate_map([0.3, HALF_PI, -0.2]))) < 1e-15
    assert abs(np.linalg.det(rate_map([0.3, 0.2, -0.2]))) == pytest.approx(math.cos(0.2), rel=1e-12)
