"""Drive numbers derived from the robot file: reflected inertias, friction, servo gains, band stiffness.

The twin builds its drives from them and the planner checks motor torques with the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .model import Robot
from .rotation import matrix_from_angles

__all__ = ["DriveParameters", "drive_parameters", "motor_space_mass", "VELOCITY_BANDWIDTH_HZ"]

# Default velocity-loop bandwidth for derived gains: well below the band–platform modes (≈ 100–150 Hz
# on the packaged robot) so the loops damp rather than excite them.
VELOCITY_BANDWIDTH_HZ = 40.0


@dataclass(frozen=True)
class DriveParameters:
    """Per-motor drive and servo numbers (6,), SI; motor-length coordinates in m.

    Attributes
    ----------
    inertia_drum : kg·m², drum plus belt-reflected rotor inertia at the drum shaft.
    viscous_drum : N·m·s/rad at the drum shaft.
    coulomb_drum : N·m at the drum shaft.
    belt : motor turns per drum turn.
    torque_limit : N·m at the motor.
    band_stiffness_ea : N, E·A of each band (stiffness = EA / free length).
    band_damping : N·s/m.
    position_gain : 1/s.  velocity_gain : N·m per m/s.  velocity_integrator : rad/s.
    acceleration_feedforward : N·m per m/s².
    """

    inertia_drum: NDArray[np.float64]
    viscous_drum: NDArray[np.float64]
    coulomb_drum: NDArray[np.float64]
    belt: NDArray[np.float64]
    torque_limit: NDArray[np.float64]
    band_stiffness_ea: NDArray[np.float64]
    band_damping: NDArray[np.float64]
    position_gain: NDArray[np.float64]
    velocity_gain: NDArray[np.float64]
    velocity_integrator: NDArray[np.float64]
    acceleration_feedforward: NDArray[np.float64]


def motor_space_mass(robot: Robot, pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """The platform's mass matrix seen in motor-length coordinates, J⁻ᵀ·M·J⁻¹ (kg), at a pose.

    M is the platform's 6×6 spatial inertia about its centre of mass (m·I, R·I_c·Rᵀ) and J the full
    transmission Jacobian; a band robot's bands share the platform unevenly, so a motor carries
    far more than a sixth of the mass in some directions (the diagonal is what one axis sees).
    """
    R = matrix_from_angles(pose[3:])
    # Twist of the centre of mass from the platform origin's twist: v_c = v + ω × (R·c).
    arm = R @ robot.centre_of_mass
    S = np.eye(6)
    S[:3, 3:] = -np.array([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
    M = np.zeros((6, 6))
    M[:3, :3] = robot.mass * np.eye(3)
    M[3:, 3:] = R @ robot.inertia @ R.T
    M_origin = S.T @ M @ S
    J_inv = np.linalg.inv(robot.transmission("full").jacobian(pose))
    return J_inv.T @ M_origin @ J_inv


def drive_parameters(robot: Robot) -> DriveParameters:
    """Reflect the drive train to the drum shaft and fill in servo gains the robot file leaves out.

    Derived gains: the load seen by one motor-length coordinate is the reflected drum inertia
    J/r_nom² plus its diagonal entry of the platform's mass in motor space at home (see
    ``motor_space_mass``); K_a = (J/r² + m/6)·r/N turns acceleration into motor
    torque, K_v = ω_v·K_a sets the velocity-loop crossover ω_v = 2π·40 Hz, K_p = ω_v/4 and the PI
    corner at ω_v/5 give a well-damped cascade. With ``model_feedforward`` the platform's part of
    K_a is left to the inverse-dynamics torque feed-forward and K_a covers the drum alone.
    """
    bands = robot.config.bands
    b = np.array([x.belt_ratio for x in bands])
    J = np.array([x.drum_inertia + x.belt_ratio**2 * x.rotor_inertia for x in bands])
    r = robot.nominal_radius
    load = J / r**2 + motor_space_mass(robot, robot.home_pose).diagonal()
    # With model feed-forward the platform's share comes from inverse dynamics; K_a keeps the drum's.
    ka_rule = (J / r**2 if robot.config.controller.model_feedforward else load) * r / b
    w_v = 2.0 * np.pi * VELOCITY_BANDWIDTH_HZ

    def pick(name: str, rule: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([getattr(x, name) if getattr(x, name) is not None else rule[i] for i, x in enumerate(bands)])

    integrator_hz = np.array([x.velocity_integrator if x.velocity_integrator is not None else w_v / 5 / (2 * np.pi)
                              for x in bands])
    return DriveParameters(
        inertia_drum=J,
        viscous_drum=np.array([x.viscous_friction * x.belt_ratio**2 for x in bands]),
        coulomb_drum=np.array([x.coulomb_friction * x.belt_ratio for x in bands]),
        belt=b,
        torque_limit=np.array([x.torque_limit for x in bands]),
        band_stiffness_ea=robot.youngs_modulus * robot.width * robot.thickness,
        band_damping=np.array([x.band_damping for x in bands]),
        position_gain=pick("position_gain", np.full(6, w_v / 4.0)),
        velocity_gain=pick("velocity_gain", w_v * load * r / b),
        velocity_integrator=2.0 * np.pi * integrator_hz,
        acceleration_feedforward=pick("acceleration_feedforward", ka_rule),
    )
