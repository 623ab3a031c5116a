"""Vectorised inverse dynamics of the platform and the drives along a sampled pose trajectory.

Band tensions come from the one solver, ``hexaband.robot.statics`` (its notes give the Newton–Euler
equations and the singular-pose rule); here the Euler-angle rates and accelerations of a sampled
trajectory become the twist ω, α it takes, and the tensions split into a static part (gravity) and a
dynamic part that grows with the square of a time scaling, which lets the planner find the
slowest-down factor that keeps every band in range without re-planning. The centripetal and
gyroscopic terms are kept.

The drive torque per motor (N·m at the motor shaft), θ the drum angle wound and N the belt ratio:
τ = (J_d·θ̈ + b_d·θ̇ + c_d·sign θ̇ + f·r) / N, θ̇ = −ṁ/r_nom, with J_d, b_d, c_d the drum-side inertia
(drum plus reflected rotor), viscous and Coulomb friction of ``hexaband.robot.drive.drive_parameters``.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..robot import Robot, kernels, statics
from ..robot.drive import drive_parameters
from ..robot.jit import ROUNDING_FASTMATH, njit
from ..robot.reachability import (CheckResult, check_arrays, check_pose_into, check_result, check_scratch, check_spec,
                                  twist_jacobians)
from ..robot.transmission import BandState
from ..robot.transmission.kernel import along_step

__all__ = ["angular_motion", "band_tensions", "tensions_along", "band_space_along", "motion_into", "Drive", "drive_of"]


def angular_motion(poses: NDArray[np.float64], rates: NDArray[np.float64],
                   accelerations: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Angular velocity ω (rad/s) and acceleration α (rad/s²), base frame, (n, 3) each, from Euler
    angles, rates and accelerations: ω = E·ė, α = E·ë + Ė·ė (R = Rz(a)·Ry(b)·Rx(c))."""
    poses, rates, accelerations = (np.ascontiguousarray(x, dtype=np.float64) for x in (poses, rates, accelerations))
    motion = np.empty((len(poses), statics.MOTION_SIZE))
    _motions_kernel(poses, rates, accelerations, motion)
    return (motion[:, statics.MOTION_OMEGA:statics.MOTION_OMEGA + 3],
            motion[:, statics.MOTION_ALPHA:statics.MOTION_ALPHA + 3])


@njit(cache=True, inline="always")
def motion_into(pose, rate, acceleration, motion):
    """The statics' motion vector [a, α, ω] (``statics.MOTION_*``) of one sample: Euler angles, rates
    and accelerations (rad, rad/s, rad/s²) → α = E·ë + Ė·ė and ω = E·ė, base frame; a as given.

    E's columns are z, Rz(a)·y and Rz(a)·Ry(b)·x (``rotation.rate_map``); Ė·ė = ė_b·dcol1/dt + ė_c·dcol2/dt.
    """
    sa, ca, sb, cb = math.sin(pose[3]), math.cos(pose[3]), math.sin(pose[4]), math.cos(pose[4])
    da, db, dc = rate[3], rate[4], rate[5]
    e01, e11, e02, e12, e22 = -sa, ca, ca * cb, sa * cb, -sb
    c1x, c1y = -ca * da, -sa * da                                   # d(col 1)/dt; its z is 0
    c2x = -sa * cb * da - ca * sb * db                              # d(col 2)/dt
    c2y = ca * cb * da - sa * sb * db
    c2z = -cb * db
    dda, ddb, ddc = acceleration[3], acceleration[4], acceleration[5]
    for r in range(3):
        motion[statics.MOTION_ACCELERATION + r] = acceleration[r]
    motion[statics.MOTION_ALPHA] = e01 * ddb + e02 * ddc + c1x * db + c2x * dc
    motion[statics.MOTION_ALPHA + 1] = e11 * ddb + e12 * ddc + c1y * db + c2y * dc
    motion[statics.MOTION_ALPHA + 2] = dda + e22 * ddc + c2z * dc
    motion[statics.MOTION_OMEGA] = e01 * db + e02 * dc
    motion[statics.MOTION_OMEGA + 1] = e11 * db + e12 * dc
    motion[statics.MOTION_OMEGA + 2] = da + e22 * dc


@njit(cache=True)
def _motions_kernel(poses, rates, accelerations, motion):
    """``motion_into`` for each row of (n, 6) poses, rates and accelerations, into motion (n, 9)."""
    for k in range(poses.shape[0]):
        motion_into(poses[k], rates[k], accelerations[k], motion[k])


