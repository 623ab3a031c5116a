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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..robot import Robot, statics
from ..robot.drive import drive_parameters
from ..robot.rotation import rate_map
from ..robot.transmission import BandState

__all__ = ["angular_motion", "band_tensions", "Drive", "drive_of"]


def angular_motion(poses: NDArray[np.float64], rates: NDArray[np.float64],
                   accelerations: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Angular velocity ω (rad/s) and acceleration α (rad/s²), base frame, (n, 3) each, from Euler
    angles, rates and accelerations: ω = E·ė, α = E·ë + Ė·ė (R = Rz(a)·Ry(b)·Rx(c))."""
    a, b = poses[:, 3], poses[:, 4]
    da, db, dc = rates[:, 3], rates[:, 4], rates[:, 5]
    E = rate_map(poses[:, 3:])
    omega = np.einsum("nij,nj->ni", E, rates[:, 3:])
    col1_dot = np.stack([-np.cos(a) * da, -np.sin(a) * da, np.zeros_like(a)], axis=-1)
    col2_dot = np.stack([-np.sin(a) * np.cos(b) * da - np.cos(a) * np.sin(b) * db,
                         np.cos(a) * np.cos(b) * da - np.sin(a) * np.sin(b) * db,
                         -np.cos(b) * db], axis=-1)
    alpha = np.einsum("nij,nj->ni", E, accelerations[:, 3:]) + col1_dot * db[:, None] + col2_dot * dc[:, None]
    return omega, alpha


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
        Tensions added by the motion; the total is ``static + dynamic``. Run the same path s times
        faster and the dynamic part becomes s²·dynamic. NaN where the bands cannot balance the load.
    """
    omega, alpha = angular_motion(poses, rates, accelerations)
    twist_acc = np.concatenate([accelerations[:, :3], alpha], axis=-1)
    twist = np.concatenate([rates[:, :3], omega], axis=-1)
    static = statics.band_tensions(robot, poses, bands.direction, bands.joint)
    dynamic = statics.band_tensions(robot, poses, bands.direction, bands.joint, twist_acc, twist, gravity_scale=0.0)
    return static, dynamic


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


def drive_of(robot: Robot) -> Drive:
    """The drive numbers the twin uses (``drive_parameters``), for the torque check."""
    d = drive_parameters(robot)
    return Drive(d.inertia_drum, d.viscous_drum, d.coulomb_drum, d.belt, robot.nominal_radius)
