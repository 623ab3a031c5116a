"""Vectorised inverse dynamics of the platform and the drives along a sampled pose trajectory.

The bands hold and accelerate a rigid platform (mass m, centre of mass c and inertia I_c in platform
axes). With u_i the unit band directions (departure point → ball joint, base frame) and the arms
r_i = joint_i − t, the band tensions f solve, at each sample,

    Σ f_i·[u_i; r_i × u_i] = [m(g − a_c); R·c × m(g − a_c) − I·α − ω × I·ω],

a_c = a + α × R·c + ω × (ω × R·c) the centre of mass's acceleration, I = R·I_c·Rᵀ. Unlike the twin's
feed-forward, the centripetal and gyroscopic terms are kept. The tensions split into a static part
(gravity) and a dynamic part that grows with the square of a time scaling, which lets the planner
find the slowest-down factor that keeps every band in range without re-planning.

The drive torque per motor (N·m at the motor shaft), θ the drum angle wound and N the belt ratio:
τ = (J_d·θ̈ + b_d·θ̇ + c_d·sign θ̇ + f·r) / N, θ̇ = −ṁ/r_nom, with J_d, b_d, c_d the drum-side inertia
(drum plus reflected rotor), viscous and Coulomb friction of ``hexaband.sim.params.drive_parameters``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..robot import Robot
from ..robot.rotation import matrix_from_angles, rate_map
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
    R = matrix_from_angles(poses[:, 3:])
    rc = np.einsum("nij,j->ni", R, robot.centre_of_mass)
    omega, alpha = angular_motion(poses, rates, accelerations)
    a_c = accelerations[:, :3] + np.cross(alpha, rc) + np.cross(omega, np.cross(omega, rc))
    inertia = R @ robot.inertia @ np.swapaxes(R, -1, -2)
    spin = np.einsum("nij,nj->ni", inertia, alpha) + np.cross(omega, np.einsum("nij,nj->ni", inertia, omega))
    m = robot.mass
    weight = np.broadcast_to(m * robot.gravity, rc.shape)
    rhs = np.stack([np.concatenate([weight, np.cross(rc, weight)], axis=-1),
                    np.concatenate([-m * a_c, -np.cross(rc, m * a_c) - spin], axis=-1)], axis=-1)   # (n, 6, 2)
    u, joints = bands.direction, bands.joint
    arms = joints - poses[:, None, :3]
    A_t = np.swapaxes(np.concatenate([u, np.cross(arms, u)], axis=-1), -1, -2)                      # (n, 6, 6)
    finite = np.all(np.isfinite(A_t), axis=(-2, -1))
    safe = np.where(finite[:, None, None], A_t, np.eye(6))
    singular = np.abs(np.linalg.det(safe)) < 1e-12
    safe[singular] = np.eye(6)
    f = np.linalg.solve(safe, rhs)
    f[~finite | singular] = np.nan
    return f[..., 0], f[..., 1]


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
    from ..sim.params import drive_parameters

    d = drive_parameters(robot)
    return Drive(d.inertia_drum, d.viscous_drum, d.coulomb_drum, d.belt, robot.nominal_radius)
