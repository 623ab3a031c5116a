"""The safety envelope of a robot: the per-axis limits its controller holds (``acspl.envelope.Envelope``).

Worked out from the robot file and the planner's band limits (``BandLimits.from_robot``) over seeded
reachable workspace poses; the generated ACSPL+ program writes it into the controller
(``generate_connect_program(robot, level, envelope)``) and the twin enforces those variables.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ..acspl.envelope import BOX_MARGIN, ENVELOPE_SAMPLES, LIMIT_MARGIN, Envelope
from ..acspl.generator import generate_envelope_program, generate_supervisor_program
from ..control import codes as B
from ..errors import ControllerRefused
from ..robot import Robot
from ..robot.rotation import rate_map
from ..robot.sampling import sample_poses
from ..robot.statics import tensions_at
from .limits import BandLimits, PoseLimits

__all__ = ["safety_envelope", "install_envelope", "ENVELOPE_BUFFERS"]

ENVELOPE_BUFFERS = (8, 9)      # buffers of the envelope program and of the supervisor

_USER = np.array([1e3, 1e3, 1e3, 180 / math.pi, 180 / math.pi, 180 / math.pi])   # m, rad → mm, deg


def safety_envelope(robot: Robot, samples: int = ENVELOPE_SAMPLES, seed: int = 0) -> Envelope:
    """The limits the generated program writes into the controller for ``robot``.

    Pose axes: XVEL and XACC keep the planner's default ratio between translation and rotation
    (``PoseLimits``) and are the largest such values whose band speeds ``|J_e|·XVEL`` and band
    accelerations ``|J_e|·XACC`` (all six axes at once) stay within the band speed (motor speed
    included) and band acceleration at every sampled pose. Motors: software limits from the motor
    lengths of the sampled poses widened by ``LIMIT_MARGIN`` of the file's ``free_length`` range
    (and inside it), CERRV from the file.

    Parameters
    ----------
    robot : Robot
    samples : int
        Reachable workspace poses drawn (seeded); the home pose is added.
    seed : int
        The same robot, samples and seed give the same envelope (kept per robot object).

    Returns
    -------
    Envelope
        User units: mm and deg.
    """
    return _envelope(robot, int(samples), int(seed))


@lru_cache(maxsize=16)
def _envelope(robot: Robot, samples: int, seed: int) -> Envelope:
    poses = np.vstack([robot.home_pose, sample_poses(robot, samples, seed=seed)])
    band = BandLimits.from_robot(robot)
    speed = np.minimum(band.band_speed, band.motor_speed * robot.nominal_radius / robot.belt_ratio)
    w_vel, w_acc, _ = PoseLimits().arrays()
    J = np.abs(robot.jacobian_euler(poses))                       # (n, band, pose axis)
    s_vel = float(np.min(speed / np.einsum("nij,j->ni", J, w_vel)))
    s_acc = float(np.min(band.band_acceleration / np.einsum("nij,j->ni", J, w_acc)))
    pose_xvel, pose_xacc = s_vel * w_vel * _USER, s_acc * w_acc * _USER
    share = _home_force_share(robot, band, s_acc * w_acc)
    pose = list(B.POSE_AXES)
    xvel, xacc = np.full(8, pose_xvel[:3].max()), np.full(8, pose_xacc[:3].max())
    xvel[pose], xacc[pose] = pose_xvel, pose_xacc
    lengths = robot.transmission("full").motor_lengths(poses)      # (n, 6), m
    lo_file, hi_file = robot.free_length_limits[:, 0], robot.free_length_limits[:, 1]
    margin = LIMIT_MARGIN * (hi_file - lo_file)
    axes = [int(a) for a in robot.axes]
    sllimit, srlimit, cerrv, box_low, box_high = (np.full(8, np.nan) for _ in range(5))
    sllimit[axes] = np.maximum(lo_file, lengths.min(axis=0) - margin) * 1e3
    srlimit[axes] = np.minimum(hi_file, lengths.max(axis=0) + margin) * 1e3
    cerrv[axes] = [b.critical_position_error * 1e3 for b in robot.config.bands]
    box_low[pose] = (poses.min(axis=0) - BOX_MARGIN) * _USER
    box_high[pose] = (poses.max(axis=0) + BOX_MARGIN) * _USER
    return Envelope(xvel=xvel, xacc=xacc, sllimit=sllimit, srlimit=srlimit, cerrv=cerrv, box_low=box_low,
                    box_high=box_high, band_speed=speed * 1e3, home_force_share=share)


def install_envelope(ctl, robot: Robot, buffers: tuple[int, int] = ENVELOPE_BUFFERS) -> Envelope:
    """Load and start, on any back end with programs, the envelope program (it writes the limits and
    stops) and the supervisor (started at its AUTOEXEC label); returns the envelope written.

    Raises
    ------
    ControllerRefused
        If the envelope program stopped with an error (its code and message); the supervisor is
        then not started.

    Parameters
    ----------
    ctl : Controller
        The twin or a controller over the link (``load_program``, ``start``, ``wait_program``).
    robot : Robot
    buffers : (int, int)
        Buffer of the envelope program, buffer of the supervisor.
    """
    envelope = safety_envelope(robot)
    first, second = buffers
    ctl.load_program(first, generate_envelope_program(robot, envelope))
    ctl.start(first)
    ctl.wait_program(first)
    error = ctl.program_status(first)["error"]
    if error is not None:
        raise ControllerRefused(int(ctl.program_status(first)["error_code"] or 3100),
                                f"the envelope program in buffer {first} stopped: {error}")
    ctl.load_program(second, generate_supervisor_program(robot, envelope))
    ctl.start(second, "AUTOEXEC")
    return envelope


def _home_force_share(robot: Robot, band: BandLimits, acc: NDArray[np.float64]) -> float:
    """At the home pose, the share of the pose accelerations ``acc`` (SI, all axes at once, worst
    signs) that the smallest band-tension headroom inside the planner's force range allows."""
    home = robot.home_pose[None]
    per_axis = np.zeros((6, 6))
    for j in range(6):
        twist = np.zeros((1, 6))
        if j < 3:
            twist[0, j] = 1.0
        else:
            twist[0, 3:] = rate_map(home[:, 3:])[0][:, j - 3]
        per_axis[:, j] = tensions_at(robot, home, accelerations=twist, gravity_scale=0.0)[0]
    static = tensions_at(robot, home)[0]
    headroom = np.minimum(static - band.force_min, band.force_max - static)
    return float(np.min(headroom / (np.abs(per_axis) @ acc)))
