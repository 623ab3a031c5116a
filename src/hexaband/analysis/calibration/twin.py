"""Calibration data measured on the twin: encoder counts and the true pose after settling at each pose.

The twin's displacement sensors play the laser tracker (without its noise: give the instrument's σ to
``Measurements`` if it should be modelled) and its bands stretch as real ones do, so a calibration
with the ``youngs_modulus`` group recovers the stiffness the twin was built with.
"""

from __future__ import annotations

from functools import partial

import numpy as np
from numpy.typing import ArrayLike

from ...errors import HexabandError, InputError
from ...robot.model import Robot
from ..accuracy.map import SETTLE_S, measure_pose
from ..executor import Executor, run_map
from .fit import Measurements

__all__ = ["twin_measurements"]


def twin_measurements(robot: Robot, poses: ArrayLike, sigma_position: float = 1e-7, sigma_angle: float = 1e-7,
                      settle: float = SETTLE_S, level: str = "full",
                      executor: Executor | None = None, plant: Robot | None = None) -> Measurements:
    """Move a fresh twin to each pose (m, rad), let it settle, and read (counts, true pose).

    Parameters
    ----------
    robot : Robot
    poses : array-like (n, 6)
        Reachable commanded poses.
    sigma_position, sigma_angle : float
        m and rad: the noise the calibration assumes for the poses (the twin's sensors are exact; the
        default stands for an interferometer-grade instrument).
    settle : float
        s of rest before reading.
    level : str
        The twin's compensation level (which pose the counts come from does not matter: they are read).
    executor : Executor, optional
        Where the runs execute; default serially in this process.
    plant : Robot, optional
        The machine as built (default ``robot``: then the measurement is the twin of its own file).

    Raises
    ------
    HexabandError
        If a run faulted (its pose has no reading).
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=np.float64))
    if poses.ndim != 2 or poses.shape[-1] != 6 or not np.all(np.isfinite(poses)):
        raise InputError(f"poses: shape {poses.shape}; give finite (n, 6) poses in m and rad")
    readings = run_map(executor, partial(measure_pose, robot, float(settle), plant=plant), [(level, p, 0.0) for p in poses])
    for k, r in enumerate(readings):
        if r.faults:
            raise HexabandError(f"twin measurement at pose {k} {poses[k].tolist()}: {'; '.join(r.faults)}")
    return Measurements(np.stack([r.counts for r in readings]), np.stack([r.true for r in readings]),
                        float(sigma_position), float(sigma_angle))
