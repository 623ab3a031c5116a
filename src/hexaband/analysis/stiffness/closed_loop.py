"""The twin linearised at a pose: platform, drums, bands and servo loops as one state-space model.

Where ``stiffness`` lumps the drive into a spring, this keeps every term of the twin's plant and
servo that is linear (see ``hexaband.sim.plant`` and ``hexaband.sim.engine``), so its eigenvalues
are the closed-loop poles a modal test on the twin identifies:

* platform: rigid body about its origin, M·ẍ = −Jᵀ·δf − K_g·x (twist coordinates x = [δt; δφ]);
* band i: δf_i = k_b,i·(J_i·x − y_i) + c_b,i·(J_i·ẋ − ẏ_i) (band damping of the robot file);
* drum i, in band length y_i = −s_i·δθ_i: m_d,i·ÿ_i = (N_i/s_i)·τ_i + (r_i/s_i)·δf_i − (c_v,i/s_i²)·ẏ_i;
* servo i: τ = K_V·(e_v + ι), e_v = K_P·(m_ref − m) − v̂, ι̇ = K_I·e_v, m = (r_nom/s)·y, and the
  tracking observer of the encoder, ê̇ = v̂ + 2ω_o·(m − ê), v̂̇ = ω_o²·(m − ê).

``drive="brake"`` locks the drums (the twin with its motors disabled): only the platform and the
bands remain. Left out, because they are not linear: the drums' Coulomb friction with sticking,
band slack, encoder quantisation and the torque limit; and the 20 kHz time step (below 0.1 % in
frequency at these modes).

States [x (6), ẋ (6)] for the brake model and [x, ẋ, y, ẏ, ι, ê, v̂] (42) with the servo. Inputs:
motor-reference perturbations δm_ref (6, m). Outputs: the accelerometer's specific force
(platform axes, m/s²) for a small motion about the pose.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...robot.rotation import matrix_from_angles
from .matrices import (Drive, require_drive, band_stiffness, drum_masses, geometric_stiffness, linearise_bands,
                        platform_mass_matrix, skew)

if TYPE_CHECKING:
    from ...robot import Robot
    from ...robot.drive import DriveParameters

__all__ = ["LinearModel", "DampedModes", "linear_model", "damped_modes"]


@dataclass(frozen=True)
class LinearModel:
    """ẋ = A·x + B·u, y = C·x + D·u about a pose.

    Attributes
    ----------
    A, B, C, D : state-space matrices; u = motor-reference perturbations (6,) m; y = accelerometer
        specific force (3,) m/s², platform axes.
    tick_map : (n, n) the twin's own update over one servo tick (semi-implicit Euler of the plant,
        the servo law evaluated before the step on the observer's updated estimate), the discrete
        counterpart of A; its eigenvalues μ give λ = ln(μ)/tick.
    tick : s, the servo period.
    B1, B2 : how the servo's velocity and acceleration feed-forward of the reference enter:
        ẋ = A·x + B·u + B1·u̇ + B2·ü (they add zeros to a response, not poles).
    drive : "servo" or "brake".
    pose : (6,) m, rad.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    B1: NDArray[np.float64]
    B2: NDArray[np.float64]
    tick_map: NDArray[np.float64]
    tick: float
    drive: str
    pose: NDArray[np.float64]


@dataclass(frozen=True)
class DampedModes:
    """Complex modes of a linear model, ascending in natural frequency.

    Attributes
    ----------
    natural_hz : |λ|/2π, Hz.   damping_ratio : −Re λ/|λ|.   damped_hz : Im λ/2π, Hz.
    platform_shapes : (6, n) complex platform part [δt; δφ] of each mode, scaled to unit largest entry.
    """

    natural_hz: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    damped_hz: NDArray[np.float64]
    platform_shapes: NDArray[np.complex128]

    def lightly_damped(self, max_damping: float) -> "DampedModes":
        """The modes with damping ratio at most ``max_damping`` (those a modal test can resolve)."""
        keep = self.damping_ratio <= max_damping
        return DampedModes(self.natural_hz[keep], self.damping_ratio[keep], self.damped_hz[keep],
                           self.platform_shapes[:, keep])


