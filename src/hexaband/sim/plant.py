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
def band_forces(theta, theta_dot, body, g, plat_rel, ea, damping, forces, aux, lin, refresh):
    """Band tensions (N) into forces (6,) and band details into aux (6, AUX_SIZE); returns slack mask bits.

    plat_rel (6, 3): platform joints relative to the centre of mass, platform frame, m.
    With ``refresh`` the full band geometry is solved and its linearisation stored in lin (6, 6):
    [stretch, dG/dθ, θ, joint (3)]. Otherwise the stretch is G + u·Δp + (dG/dθ)·Δθ from that
    linearisation: within the few servo ticks between refreshes the joint moves well under a
    millimetre, and the neglected term (|Δp_⊥|²/2l_f) is below a nanometre.
    """
    R = body[BODY_ROT:BODY_ROT + 9]
    w0, w1, w2 = body[BODY_OMEGA], body[BODY_OMEGA + 1], body[BODY_OMEGA + 2]
    slack = 0
    for i in range(6):
        p = aux[i, K.AUX_JOINT:K.AUX_JOINT + 3]
        q0, q1, q2 = plat_rel[i, 0], plat_rel[i, 1], plat_rel[i, 2]
        a0 = R[0] * q0 + R[1] * q1 + R[2] * q2
        a1 = R[3] * q0 + R[4] * q1 + R[5] * q2
        a2 = R[6] * q0 + R[7] * q1 + R[8] * q2
        p[0] = body[BODY_POS] + a0
        p[1] = body[BODY_POS + 1] + a1
        p[2] = body[BODY_POS + 2] + a2
        u = aux[i, K.AUX_DIRECTION:K.AUX_DIRECTION + 3]
        if refresh:
            stretch = K.drum_departure(p, g, i, theta[i], aux[i])
            lin[i, 0] = stretch
            lin[i, 1] = aux[i, K.AUX_RADIUS] + g[6][i] * aux[i, K.AUX_WRAP_ANGLE] / K.TWO_PI
            lin[i, 2] = theta[i]
            lin[i, 3], lin[i, 4], lin[i, 5] = p[0], p[1], p[2]
        else:
            stretch = (lin[i, 0] + u[0] * (p[0] - lin[i, 3]) + u[1] * (p[1] - lin[i, 4])
                       + u[2] * (p[2] - lin[i, 5]) + lin[i, 1] * (theta[i] - lin[i, 2]))
        if not math.isfinite(stretch) or stretch <= 0.0:
            forces[i] = 0.0
            slack |= 1 << i
            continue
        vx = body[BODY_VEL + 0] + w1 * a2 - w2 * a1
        vy = body[BODY_VEL + 1] + w2 * a0 - w0 * a2
        vz = body[BODY_VEL + 2] + w0 * a1 - w1 * a0
        rate = u[0] * vx + u[1] * vy + u[2] * vz + lin[i, 1] * theta_dot[i]
        f = ea[i] / aux[i, K.AUX_FREE_LENGTH] * stretch + damping[i] * rate
        forces[i] = f if f > 0.0 else 0.0
    return slack


