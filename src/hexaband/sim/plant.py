"""Plant kernel: motors, belts, drums with the winding model, elastic bands and the rigid platform.

State (SI, base frame):
``theta`` (6,) drum wound angle, rad; ``theta_dot`` (6,) rad/s; ``brake`` (6,) bool;
``body`` (18,) = centre-of-mass position (3) m, velocity (3) m/s, rotation matrix R row-major (9),
angular velocity ω (3) rad/s.

A band pulls with f = k·G + c·Ġ while its stretch G > 0 (k = E·A/l_f on the free length) and goes
slack (f = 0) otherwise: a steel band does not push. Motor torque is positive when it pays band out.
The constants travel as one named record, ``Plant``, and the band geometry as one packed array
(``pack_geometry``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..robot import kernels as K
from ..robot.jit import ROUNDING_FASTMATH
from ..robot.statics import pack_platform

BODY_POS = 0
BODY_VEL = 3
BODY_ROT = 6
BODY_OMEGA = 15
BODY_SIZE = 18

# Packed band geometry, one row per band (see pack_geometry), SI.
GEO_BASE, GEO_PLAT, GEO_HINGE, GEO_SREF, GEO_DRUM = 0, 3, 6, 9, 12
GEO_CORE, GEO_THICK, GEO_TOTAL, GEO_RNOM, GEO_MREF = 14, 15, 16, 17, 18
GEO_SIZE = 19
# Each band's stretch between full solves (rows of lin): stretch, dG/dθ, θ, joint (3) and free length
# at the last solve.
LIN_STRETCH, LIN_SLOPE, LIN_THETA, LIN_JOINT, LIN_FREE = 0, 1, 2, 3, 6
LIN_SIZE = 7
# A band's geometry is solved afresh once its joint or its paid-out band has moved REFRESH_DISTANCE
# since the last solve. In between the departure point T stays where that solve put it: the free
# length is |p − T| and the direction (p − T)/|p − T| exactly, the wound length changes by
# (dG/dθ)·Δθ + t·Δθ²/4π. What that leaves out is second order in the motion of T, which moves
# along the band as it rolls on the drum (r·ψ² ≈ 0.2 nm for 0.1 mm of joint travel, ψ the band's
# turn) and across it as the seat swivels (below 0.1 nm).
REFRESH_DISTANCE = 100e-6    # m



class Plant(NamedTuple):
    """The plant's constants, SI; per band (6,) unless noted.

    Attributes
    ----------
    plat_rel : (6, 3) platform joints relative to the centre of mass, platform frame, m.
    ea : N, E·A of each band; its stiffness is E·A/l_f on the free length l_f.
    damping : N·s/m.
    belt : motor turns per drum turn.
    inertia_drum, viscous_drum, coulomb_drum : kg·m², N·m·s/rad, N·m, reflected to the drum shaft;
        inv_inertia_drum the reciprocal of inertia_drum.
    mass : kg.
    inertia_body, inertia_inv : (3, 3) platform inertia about the centre of mass in body axes
        (kg·m²) and its inverse.
    gravity : (3,) m/s², base frame.
    com : (3,) centre of mass, platform frame, m.
    accelerometer : (3,) accelerometer point, platform frame, m.
    platform : the platform's load packed for the statics solver (``robot.statics.pack_platform``).
    enc_reference, enc_radius, enc_zero, enc_direction, enc_per_metre : (6,) the encoders as built:
        a drum at angle θ reads counts = rint(direction·(reference − radius·θ − zero)·per_metre), with
        reference and radius in m, zero in m and per_metre in counts/m. The controller turns counts
        back into motor length with its own robot file's numbers (``mot`` ZERO, DIRECTION, MPC), so
        counts are all that pass from the plant to the controller.
    """

    plat_rel: NDArray[np.float64]
    ea: NDArray[np.float64]
    damping: NDArray[np.float64]
    belt: NDArray[np.float64]
    inertia_drum: NDArray[np.float64]
    inv_inertia_drum: NDArray[np.float64]
    viscous_drum: NDArray[np.float64]
    coulomb_drum: NDArray[np.float64]
    mass: float
    inertia_body: NDArray[np.float64]
    inertia_inv: NDArray[np.float64]
    gravity: NDArray[np.float64]
    com: NDArray[np.float64]
    accelerometer: NDArray[np.float64]
    platform: NDArray[np.float64]
    enc_reference: NDArray[np.float64]
    enc_radius: NDArray[np.float64]
    enc_zero: NDArray[np.float64]
    enc_direction: NDArray[np.float64]
    enc_per_metre: NDArray[np.float64]


def plant_of(robot, drive) -> Plant:
    """The plant record of a robot and its drive parameters (``params.drive_parameters``).

    The same record describes the machine as built (the twin's plant) and the controller's model of
    it (what CONNECT, the model feed-forward and the stop planner use), each from its own robot.
    """
    f64 = np.float64
    metres_per_count = 2 * np.pi * robot.nominal_radius / (robot.belt_ratio * robot.counts_per_rev)
    return Plant(
        plat_rel=np.ascontiguousarray(robot.platform_joints - robot.centre_of_mass, dtype=f64),
        ea=np.array(drive.band_stiffness_ea, dtype=f64), damping=np.array(drive.band_damping, dtype=f64),
        belt=np.array(drive.belt, dtype=f64), inertia_drum=np.array(drive.inertia_drum, dtype=f64),
        inv_inertia_drum=1.0 / np.array(drive.inertia_drum, dtype=f64),
        viscous_drum=np.array(drive.viscous_drum, dtype=f64), coulomb_drum=np.array(drive.coulomb_drum, dtype=f64),
        mass=float(robot.mass), inertia_body=np.array(robot.inertia, dtype=f64),
        inertia_inv=np.linalg.inv(np.asarray(robot.inertia, dtype=f64)), gravity=np.array(robot.gravity, dtype=f64),
        com=np.array(robot.centre_of_mass, dtype=f64),
        accelerometer=np.array(robot.config.controller.accelerometer, dtype=f64), platform=pack_platform(robot),
        enc_reference=np.array(robot.motor_reference, dtype=f64), enc_radius=np.array(robot.nominal_radius, dtype=f64),
        enc_zero=np.array(robot.zero_offset, dtype=f64), enc_direction=np.array(robot.direction, dtype=f64),
        enc_per_metre=1.0 / metres_per_count)


def pack_geometry(g: tuple) -> NDArray[np.float64]:
    """The kernels' band geometry tuple (``robot.kernel_geometry()``) as one (6, GEO_SIZE) array."""
    base, plat, hinge, sref, drum, r0, t, L, r_nom, M = g[:10]
    geo = np.empty((6, GEO_SIZE))
    geo[:, GEO_BASE:GEO_BASE + 3], geo[:, GEO_PLAT:GEO_PLAT + 3] = base, plat
    geo[:, GEO_HINGE:GEO_HINGE + 3], geo[:, GEO_SREF:GEO_SREF + 3] = hinge, sref
    geo[:, GEO_DRUM:GEO_DRUM + 2] = drum
    geo[:, GEO_CORE], geo[:, GEO_THICK], geo[:, GEO_TOTAL] = r0, t, L
    geo[:, GEO_RNOM], geo[:, GEO_MREF] = r_nom, M
    return geo


def initial_body(robot, pose: np.ndarray) -> np.ndarray:
    """Body state at rest at a pose (m, rad): centre of mass, zero velocities."""
    from ..robot.rotation import matrix_from_angles

    R = matrix_from_angles(pose[3:])
    body = np.zeros(BODY_SIZE)
    body[BODY_POS:BODY_POS + 3] = pose[:3] + R @ robot.centre_of_mass
    body[BODY_ROT:BODY_ROT + 9] = R.ravel()
    return body


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
def body_pose(body, com, out):
    """Platform pose [x, y, z, a, b, c] (m, rad) of a body state into out (6,)."""
    R = body[BODY_ROT:BODY_ROT + 9].reshape(3, 3)
    for r in range(3):
        out[r] = body[BODY_POS + r] - (R[r, 0] * com[0] + R[r, 1] * com[1] + R[r, 2] * com[2])
    K.angles_into(R, 0.0, 0.0, out[3:6])


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def seat_frame(geo, i, p0, p1, p2):
    """The part of band i's departure that depends on its joint p (m, base frame) alone.

    Returns (qu, qv, D, heading, rho, ex, ey, ez): the joint seen from the drum centre in the seat
    plane (along and across the hinge axis, distance D and direction atan2(qv, qu)), its distance
    rho from the hinge axis and the unit vector e across the axis toward it (base frame).
    """
    d0, d1, d2 = p0 - geo[i, GEO_BASE], p1 - geo[i, GEO_BASE + 1], p2 - geo[i, GEO_BASE + 2]
    h0, h1, h2 = geo[i, GEO_HINGE], geo[i, GEO_HINGE + 1], geo[i, GEO_HINGE + 2]
    along = d0 * h0 + d1 * h1 + d2 * h2
    w0, w1, w2 = d0 - along * h0, d1 - along * h1, d2 - along * h2
    rho = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    qu = along - geo[i, GEO_DRUM]
    qv = rho - geo[i, GEO_DRUM + 1]
    return qu, qv, math.hypot(qu, qv), math.atan2(qv, qu), rho, w0 / rho, w1 / rho, w2 / rho


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def stretch_at(geo, i, theta, D, heading, rho):
    """Band i's stretch G (m) wound to drum angle θ (rad), its joint's seat frame given (``seat_frame``).

    Returns (G, radius, wrap angle φ_T, free length): NaN G where the joint lies on the hinge axis
    or inside the drum. dG/dθ = r + t·φ_T/2π.
    """
    r0, t = geo[i, GEO_CORE], geo[i, GEO_THICK]
    radius = r0 + t * theta / K.TWO_PI
    if not (radius < D and radius > 0.0 and rho >= 1e-12):
        return math.nan, radius, math.nan, math.nan
    phi = heading - math.acos(radius / D)
    free = math.sqrt(D * D - radius * radius)
    return (r0 * theta + t * theta * theta / (4.0 * math.pi) + radius * phi + free - geo[i, GEO_TOTAL],
            radius, phi, free)


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def departure_into(geo, i, p0, p1, p2, theta, radius, phi, free, ex, ey, ez, aux):
    """Band i's details at drum angle θ (rad) into aux (AUX_SIZE,): departure point, direction, wrap
    angle, free and paid-out lengths, radius (``stretch_at``'s values; e from ``seat_frame``)."""
    h0, h1, h2 = geo[i, GEO_HINGE], geo[i, GEO_HINGE + 1], geo[i, GEO_HINGE + 2]
    cu = geo[i, GEO_DRUM] + radius * math.cos(phi)
    cv = geo[i, GEO_DRUM + 1] + radius * math.sin(phi)
    T0 = geo[i, GEO_BASE] + cu * h0 + cv * ex
    T1 = geo[i, GEO_BASE + 1] + cu * h1 + cv * ey
    T2 = geo[i, GEO_BASE + 2] + cu * h2 + cv * ez
    aux[K.AUX_DEPARTURE], aux[K.AUX_DEPARTURE + 1], aux[K.AUX_DEPARTURE + 2] = T0, T1, T2
    aux[K.AUX_DIRECTION] = (p0 - T0) / free
    aux[K.AUX_DIRECTION + 1] = (p1 - T1) / free
    aux[K.AUX_DIRECTION + 2] = (p2 - T2) / free
    aux[K.AUX_WRAP_ANGLE] = phi
    aux[K.AUX_FREE_LENGTH] = free
    aux[K.AUX_PAID_OUT] = free + radius * phi
    aux[K.AUX_DRUM_ANGLE] = theta
    aux[K.AUX_RADIUS] = radius


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def departure(geo, i, p0, p1, p2, theta, aux):
    """``kernels.drum_departure`` on packed geometry: band i wound to drum angle θ (rad), joint at p (m).

    The same formulas in the same order, without the hinge angle (the twin does not use it), in
    three parts (``seat_frame``, ``stretch_at``, ``departure_into``) so that a Newton solve for θ
    evaluates the frame once: fills the band details of aux (AUX_SIZE,), the joint included, and
    returns the stretch G (m), NaN where the joint lies on the hinge axis or inside the drum.
    """
    qu, qv, D, heading, rho, ex, ey, ez = seat_frame(geo, i, p0, p1, p2)
    aux[K.AUX_JOINT], aux[K.AUX_JOINT + 1], aux[K.AUX_JOINT + 2] = p0, p1, p2
    stretch, radius, phi, free = stretch_at(geo, i, theta, D, heading, rho)
    if not math.isfinite(stretch):
        return math.nan
    departure_into(geo, i, p0, p1, p2, theta, radius, phi, free, ex, ey, ez, aux)
    return stretch


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def band_forces(theta, theta_dot, body, geo, plant, forces, aux, lin):
    """Band tensions (N) into forces (6,) and band details into aux (6, AUX_SIZE); returns slack mask bits.

    Between full solves each band's stretch follows its last solve in lin (6, LIN_SIZE) with the
    departure point held (see REFRESH_DISTANCE); the geometry is solved afresh (and lin renewed)
    once Δp or the paid-out change (dG/dθ)·Δθ exceeds REFRESH_DISTANCE, or while lin holds no
    solve yet (NaN).
    """
    R = body[BODY_ROT:BODY_ROT + 9]
    w0, w1, w2 = body[BODY_OMEGA], body[BODY_OMEGA + 1], body[BODY_OMEGA + 2]
    slack = 0
    limit2 = REFRESH_DISTANCE * REFRESH_DISTANCE
    for i in range(6):
        q0, q1, q2 = plant.plat_rel[i, 0], plant.plat_rel[i, 1], plant.plat_rel[i, 2]
        a0 = R[0] * q0 + R[1] * q1 + R[2] * q2
        a1 = R[3] * q0 + R[4] * q1 + R[5] * q2
        a2 = R[6] * q0 + R[7] * q1 + R[8] * q2
        p0 = body[BODY_POS] + a0
        p1 = body[BODY_POS + 1] + a1
        p2 = body[BODY_POS + 2] + a2
        e0, e1, e2 = p0 - lin[i, LIN_JOINT], p1 - lin[i, LIN_JOINT + 1], p2 - lin[i, LIN_JOINT + 2]
        paid = lin[i, LIN_SLOPE] * (theta[i] - lin[i, LIN_THETA])
        if e0 * e0 + e1 * e1 + e2 * e2 <= limit2 and abs(paid) <= REFRESH_DISTANCE:
            dtheta = theta[i] - lin[i, LIN_THETA]
            v0 = p0 - aux[i, K.AUX_DEPARTURE]
            v1 = p1 - aux[i, K.AUX_DEPARTURE + 1]
            v2 = p2 - aux[i, K.AUX_DEPARTURE + 2]
            free = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
            inv = 1.0 / free
            aux[i, K.AUX_JOINT], aux[i, K.AUX_JOINT + 1], aux[i, K.AUX_JOINT + 2] = p0, p1, p2
            aux[i, K.AUX_DIRECTION] = v0 * inv
            aux[i, K.AUX_DIRECTION + 1] = v1 * inv
            aux[i, K.AUX_DIRECTION + 2] = v2 * inv
            aux[i, K.AUX_FREE_LENGTH] = free
            stretch = (lin[i, LIN_STRETCH] + (free - lin[i, LIN_FREE]) + paid
                       + geo[i, GEO_THICK] * dtheta * dtheta / (4.0 * math.pi))
        else:
            stretch = departure(geo, i, p0, p1, p2, theta[i], aux[i])
            lin[i, LIN_STRETCH] = stretch
            lin[i, LIN_SLOPE] = aux[i, K.AUX_RADIUS] + geo[i, GEO_THICK] * aux[i, K.AUX_WRAP_ANGLE] / K.TWO_PI
            lin[i, LIN_THETA] = theta[i]
            lin[i, LIN_JOINT], lin[i, LIN_JOINT + 1], lin[i, LIN_JOINT + 2] = p0, p1, p2
            lin[i, LIN_FREE] = aux[i, K.AUX_FREE_LENGTH]
        if not math.isfinite(stretch) or stretch <= 0.0:
            forces[i] = 0.0
            slack |= 1 << i
            continue
        vx = body[BODY_VEL + 0] + w1 * a2 - w2 * a1
        vy = body[BODY_VEL + 1] + w2 * a0 - w0 * a2
        vz = body[BODY_VEL + 2] + w0 * a1 - w1 * a0
        rate = (aux[i, K.AUX_DIRECTION] * vx + aux[i, K.AUX_DIRECTION + 1] * vy + aux[i, K.AUX_DIRECTION + 2] * vz
                + lin[i, LIN_SLOPE] * theta_dot[i])
        f = plant.ea[i] / aux[i, K.AUX_FREE_LENGTH] * stretch + plant.damping[i] * rate
        forces[i] = f if f > 0.0 else 0.0
    return slack


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _rigid_body(body, forces, aux, plant, dt, accel):
    """The platform under gravity and band tensions: accel (6,) = [a_com, α], then one semi-implicit Euler step."""
    R = body[BODY_ROT:BODY_ROT + 9]
    mass = plant.mass
    F0, F1, F2 = mass * plant.gravity[0], mass * plant.gravity[1], mass * plant.gravity[2]
    T0 = T1 = T2 = 0.0
    for i in range(6):
        f = forces[i]
        if f == 0.0:
            continue
        ax = aux[i, K.AUX_JOINT] - body[BODY_POS]
        ay = aux[i, K.AUX_JOINT + 1] - body[BODY_POS + 1]
        az = aux[i, K.AUX_JOINT + 2] - body[BODY_POS + 2]
        fx = -f * aux[i, K.AUX_DIRECTION]
        fy = -f * aux[i, K.AUX_DIRECTION + 1]
        fz = -f * aux[i, K.AUX_DIRECTION + 2]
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
    I = plant.inertia_body
    h0 = I[0, 0] * wb0 + I[0, 1] * wb1 + I[0, 2] * wb2
    h1 = I[1, 0] * wb0 + I[1, 1] * wb1 + I[1, 2] * wb2
    h2 = I[2, 0] * wb0 + I[2, 1] * wb1 + I[2, 2] * wb2
    r0 = tb0 - (wb1 * h2 - wb2 * h1)
    r1 = tb1 - (wb2 * h0 - wb0 * h2)
    r2 = tb2 - (wb0 * h1 - wb1 * h0)
    Ii = plant.inertia_inv
    ab0 = Ii[0, 0] * r0 + Ii[0, 1] * r1 + Ii[0, 2] * r2
    ab1 = Ii[1, 0] * r0 + Ii[1, 1] * r1 + Ii[1, 2] * r2
    ab2 = Ii[2, 0] * r0 + Ii[2, 1] * r1 + Ii[2, 2] * r2
    inv_mass = 1.0 / mass
    accel[0], accel[1], accel[2] = F0 * inv_mass, F1 * inv_mass, F2 * inv_mass
    accel[3] = R[0] * ab0 + R[1] * ab1 + R[2] * ab2
    accel[4] = R[3] * ab0 + R[4] * ab1 + R[5] * ab2
    accel[5] = R[6] * ab0 + R[7] * ab1 + R[8] * ab2
    for r in range(3):
        body[BODY_VEL + r] += accel[r] * dt
        body[BODY_POS + r] += body[BODY_VEL + r] * dt
        body[BODY_OMEGA + r] += accel[3 + r] * dt
    # R ← exp([ω dt]×)·R (Rodrigues) keeps R a rotation to rounding.
    wx, wy, wz = body[BODY_OMEGA] * dt, body[BODY_OMEGA + 1] * dt, body[BODY_OMEGA + 2] * dt
    if wx * wx + wy * wy + wz * wz > 0.0:
        d00, d01, d02, d10, d11, d12, d20, d21, d22 = K.rotation_step(wx, wy, wz)
        for q in range(3):
            x0, x1, x2 = R[q], R[3 + q], R[6 + q]
            R[q] = d00 * x0 + d01 * x1 + d02 * x2
            R[3 + q] = d10 * x0 + d11 * x1 + d12 * x2
            R[6 + q] = d20 * x0 + d21 * x1 + d22 * x2


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _drums(theta, theta_dot, brake, torque, forces, aux, geo, plant, dt):
    """Each drum under its motor torque, band tension and friction: one semi-implicit Euler step."""
    for i in range(6):
        if brake[i]:
            theta_dot[i] = 0.0
            continue
        # The winding radius at the present angle (the band's lever arm); the core where degenerate.
        radius = geo[i, GEO_CORE] + geo[i, GEO_THICK] * theta[i] / K.TWO_PI
        if not math.isfinite(aux[i, K.AUX_RADIUS]):
            radius = geo[i, GEO_CORE]
        applied = -plant.belt[i] * torque[i] - forces[i] * radius - plant.viscous_drum[i] * theta_dot[i]
        # Coulomb friction with sticking: a drum at rest stays put while the applied torque is below
        # the friction torque, and a drum whose speed would change sign in a step stops there.
        coulomb = plant.coulomb_drum[i]
        if theta_dot[i] == 0.0 and abs(applied) <= coulomb:
            continue
        direction = theta_dot[i] if theta_dot[i] != 0.0 else applied
        friction = coulomb if direction > 0.0 else -coulomb
        new_rate = theta_dot[i] + (applied - friction) * plant.inv_inertia_drum[i] * dt
        if theta_dot[i] != 0.0 and new_rate * theta_dot[i] < 0.0:
            new_rate = 0.0
        theta_dot[i] = new_rate
        theta[i] += new_rate * dt


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def plant_step(theta, theta_dot, brake, body, torque, dt, geo, plant, forces, aux, accel, lin):
    """Advance the plant by dt (s) with motor torques (N·m, + pays out) by semi-implicit Euler.

    Fills forces (6,) N, aux (6, AUX_SIZE) and accel (6,) = [a_com (3) m/s², α (3) rad/s²] at the
    start of the step; returns the slack bits. ``geo``: pack_geometry; ``plant``: Plant; ``lin``:
    see band_forces.
    """
    slack = band_forces(theta, theta_dot, body, geo, plant, forces, aux, lin)
    _rigid_body(body, forces, aux, plant, dt, accel)
    _drums(theta, theta_dot, brake, torque, forces, aux, geo, plant, dt)
    return slack
