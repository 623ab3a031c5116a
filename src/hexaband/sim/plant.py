"""Plant kernel: motors, belts, drums with the winding model, elastic bands and the rigid platform.

State (SI, base frame):
``theta`` (6,) drum wound angle, rad; ``theta_dot`` (6,) rad/s; ``brake`` (6,) bool;
``body`` (18,) = centre-of-mass position (3) m, velocity (3) m/s, rotation matrix R row-major (9),
angular velocity ω (3) rad/s.

A band pulls with f = k·G + c·Ġ while its stretch G > 0 (k = E·A/l_f on the free length) and goes
slack (f = 0) otherwise: a steel band does not push. Motor torque is positive when it pays band out.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..robot import kernels as K

BODY_POS = 0
BODY_VEL = 3
BODY_ROT = 6
BODY_OMEGA = 15
BODY_SIZE = 18


def initial_body(robot, pose: np.ndarray) -> np.ndarray:
    """Body state at rest at a pose (m, rad): centre of mass, zero velocities."""
    from ..robot.rotation import matrix_from_angles

    R = matrix_from_angles(pose[3:])
    body = np.zeros(BODY_SIZE)
    body[BODY_POS:BODY_POS + 3] = pose[:3] + R @ robot.centre_of_mass
    body[BODY_ROT:BODY_ROT + 9] = R.ravel()
    return body


@njit(cache=True)
def body_pose(body, com, out):
    """Platform pose [x, y, z, a, b, c] (m, rad) of a body state into out (6,)."""
    R = body[BODY_ROT:BODY_ROT + 9].reshape(3, 3)
    for r in range(3):
        out[r] = body[BODY_POS + r] - (R[r, 0] * com[0] + R[r, 1] * com[1] + R[r, 2] * com[2])
    ang = np.empty(3)
    K.angles_into(R, 0.0, 0.0, ang)
    out[3], out[4], out[5] = ang[0], ang[1], ang[2]


@njit(cache=True)
def band_forces(theta, theta_dot, body, g, plat_rel, ea, damping, forces, aux):
    """Band tensions (N) into forces (6,) and band details into aux (6, AUX_SIZE); returns slack mask bits.

    plat_rel (6, 3): platform joints relative to the centre of mass, platform frame, m.
    """
    R = body[BODY_ROT:BODY_ROT + 9].reshape(3, 3)
    w = body[BODY_OMEGA:BODY_OMEGA + 3]
    slack = 0
    for i in range(6):
        p = aux[i, K.AUX_JOINT:K.AUX_JOINT + 3]
        arm = np.empty(3)
        for r in range(3):
            arm[r] = R[r, 0] * plat_rel[i, 0] + R[r, 1] * plat_rel[i, 1] + R[r, 2] * plat_rel[i, 2]
            p[r] = body[BODY_POS + r] + arm[r]
        stretch = K.drum_departure(p, g, i, theta[i], aux[i])
        if not math.isfinite(stretch) or stretch <= 0.0:
            forces[i] = 0.0
            slack |= 1 << i
            continue
        u = aux[i, K.AUX_DIRECTION:K.AUX_DIRECTION + 3]
        vx = body[BODY_VEL + 0] + w[1] * arm[2] - w[2] * arm[1]
        vy = body[BODY_VEL + 1] + w[2] * arm[0] - w[0] * arm[2]
        vz = body[BODY_VEL + 2] + w[0] * arm[1] - w[1] * arm[0]
        slope = aux[i, K.AUX_RADIUS] + g[6][i] * aux[i, K.AUX_WRAP_ANGLE] / K.TWO_PI
        rate = u[0] * vx + u[1] * vy + u[2] * vz + slope * theta_dot[i]
        f = ea[i] / aux[i, K.AUX_FREE_LENGTH] * stretch + damping[i] * rate
        forces[i] = f if f > 0.0 else 0.0
    return slack


@njit(cache=True)
def plant_step(theta, theta_dot, brake, body, torque, dt, g, plat_rel, ea, damping, belt, inertia_drum,
               viscous_drum, coulomb_drum, mass, inertia_body, gravity, forces, aux, accel):
    """Advance the plant by dt (s) with motor torques (N·m, + pays out) by semi-implicit Euler.

    inertia_drum, viscous_drum, coulomb_drum: per drum, reflected to the drum shaft.
    Fills forces (6,) N, aux (6, AUX_SIZE) and accel (6,) = [a_com (3) m/s², α (3) rad/s²] at the
    start of the step; returns the slack bits.
    """
    slack = band_forces(theta, theta_dot, body, g, plat_rel, ea, damping, forces, aux)
    R = body[BODY_ROT:BODY_ROT + 9].reshape(3, 3)
    w = body[BODY_OMEGA:BODY_OMEGA + 3].copy()
    F = np.empty(3)
    T = np.zeros(3)
    for r in range(3):
        F[r] = mass * gravity[r]
    for i in range(6):
        f = forces[i]
        if f == 0.0:
            continue
        u = aux[i, K.AUX_DIRECTION:K.AUX_DIRECTION + 3]
        p = aux[i, K.AUX_JOINT:K.AUX_JOINT + 3]
        ax, ay, az = p[0] - body[BODY_POS], p[1] - body[BODY_POS + 1], p[2] - body[BODY_POS + 2]
        fx, fy, fz = -f * u[0], -f * u[1], -f * u[2]
        F[0] += fx
        F[1] += fy
        F[2] += fz
        T[0] += ay * fz - az * fy
        T[1] += az * fx - ax * fz
        T[2] += ax * fy - ay * fx
    Iw = R @ inertia_body @ R.T
    Iw_w = Iw @ w
    gyro = np.array([w[1] * Iw_w[2] - w[2] * Iw_w[1], w[2] * Iw_w[0] - w[0] * Iw_w[2], w[0] * Iw_w[1] - w[1] * Iw_w[0]])
    alpha = np.linalg.solve(Iw, T - gyro)
    for r in range(3):
        accel[r] = F[r] / mass
        accel[3 + r] = alpha[r]
        body[BODY_VEL + r] += accel[r] * dt
        body[BODY_POS + r] += body[BODY_VEL + r] * dt
        body[BODY_OMEGA + r] += alpha[r] * dt
    # R ← exp([ω dt]×)·R keeps R a rotation to rounding.
    wx, wy, wz = body[BODY_OMEGA] * dt, body[BODY_OMEGA + 1] * dt, body[BODY_OMEGA + 2] * dt
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    if th > 0.0:
        s, c = (math.sin(th) / th, (1.0 - math.cos(th)) / (th * th)) if th > 1e-8 else (1.0, 0.5)
        Kx = np.array(((0.0, -wz, wy), (wz, 0.0, -wx), (-wy, wx, 0.0)))
        dR = np.eye(3) + s * Kx + c * (Kx @ Kx)
        Rn = dR @ R
        for r in range(3):
            for q in range(3):
                body[BODY_ROT + 3 * r + q] = Rn[r, q]
    for i in range(6):
        if brake[i]:
            theta_dot[i] = 0.0
            continue
        radius = aux[i, K.AUX_RADIUS] if math.isfinite(aux[i, K.AUX_RADIUS]) else g[5][i]
        applied = -belt[i] * torque[i] - forces[i] * radius - viscous_drum[i] * theta_dot[i]
        # Coulomb friction with sticking: a drum at rest stays put while the applied torque is below
        # the friction torque, and a drum whose speed would change sign in a step stops there.
        if theta_dot[i] == 0.0 and abs(applied) <= coulomb_drum[i]:
            continue
        direction = theta_dot[i] if theta_dot[i] != 0.0 else applied
        friction = coulomb_drum[i] if direction > 0.0 else -coulomb_drum[i]
        new_rate = theta_dot[i] + (applied - friction) / inertia_drum[i] * dt
        if theta_dot[i] != 0.0 and new_rate * theta_dot[i] < 0.0:
            new_rate = 0.0
        theta_dot[i] = new_rate
        theta[i] += new_rate * dt
    return slack
