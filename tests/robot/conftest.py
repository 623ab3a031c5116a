"""Shared fixtures for the robot-model tests (the default robot and its file as a dict are suite-wide)."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.robot import default_robot_path
from hexaband.robot.rotation import angles_from_matrix, matrix_from_angles


@pytest.fixture(scope="session")
def default_text() -> str:
    """The default robot file's TOML text."""
    return default_robot_path().read_text(encoding="utf-8")


def skew(w: np.ndarray) -> np.ndarray:
    """[w]×, the cross-product matrix of a 3-vector."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def expm_so3(w: np.ndarray) -> np.ndarray:
    """exp([w]×) by Rodrigues' formula."""
    th = np.linalg.norm(w)
    K = skew(w)
    if th < 1e-12:
        return np.eye(3) + K + K @ K / 2.0
    return np.eye(3) + np.sin(th) / th * K + (1.0 - np.cos(th)) / th**2 * K @ K


def moved(pose: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """Pose moved by twist [δt, δω]: t ← t + δt, R ← exp([δω]×)·R, angles kept near the old ones."""
    pose = np.asarray(pose, dtype=float)
    R = expm_so3(np.asarray(twist[3:], dtype=float)) @ matrix_from_angles(pose[3:])
    return np.concatenate([pose[:3] + twist[:3], angles_from_matrix(R, near=pose[3:])])


@pytest.fixture(scope="session")
def twist_step():
    """``moved(pose, twist)``: apply a base-frame twist [δt (m), δω (rad)] to a pose."""
    return moved


def central_difference(f, x: np.ndarray, h: float, step=None) -> np.ndarray:
    """Columns d f / d x_k by central differences; ``step(x, dx)`` moves x (default x + dx)."""
    step = step or (lambda x0, dx: x0 + dx)
    cols = []
    for k in range(len(x)):
        dx = np.zeros(len(x))
        dx[k] = h
        cols.append((f(step(x, dx)) - f(step(x, -dx))) / (2.0 * h))
    return np.stack(cols, axis=-1)


@pytest.fixture(scope="session")
def finite_jacobian():
    """``central_difference(f, x, h, step=None)``: finite-difference Jacobian, one column per x_k."""
    return central_difference
