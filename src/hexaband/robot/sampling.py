"""Seeded random poses around the home pose, optionally only reachable ones."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

if TYPE_CHECKING:
    from .model import Robot

__all__ = ["sample_poses"]


def sample_poses(robot: "Robot", n: int, seed: int = 0, position_range: float = 0.2,
                 angle_range: float = 0.8, reachable: bool = True, batch: int = 20000) -> NDArray[np.float64]:
    """Draw n poses uniformly in a box around the home pose.

    Parameters
    ----------
    robot : Robot
    n : int
        Number of poses.
    seed : int
        Seed of the generator; the same seed gives the same poses.
    position_range : float
        m, half-width of the box in x, y and z.
    angle_range : float
        rad, half-width of the box in a, b and c.
    reachable : bool
        Keep only poses that pass ``robot.check`` (rejection sampling).
    batch : int
        Poses drawn per round.

    Returns
    -------
    poses : ndarray, shape (n, 6)
        m and rad.

    Raises
    ------
    InputError
        If fewer than n reachable poses turn up in 200 rounds (the box is mostly unreachable).
    """
    if n < 0 or position_range < 0 or angle_range < 0:
        raise InputError(f"sample_poses: n={n}, position_range={position_range} m, angle_range={angle_range} rad "
                         "must all be ≥ 0")
    rng = np.random.default_rng(seed)
    half = np.array([position_range] * 3 + [angle_range] * 3)
    found: list[NDArray[np.float64]] = []
    count = 0
    for _ in range(200):
        if count >= n:
            break
        poses = robot.home_pose + rng.uniform(-half, half, size=(batch, 6))
        if reachable:
            poses = poses[robot.check(poses).ok]
        found.append(poses)
        count += len(poses)
    if count < n:
        raise InputError(f"sample_poses: only {count} of {n} reachable poses found in a box of ±{position_range} m, "
                         f"±{angle_range} rad around home; use a smaller box")
    return np.concatenate(found)[:n] if found else np.zeros((0, 6))
