"""A measurement campaign on the twin: the poses a laser tracker should visit, and what it reads there.

``campaign_poses`` picks N poses from seeded random candidates the twin can rest at (its planner's
rule, ``accuracy.map.twin_can_rest``), greedily maximising the determinant of the calibration's
information matrix JᵀJ (D-optimal; J the motor lengths' sensitivity to the parameters, columns
scaled by each group's typical size), so the parameters become identifiable with few poses.
``campaign`` moves a twin whose plant is the machine as built to each pose, lets it settle, and
reads the encoder counts and the true pose with the tracker's noise added (seeded), and the
temperature channel — the rows ``files.write_measurements`` writes and ``hexaband calibrate`` reads.
"""

from __future__ import annotations

from functools import partial

import numpy as np
from numpy.typing import NDArray

from ...errors import HexabandError, InputError
from ...robot.model import Robot
from ...robot.sampling import sample_poses
from ..accuracy.map import MOVE_LIMITS, SETTLE_S, twin_can_rest
from ..executor import Executor, run_map
from .fit import FD_STEP, Measurements, level_transmission
from .params import DEFAULT_GROUPS, ParameterSet, pinned_dict

__all__ = ["campaign_poses", "campaign", "CANDIDATES_PER_POSE", "POSITION_RANGE", "ANGLE_RANGE"]

CANDIDATES_PER_POSE = 10           # random candidates drawn per pose wanted
POSITION_RANGE = 0.06              # m, half-width of the candidates' position box around home
ANGLE_RANGE = float(np.radians(8.0))   # rad, half-width of their angles


def _sensitivity(robot: Robot, poses: NDArray[np.float64], groups: tuple[str, ...], level: str) -> NDArray[np.float64]:
    """(n, 6, p): change of the modelled counts' motor length m(pose) − zero_offset (what the fit's
    residuals compare) per scaled parameter step, by central differences, m."""
    params = ParameterSet(tuple(groups))
    raw = pinned_dict(robot)
    x0, scale = params.vector(raw), params.scales

    def model(values: NDArray[np.float64]) -> NDArray[np.float64]:
        candidate = params.robot(raw, values)
        return level_transmission(candidate, level).motor_lengths(poses) - candidate.zero_offset

    cols = []
    for j in range(len(params)):
        step = np.zeros(len(params))
        step[j] = FD_STEP * scale[j]
        cols.append((model(x0 + step) - model(x0 - step)) / (2 * FD_STEP))
    return np.stack(cols, axis=-1)


def campaign_poses(robot: Robot, n: int, seed: int = 0, groups: tuple[str, ...] = DEFAULT_GROUPS,
                   level: str = "full", candidates: int | None = None) -> NDArray[np.float64]:
    """N poses (m, rad) for a calibration campaign: D-optimal among seeded random candidates.

    Parameters
    ----------
    robot : Robot
        The nominal robot (what is known before calibrating).
    n : int
        Poses wanted; 6n must reach the number of parameters.
    seed : int
        Seeds the candidates.
    groups : tuple of str
        The parameter groups the campaign is to identify.
    level : str
        Band model of the sensitivity (``full`` suffices for geometry; ``elastic`` where the modulus counts).
    candidates : int, optional
        Candidates drawn; default ``CANDIDATES_PER_POSE``·n.
    """
    params = ParameterSet(tuple(groups))
    if int(n) < 1 or 6 * int(n) < len(params):
        raise InputError(f"poses {n}: give at least {-(-len(params) // 6)} for {len(params)} parameters")
    n = int(n)
    want = int(candidates or CANDIDATES_PER_POSE * n)
    box = sample_poses(robot, 3 * want, seed=seed, position_range=POSITION_RANGE, angle_range=ANGLE_RANGE)
    pool = box[twin_can_rest(robot, box)][:want]
    if len(pool) < n:
        raise InputError(f"poses {n}: only {len(pool)} of {3 * want} candidates are poses the twin can rest at")
    J = _sensitivity(robot, pool, groups, level)                 # (m, 6, p)
    p = J.shape[-1]
    # Greedy D-optimal: each step adds the candidate that most raises det(M), M = δI + Σ J_kᵀJ_k, i.e.
    # the largest det(I + J_k·M⁻¹·J_kᵀ); δ keeps M invertible before p/6 poses are in.
    M = 1e-12 * np.eye(p) * float(np.mean(J ** 2)) * len(pool)
    chosen: list[int] = []
    free = np.ones(len(pool), dtype=bool)
    for _ in range(n):
        Minv = np.linalg.inv(M)
        gain = np.linalg.slogdet(np.eye(6) + J @ Minv @ np.swapaxes(J, -1, -2))[1]
        gain[~free] = -np.inf
        k = int(np.argmax(gain))
        chosen.append(k)
        free[k] = False
        M = M + J[k].T @ J[k]
    return pool[chosen]


def _reading(robot: Robot, plant: Robot, settle: float, level: str | None, temperature, pose: NDArray[np.float64]):
    """Counts, true pose and temperature reading of one fresh twin moved home → pose and settled."""
    from ...backends import connect

    with connect("sim", robot=robot, plant=plant, compensation=level, temperature=temperature) as ctl:
        ctl.enable()
        ctl.move_to(pose, limits=MOVE_LIMITS)
        ctl.wait()
        ctl.sleep(settle)
        state = ctl.state()
        faults = [str(f) for f in ctl.faults]
    if faults:
        raise HexabandError(f"campaign pose {pose.tolist()}: the twin faulted ({'; '.join(faults)})")
    return np.asarray(state.motor_counts, dtype=np.int64), np.asarray(state.pose_true, dtype=np.float64), \
        float(state.temperature)


def campaign(robot: Robot, plant: Robot, poses: NDArray[np.float64], sigma_position: float, sigma_angle: float,
             seed: int = 0, settle: float = SETTLE_S, level: str | None = None, temperature=None,
             executor: Executor | None = None) -> Measurements:
    """Measure poses on a twin built as ``plant`` whose controller knows ``robot``, as a laser tracker would.

    Parameters
    ----------
    robot, plant : Robot
        The nominal robot file (the controller's) and the machine as built (the twin's plant).
    poses : ndarray (n, 6)
        Commanded poses, m and rad (``campaign_poses``).
    sigma_position, sigma_angle : float
        m and rad: the tracker's noise per coordinate, added to the true pose (seeded).
    seed : int
    settle : float
        s of rest before each reading.
    level : str, optional
        The twin's compensation level while measuring (the counts are read, so any level will do);
        default the robot file's.
    temperature : float, callable or path, optional
        The plant's temperature (see ``SimController``); its channel's reading goes with each row.
    executor : Executor, optional

    Raises
    ------
    HexabandError
        If a run faulted.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=np.float64))
    readings = run_map(executor, partial(_reading, robot, plant, float(settle), level, temperature), list(poses))
    counts = np.stack([r[0] for r in readings])
    true = np.stack([r[1] for r in readings])
    rng = np.random.default_rng(seed)
    noisy = true + rng.normal(size=true.shape) * np.array([sigma_position] * 3 + [sigma_angle] * 3)
    return Measurements(counts, noisy, float(sigma_position), float(sigma_angle),
                        temperatures=np.array([r[2] for r in readings]))