def linear_model(robot: "Robot", pose: ArrayLike, drive: Drive = "servo",
                 params: "DriveParameters | None" = None) -> LinearModel:
    """Linearise the twin about a static pose (6,) (m, rad); see the module notes for the equations."""
    from ...robot.drive import drive_parameters

    require_drive(drive)
    params = drive_parameters(robot) if params is None else params
    bands = linearise_bands(robot, pose)
    if bands.jacobian.ndim != 2:
        from ...errors import InputError

        raise InputError(f"pose: shape {np.shape(pose)}; give one pose (6,)")
    J = bands.jacobian
    Minv = np.linalg.inv(platform_mass_matrix(robot, bands.poses))
    kb = band_stiffness(robot, bands.free_length)
    cb = params.band_damping
    n = 12 if drive == "brake" else 42
    Z = np.eye(n)
    X, XD, Y, YD, INT, _, VF = STATES
    # Plant rows: platform acceleration, and the drums' acceleration without the motor torque.
    acc_x = np.zeros((6, n))
    acc_x[:, X] = -Minv @ (J.T @ (kb[:, None] * J) + geometric_stiffness(robot, bands))
    acc_x[:, XD] = -Minv @ (J.T @ (cb[:, None] * J))
    B, B1, B2 = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    servo = None
    if drive == "servo":
        s = bands.slope
        md = drum_masses(params, s)
        arm = bands.radius / s                      # band tension → force on the drum coordinate
        acc_x[:, Y] = Minv @ (J.T * kb)
        acc_x[:, YD] = Minv @ (J.T * cb)
        acc_y = np.zeros((6, n))
        acc_y[:, X] = (arm * kb / md)[:, None] * J
        acc_y[:, XD] = (arm * cb / md)[:, None] * J
        acc_y[:, Y] = np.diag(-arm * kb / md)
        acc_y[:, YD] = np.diag((-arm * cb - params.viscous_drum / s ** 2) / md)
        servo = _Servo(acc_y, params.belt / s / md, robot.nominal_radius / s, params.position_gain,
                       params.velocity_gain, params.velocity_integrator,
                       2.0 * np.pi * robot.config.controller.velocity_filter)
        torque_gain = servo.torque_to_drum * params.velocity_gain
        B[YD] = np.diag(torque_gain * params.position_gain)
        B[INT] = np.diag(params.velocity_integrator * params.position_gain)
        B1[YD] = np.diag(torque_gain)                # velocity feed-forward inside e_v
        B1[INT] = np.diag(params.velocity_integrator)
        B2[YD] = np.diag(servo.torque_to_drum * params.acceleration_feedforward)
        B2[VF] = np.eye(6)                           # the observer's acceleration input
    A = np.vstack([Z[XD], acc_x] + ([] if servo is None else servo.continuous(Z)))
    # Accelerometer: s = Rᵀ·(a_point − g); linearised, a_point = ẍ_t + α × (R·p_a) and the tilt
    # of gravity into the platform axes, −Rᵀ·[g]×·δφ.
    R = matrix_from_angles(bands.poses[3:])
    pa = R @ np.array(robot.config.controller.accelerometer, dtype=np.float64)
    point = np.hstack([np.eye(3), -skew(pa)])       # (3, 6): platform acceleration → point acceleration
    C = R.T @ point @ acc_x
    C[:, X.start + 3:X.stop] += -R.T @ skew(robot.gravity)
    D = np.zeros((3, 6))
    tick = 1.0 / robot.config.controller.servo_rate
    return LinearModel(A, B, C, D, B1, B2, _tick_map(Z, acc_x, servo, tick), tick, drive, bands.poses)


STATES = tuple(slice(6 * k, 6 * k + 6) for k in range(7))   # x, ẋ, y, ẏ, ι, ê, v̂