@njit(cache=True, fastmath=ROUNDING_FASTMATH)
def _tensions_along_kernel(poses, rates, accelerations, directions, joints, platform, static, dynamic):
    """Static and dynamic band tensions (n, 6) of each sample, one pass: the sample's motion
    (``motion_into``), then one factorisation of the statics for the weight at rest and the motion
    alone (``statics.static_and_dynamic_into``). directions and joints (n, 6, 3) may be strided views
    (of the band details): each sample's are copied into contiguous scratch first, as the statics
    solved on strided views round differently (1e-15 relative) from the same on contiguous ones."""
    motion = np.empty(statics.MOTION_SIZE)
    work = np.empty((6, 8))
    u, p = np.empty((6, 3)), np.empty((6, 3))
    for k in range(poses.shape[0]):
        for i in range(6):
            for r in range(3):
                u[i, r] = directions[k, i, r]
                p[i, r] = joints[k, i, r]
        motion_into(poses[k], rates[k], accelerations[k], motion)
        statics.static_and_dynamic_into(poses[k], u, p, platform, motion, work, static[k], dynamic[k])


def tensions_along(robot: Robot, poses: NDArray[np.float64], rates: NDArray[np.float64],
                   accelerations: NDArray[np.float64], directions: NDArray[np.float64],
                   joints: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``band_tensions`` from the band directions and joints (n, 6, 3) of the samples (base frame, m)."""
    n = len(poses)
    static, dynamic = np.empty((n, 6)), np.empty((n, 6))
    _tensions_along_kernel(*(np.ascontiguousarray(x, dtype=np.float64) for x in (poses, rates, accelerations)),
                           *(np.asarray(x, dtype=np.float64) for x in (directions, joints)),
                           robot.kernel_geometry()[-1], static, dynamic)
    return static, dynamic


# The band-space check of a trajectory reads, per sample, the motor lengths, the wound radii and the
# tensions, and for a stream also the workspace check of the pose (a PTP's straight line is checked
# otherwise): solved here in one pass, each sample's band details kept only until the next two
# have warm-started from them (three rows of them instead of n, 192 bytes per band and sample that
# never reach the heap).
@njit(cache=True, error_model="numpy", _nrt=False, fastmath=ROUNDING_FASTMATH)
def _band_space_kernel(poses, rates, accelerations, g, platform, values, radius, static, dynamic, aux, J, R, guesses,
                       motion, work, u, p, reachability, spec, out, scratch):
    """Per sample of (n, 6) poses, rates and accelerations: the full level's motor lengths (values),
    the radii each band leaves its drum at (radius), the static and dynamic tensions (each (n, 6));
    the same solves as ``transmission_kernel_along`` then ``_tensions_along_kernel``, bit for bit.
    With ``reachability`` also ``check_pose_into`` of each sample with the static tensions solved
    here, into ``out`` (``CheckArrays``; ``spec``: ``CheckSpec``, ``scratch``: ``CheckScratch``).
    aux (3, 6, AUX_SIZE), J (6, 6), R (3, 3), guesses (6,), motion (MOTION_SIZE,), work (6, 8), u and
    p (6, 3): scratch."""
    warm = False
    for k in range(poses.shape[0]):
        row = aux[k % 3]
        along_step(poses[k], g, R, guesses, k, aux[(k + 2) % 3], aux[(k + 1) % 3], values[k], J, row)
        for i in range(6):
            radius[k, i] = row[i, kernels.AUX_RADIUS]
            for r in range(3):
                u[i, r] = row[i, kernels.AUX_DIRECTION + r]
                p[i, r] = row[i, kernels.AUX_JOINT + r]
        motion_into(poses[k], rates[k], accelerations[k], motion)
        statics.static_and_dynamic_into(poses[k], u, p, platform, motion, work, static[k], dynamic[k])
        if reachability:
            for i in range(6):
                out.forces[k, i] = static[k, i]
            warm = check_pose_into(k, poses[k], row, spec, out, scratch, True, True, warm)


def band_space_along(robot: Robot, poses: NDArray[np.float64], rates: NDArray[np.float64],
                     accelerations: NDArray[np.float64], reachability: bool = False
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                CheckResult | None]:
    """Motor lengths (m), wound radii (m), static and dynamic tensions (N), each (n, 6), of the full
    band model along a sampled trajectory: poses (n, 6) m and rad in order, their rates and
    accelerations (m/s, rad/s; m/s², rad/s²). Equal to ``transmission("full").evaluate(poses,
    along=True)`` followed by ``tensions_along``, in one pass; with ``reachability`` also
    ``robot.check(poses, along=True)`` of the samples (else None), from the same solves."""
    poses, rates, accelerations = (np.ascontiguousarray(x, dtype=np.float64) for x in (poses, rates, accelerations))
    n = len(poses)
    values, radius, static, dynamic = (np.empty((n, 6)) for _ in range(4))
    g = robot.kernel_geometry()
    out = check_arrays(n if reachability else 0)
    _band_space_kernel(poses, rates, accelerations, g, g[-1], values, radius, static, dynamic,
                       np.empty((3, 6, kernels.AUX_SIZE)), np.empty((6, 6)), np.empty((3, 3)), np.empty(6),
                       np.empty(statics.MOTION_SIZE), np.empty((6, 8)), np.empty((6, 3)), np.empty((6, 3)),
                       reachability, check_spec(robot), out, check_scratch())
    if not reachability:
        return values, radius, static, dynamic, None

    def jacobians(rows: NDArray[np.int64]) -> NDArray[np.float64]:
        """Twist Jacobians of the rare samples the reference decides, from a cold solve of their band model."""
        return twist_jacobians(poses[rows], robot.transmission("full").evaluate(poses[rows], jacobian=False)[2])

    return values, radius, static, dynamic, check_result(robot, (n,), out, jacobians)


def band_tensions(robot: Robot, poses: NDArray[np.float64], rates: NDArray[np.float64],
                  accelerations: NDArray[np.float64],
                  bands: BandState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Static and dynamic band tensions (N), each (n, 6), along a sampled trajectory.

    Parameters
    ----------
    robot : Robot
    poses, rates, accelerations : ndarray (n, 6)
        Pose [x, y, z, a, b, c] (m, rad) and its first and second time derivatives (m/s, rad/s; m/s², rad/s²).
    bands : BandState
        ``robot.transmission("full").bands(poses)`` (directions and joints).

    Returns
    -------
    static : ndarray (n, 6)
        Tensions that hold the platform still at each pose (gravity alone).
    dynamic : ndarray (n, 6)
        Tensions added by the motion (ω, α from ``angular_motion``, centripetal and gyroscopic terms
        kept); the total is ``static + dynamic``. Run the same path s times faster and the dynamic
        part becomes s²·dynamic. NaN where the bands cannot balance the load.
    """
    return tensions_along(robot, poses, rates, accelerations, bands.direction, bands.joint)


@dataclass(frozen=True)
class Drive:
    """Drum-side drive numbers per band (6,): inertia (kg·m²), viscous (N·m·s/rad) and Coulomb (N·m)
    friction at the drum shaft, belt ratio, nominal radius (m)."""

    inertia: NDArray[np.float64]
    viscous: NDArray[np.float64]
    coulomb: NDArray[np.float64]
    belt: NDArray[np.float64]
    nominal_radius: NDArray[np.float64]

    def torques(self, band_speed: NDArray[np.float64], band_acceleration: NDArray[np.float64],
                tension: NDArray[np.float64], radius: NDArray[np.float64]) -> NDArray[np.float64]:
        """Motor torque (N·m, signed, (n, 6)) for motor-length rates ṁ (m/s), m̈ (m/s²), tensions (N) and
        the wound radius r (m)."""
        theta_dot = -band_speed / self.nominal_radius
        theta_ddot = -band_acceleration / self.nominal_radius
        drum = (self.inertia * theta_ddot + self.viscous * theta_dot + self.coulomb * np.sign(theta_dot)
                + tension * radius)
        return drum / self.belt


# A robot's drive numbers never change (a Robot is built once from its file): derived once per robot.
_DRIVES: "weakref.WeakKeyDictionary[Robot, Drive]" = weakref.WeakKeyDictionary()


def drive_of(robot: Robot) -> Drive:
    """The drive numbers the twin uses (``drive_parameters``), for the torque check."""
    drive = _DRIVES.get(robot)
    if drive is None:
        d = drive_parameters(robot)
        drive = _DRIVES[robot] = Drive(d.inertia_drum, d.viscous_drum, d.coulomb_drum, d.belt, robot.nominal_radius)
    return drive