@njit(cache=True)
def plant_step(theta, theta_dot, brake, body, torque, dt, g, plat_rel, ea, damping, belt, inertia_drum,
               viscous_drum, coulomb_drum, mass, inertia_inv, inertia_body, gravity, forces, aux, accel, lin, refresh):
    """Advance the plant by dt (s) with motor torques (N·m, + pays out) by semi-implicit Euler.

    inertia_drum, viscous_drum, coulomb_drum: per drum, reflected to the drum shaft; inertia_body and
    its inverse inertia_inv: platform, body axes, about the centre of mass.
    Fills forces (6,) N, aux (6, AUX_SIZE) and accel (6,) = [a_com (3) m/s², α (3) rad/s²] at the
    start of the step; returns the slack bits. ``lin`` and ``refresh``: see band_forces.
    """
    slack = band_forces(theta, theta_dot, body, g, plat_rel, ea, damping, forces, aux, lin, refresh)
    R = body[BODY_ROT:BODY_ROT + 9]
    F0, F1, F2 = mass * gravity[0], mass * gravity[1], mass * gravity[2]
    T0 = T1 = T2 = 0.0
    for i in range(6):
        f = forces[i]
        if f == 0.0:
            continue
        u = aux[i, K.AUX_DIRECTION:K.AUX_DIRECTION + 3]
        p = aux[i, K.AUX_JOINT:K.AUX_JOINT + 3]
        ax, ay, az = p[0] - body[BODY_POS], p[1] - body[BODY_POS + 1], p[2] - body[BODY_POS + 2]
        fx, fy, fz = -f * u[0], -f * u[1], -f * u[2]
        F0 += fx
        F1 += fy
        F2 += fz
        T0 += ay * fz - az * fy
        T1 += az * fx - ax * fz
        T2 += ax * fy - ay * fx
    # Euler's equations in body axes, where the inertia is constant: I·ω̇_b = τ_b − ω_b × I·ω_b.
    w0, w1, w2 = body[BODY_OMEGA], body[BODY_OMEGA + 1], body[BODY_OMEGA + 2]
    wb0 = R[0] * w0 + R[3] * w1 + R[6] * w2
    wb1 = R[1] * w0 + R[4] * w1 + R[7] * w2
    wb2 = R[2] * w0 + R[5] * w1 + R[8] * w2
    tb0 = R[0] * T0 + R[3] * T1 + R[6] * T2
    tb1 = R[1] * T0 + R[4] * T1 + R[7] * T2
    tb2 = R[2] * T0 + R[5] * T1 + R[8] * T2
    I = inertia_body
    h0 = I[0, 0] * wb0 + I[0, 1] * wb1 + I[0, 2] * wb2
    h1 = I[1, 0] * wb0 + I[1, 1] * wb1 + I[1, 2] * wb2
    h2 = I[2, 0] * wb0 + I[2, 1] * wb1 + I[2, 2] * wb2
    r0 = tb0 - (wb1 * h2 - wb2 * h1)
    r1 = tb1 - (wb2 * h0 - wb0 * h2)
    r2 = tb2 - (wb0 * h1 - wb1 * h0)
    Ii = inertia_inv
    ab0 = Ii[0, 0] * r0 + Ii[0, 1] * r1 + Ii[0, 2] * r2
    ab1 = Ii[1, 0] * r0 + Ii[1, 1] * r1 + Ii[1, 2] * r2
    ab2 = Ii[2, 0] * r0 + Ii[2, 1] * r1 + Ii[2, 2] * r2
    accel[0], accel[1], accel[2] = F0 / mass, F1 / mass, F2 / mass
    accel[3] = R[0] * ab0 + R[1] * ab1 + R[2] * ab2
    accel[4] = R[3] * ab0 + R[4] * ab1 + R[5] * ab2
    accel[5] = R[6] * ab0 + R[7] * ab1 + R[8] * ab2
    for r in range(3):
        body[BODY_VEL + r] += accel[r] * dt
        body[BODY_POS + r] += body[BODY_VEL + r] * dt
        body[BODY_OMEGA + r] += accel[3 + r] * dt
    # R ← exp([ω dt]×)·R (Rodrigues) keeps R a rotation to rounding.
    wx, wy, wz = body[BODY_OMEGA] * dt, body[BODY_OMEGA + 1] * dt, body[BODY_OMEGA + 2] * dt
    th2 = wx * wx + wy * wy + wz * wz
    if th2 > 0.0:
        th = math.sqrt(th2)
        s, c = (math.sin(th) / th, (1.0 - math.cos(th)) / th2) if th > 1e-6 else (1.0 - th2 / 6.0, 0.5 - th2 / 24.0)
        d00, d01, d02 = 1.0 - c * (wy * wy + wz * wz), -s * wz + c * wx * wy, s * wy + c * wx * wz
        d10, d11, d12 = s * wz + c * wx * wy, 1.0 - c * (wx * wx + wz * wz), -s * wx + c * wy * wz
        d20, d21, d22 = -s * wy + c * wx * wz, s * wx + c * wy * wz, 1.0 - c * (wx * wx + wy * wy)
        for q in range(3):
            x0, x1, x2 = R[q], R[3 + q], R[6 + q]
            R[q] = d00 * x0 + d01 * x1 + d02 * x2
            R[3 + q] = d10 * x0 + d11 * x1 + d12 * x2
            R[6 + q] = d20 * x0 + d21 * x1 + d22 * x2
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