@dataclass(frozen=True)
class _Servo:
    """The drums' plant rows and the servo cascade of each motor (arrays (6,), SI)."""

    acc_y: NDArray[np.float64]          # (6, n) drum acceleration rows without the motor torque
    torque_to_drum: NDArray[np.float64]  # N/s / m_d: drum acceleration per motor torque
    rho: NDArray[np.float64]            # motor length per band paid out, r_nom / s
    kp: NDArray[np.float64]
    kv: NDArray[np.float64]
    ki: NDArray[np.float64]
    w_o: float                          # observer bandwidth, rad/s

    def law(self, Z: NDArray[np.float64], v_hat: NDArray[np.float64], integ: NDArray[np.float64]):
        """Rows of (e_v, torque) given rows for v̂ and ι: e_v = −K_P·m − v̂, τ = K_V·(e_v + ι)."""
        Y = STATES[2]
        e_v = -self.kp[:, None] * self.rho[:, None] * Z[Y] - v_hat
        return e_v, self.kv[:, None] * (e_v + integ)

    def continuous(self, Z: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """Rows of A for y, ẏ, ι, ê, v̂."""
        _, _, Y, YD, INT, EST, VF = STATES
        e_v, torque = self.law(Z, Z[VF], Z[INT])
        err = self.rho[:, None] * Z[Y] - Z[EST]
        return [Z[YD], self.acc_y + self.torque_to_drum[:, None] * torque, self.ki[:, None] * e_v,
                Z[VF] + 2.0 * self.w_o * err, self.w_o ** 2 * err]


def _tick_map(Z: NDArray[np.float64], acc_x: NDArray[np.float64], servo: _Servo | None,
              dt: float) -> NDArray[np.float64]:
    """One servo tick of the twin as a linear map of the state, in the engine's order of updates.

    Each intermediate quantity is a matrix of rows over the state at the tick's start: observer
    (ê, v̂ from the encoder), e_v from the updated v̂, integrator, torque; then the plant: velocities
    from the accelerations at the start, positions from the new velocities (semi-implicit Euler).
    """
    X, XD, Y, YD, INT, EST, VF = STATES
    xd = Z[XD] + dt * acc_x
    if servo is None:
        return np.vstack([Z[X] + dt * xd, xd])
    err = servo.rho[:, None] * Z[Y] - Z[EST]
    est = Z[EST] + dt * (Z[VF] + 2.0 * servo.w_o * err)
    vf = Z[VF] + dt * servo.w_o ** 2 * err
    e_v, _ = servo.law(Z, vf, 0.0)
    integ = Z[INT] + dt * servo.ki[:, None] * e_v
    _, torque = servo.law(Z, vf, integ)
    yd = Z[YD] + dt * (servo.acc_y + servo.torque_to_drum[:, None] * torque)
    return np.vstack([Z[X] + dt * xd, xd, Z[Y] + dt * yd, yd, integ, est, vf])


def damped_modes(model: LinearModel, discrete: bool = True) -> DampedModes:
    """Oscillatory modes (eigenvalues with positive imaginary part), ascending |λ|.

    With ``discrete`` (default) from the one-tick map, λ = ln(μ)/tick, which keeps the servo's
    sampling and its one-tick delay (they shift the drum-coupled modes by a few per cent: a
    velocity damping c delayed by τ acts as a mass −c·τ on the drum); else from A.
    """
    if discrete:
        mu, vec = np.linalg.eig(model.tick_map)
        lam = np.log(mu.astype(np.complex128)) / model.tick
    else:
        lam, vec = np.linalg.eig(model.A)
    keep = lam.imag > 1e-9 * np.maximum(np.abs(lam), 1.0)
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    shapes = vec[:6]
    scale = shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
    shapes = shapes / np.where(scale == 0, 1.0, scale)
    wn = np.abs(lam)
    return DampedModes(wn / (2 * np.pi), -lam.real / wn, lam.imag / (2 * np.pi), shapes)

