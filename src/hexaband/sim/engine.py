"""The twin's cycle engine: controller cycles, servo ticks and the plant in one numba kernel.

One call of ``run_cycles`` advances the twin by up to n controller cycles, each a fixed sequence
of phases: motion profiles → APOS → CONNECT → software limits → servo ticks with the plant →
feedback, faults and sensors → data collection. It returns early at a cycle where the Python side
must act (a fault was raised, motion ended, or a cycle-by-cycle caller asked for one cycle).

Arrays (all float64 unless noted; user units: mm for X Y Z and motor axes, degrees for A B C):
``axr`` (8, AXR_SIZE) per-axis reals; ``axi`` (8, AXI_SIZE) int64 per-axis integers;
``tables`` (8, 3, K) motion profile samples per cycle [position, velocity, acceleration];
``mot`` (6, MOT_SIZE) per-motor servo gains and state; ``glob`` (GLOB_SIZE,) engine state;
plant state ``theta, theta_dot, brake, body`` (see plant.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..robot import kernels as K
from . import bits as B
from .plant import BODY_OMEGA, BODY_ROT, BODY_VEL, body_pose, plant_step

# axr columns
APOS, RPOS, FPOS, FVEL, PE, VEL, ACC, DEC, JERK, KDEC = range(10)
SLLIMIT, SRLIMIT, CERRV, RVEL, RACC, TARGRAD, LEFT_SWITCH, RIGHT_SWITCH, CURSOR, EXT_RPOS = range(10, 20)
AXR_SIZE = 20
# axi columns
MST, FAULT, FMASK, MERR, MOTOR, CONNECT_MODE, ACTIVE, TABLE_LEN, INJECT = range(9)
AXI_SIZE = 9
CONNECT_NONE, CONNECT_TRANSMISSION, CONNECT_EXTERNAL = 0, 1, 2
# mot columns
(KP, KV, KI, KA, TORQUE_LIMIT, MPC, ZERO, DIRECTION, MREF, RNOM, INTEG, VFILT, FPOS_PREV, REF_PREV, VFF_PREV,
 TORQUE, FORCE_MIN, FORCE_MAX, EST_POS, TORQUE_FF) = range(20)
MOT_SIZE = 20
# glob entries
(TIME, CYCLE, TICKS, STOPPING, STOP_KIND, STOP_ELAPSED, STOP_DURATION, ESTOP, VEL_ALPHA, NEW_FAULT,
 MOTION_ENDED, CYCLES_DONE, SLACK_BITS, DC_PERIOD, DC_COUNT, DC_PHASE, MODEL_FF, SETTLE_ELAPSED) = range(18)
GLOB_SIZE = 18
# After a fault stop's profile ends the drives hold until every motor is still (|FVEL| below
# STANDSTILL_VEL, mm/s) or SETTLE_MAX s pass, and only then disable and brake: braking a drum
# that still swings makes the platform sway.
STANDSTILL_VEL = 0.2
SETTLE_MAX = 0.2
STOP_HALT, STOP_KILL, STOP_FAULT = 0, 1, 2
# The plant solves the full band geometry every GEOMETRY_EVERY servo ticks (and at each cycle's first)
# and uses its linearisation in between (see plant.band_forces).
GEOMETRY_EVERY = 5
# injected faults (axi[INJECT] bits)
INJECT_DRIVE, INJECT_ENCODER, INJECT_LEFT_SWITCH, INJECT_RIGHT_SWITCH = 1, 2, 4, 8
# sensors
SENSOR_FORCE = 0        # 6 band tensions, N
SENSOR_ACCEL = 6        # 3 accelerometer specific force, m/s², platform frame
SENSOR_POSE = 9         # 6 true platform pose, m and rad (displacement channels)
SENSOR_VEL = 15         # 6 platform velocity [v (m/s), ω (rad/s)], base frame
SENSOR_SIZE = 21
# data-collection sources
DC_TIME, DC_AXR, DC_AXI, DC_SENSOR = 0, 1, 2, 3


@njit(cache=True)
def _fault(axi, glob, axis, bit, code):
    if axi[axis, FMASK] & bit == 0:
        return
    if axi[axis, FAULT] & bit == 0:
        axi[axis, FAULT] |= bit
        if axi[axis, MERR] == 0:
            axi[axis, MERR] = code
        glob[NEW_FAULT] = 1.0


@njit(cache=True)
def _start_stop(axr, axi, tables, glob, kind, g, pose_axes, mot, mass, inertia_body, gravity, com):
    """Begin a stop along the current path: every profile slows by the same factor ρ(τ).

    ρ = ½(1 + cos(πτ/T)) peaks at a deceleration (π/2)·v/T. T is the longer of what each axis's
    DEC (halt) or KDEC (kill, fault) allows and what keeps every band's tension inside
    [f_min, f_max] with a 10 % margin: the stop's deceleration, −(π/2T)·v along the path, adds
    tensions linear in 1/T to the static ones, so the bound on T is explicit. A stop that begins
    while the profile still accelerates meets faster path velocities v(σ) ahead of the cursor, so
    T is planned for the fastest velocity the stop can reach on its path (fixed-point on T).
    """
    if glob[STOPPING] != 0.0 and glob[STOP_KIND] >= kind:
        return
    plan = np.zeros((8, 1))
    for a in range(8):
        plan[a, 0] = axr[a, RVEL]
    duration = _stop_duration(axr, axi, plan, kind, glob[CYCLE], g, pose_axes, mot, mass, inertia_body, gravity,
                              com)
    for _ in range(3):
        # The stop covers ∫ρ dτ = T/2 of path time: the window of table samples it can reach.
        window = int(0.5 * duration / glob[CYCLE]) + 2
        best, best_j = -1.0, 0
        for j in range(window + 1):
            score = 0.0
            for a in range(8):
                if axi[a, ACTIVE] != 0:
                    k = min(int(axr[a, CURSOR]) + j, axi[a, TABLE_LEN] - 1)
                    dec = axr[a, KDEC] if kind != STOP_HALT else axr[a, DEC]
                    score += (tables[a, 1, k] / max(dec, 1e-12)) ** 2
            if score > best:
                best, best_j = score, j
        for a in range(8):
            if axi[a, ACTIVE] != 0:
                k = min(int(axr[a, CURSOR]) + best_j, axi[a, TABLE_LEN] - 1)
                plan[a, 0] = tables[a, 1, k]
        longer = _stop_duration(axr, axi, plan, kind, glob[CYCLE], g, pose_axes, mot, mass, inertia_body, gravity,
                                com)
        if longer <= duration * (1.0 + 1e-9):
            break
        duration = longer
    glob[STOPPING] = 1.0
    glob[STOP_KIND] = kind
    glob[STOP_ELAPSED] = 0.0
    glob[SETTLE_ELAPSED] = 0.0
    glob[STOP_DURATION] = duration


@njit(cache=True)
def _stop_duration(axr, axi, plan, kind, cycle, g, pose_axes, mot, mass, inertia_body, gravity, com):
    """Stop duration T (s) for path velocities ``plan`` (8, 1) in user units/s at the present pose."""
    ratio = 0.0
    for a in range(8):
        if axi[a, ACTIVE] != 0:
            dec = axr[a, KDEC] if kind != STOP_HALT else axr[a, DEC]
            ratio = max(ratio, abs(plan[a, 0]) / max(dec, 1e-12))
    duration = max(0.5 * math.pi * ratio, cycle)
    moving_pose = False
    for k in range(6):
        if axi[pose_axes[k], ACTIVE] != 0 and plan[pose_axes[k], 0] != 0.0:
            moving_pose = True
    if moving_pose:
        pose = np.empty(6)
        for k in range(6):
            v = axr[pose_axes[k], APOS]
            pose[k] = v * 1e-3 if k < 3 else v * math.pi / 180.0
        values = np.empty(6)
        J = np.empty((6, 6))
        aux = np.empty((6, K.AUX_SIZE))
        R = np.empty((3, 3))
        K._evaluate(pose, R, g, K.LEVEL_FULL, values, J, aux)
        acc_t = np.empty(3)
        alpha = np.empty(3)
        _pose_accelerations(plan, pose_axes, 0, pose, acc_t, alpha)   # the velocity as an "acceleration"
        static = np.zeros(6)
        per_rate = np.zeros(6)
        zero = np.zeros(3)
        if (_band_tensions(pose, aux, zero, zero, 1.0, mass, inertia_body, gravity, com, static)
                and _band_tensions(pose, aux, acc_t, alpha, 0.0, mass, inertia_body, gravity, com, per_rate)):
            # Tension at peak deceleration κ = π/(2T): static − κ·per_rate.
            kappa = math.inf
            for i in range(6):
                lo, hi = mot[i, FORCE_MIN], mot[i, FORCE_MAX]
                margin = 0.1 * (hi - lo)
                lo_m, hi_m = lo + min(margin, 0.5 * max(static[i] - lo, 0.0)), hi - margin
                if per_rate[i] > 0.0:
                    kappa = min(kappa, max(static[i] - lo_m, 0.0) / per_rate[i])
                elif per_rate[i] < 0.0:
                    kappa = min(kappa, max(hi_m - static[i], 0.0) / -per_rate[i])
            if kappa > 0.0 and math.isfinite(kappa):
                duration = max(duration, 0.5 * math.pi / kappa)
    return duration


@njit(cache=True)
def _profiles(axr, axi, tables, glob):
    rho = 1.0
    rho_rate = 0.0   # dρ/dt, 1/s
    if glob[STOPPING] != 0.0:
        tau = glob[STOP_ELAPSED]
        T = glob[STOP_DURATION]
        rho = 0.5 * (1.0 + math.cos(math.pi * min(tau / T, 1.0)))
        rho_rate = -0.5 * math.pi / T * math.sin(math.pi * min(tau / T, 1.0))
        glob[STOP_ELAPSED] = tau + glob[CYCLE]
    for a in range(8):
        if axi[a, ACTIVE] == 0:
            axr[a, RVEL] = 0.0
            axr[a, RACC] = 0.0
            continue
        n = axi[a, TABLE_LEN]
        cur = min(axr[a, CURSOR] + rho, n - 1.0)
        axr[a, CURSOR] = cur
        k = int(cur)
        if k >= n - 1:
            axr[a, APOS] = tables[a, 0, n - 1]
            axr[a, RVEL] = 0.0
            axr[a, RACC] = 0.0
            axi[a, ACTIVE] = 0
            glob[MOTION_ENDED] = 1.0
            continue
        f = cur - k
        axr[a, APOS] = tables[a, 0, k] * (1.0 - f) + tables[a, 0, k + 1] * f
        # Path time runs at rate ρ: velocity ρ·v(σ), acceleration ρ²·a(σ) + ρ̇·v(σ).
        v_path = tables[a, 1, k] * (1.0 - f) + tables[a, 1, k + 1] * f
        axr[a, RVEL] = rho * v_path
        axr[a, RACC] = rho * rho * (tables[a, 2, k] * (1.0 - f) + tables[a, 2, k + 1] * f) + rho_rate * v_path
    if glob[STOPPING] != 0.0 and rho <= 0.0:
        for a in range(8):
            if axi[a, ACTIVE] != 0:
                axi[a, ACTIVE] = 0
                glob[MOTION_ENDED] = 1.0
    for a in range(8):
        moving = axi[a, ACTIVE] != 0
        axi[a, MST] = (axi[a, MST] | B.MST_MOVE) if moving else (axi[a, MST] & ~B.MST_MOVE)
        accelerating = moving and axr[a, RVEL] * axr[a, RACC] > 0.0
        axi[a, MST] = (axi[a, MST] | B.MST_ACC) if accelerating else (axi[a, MST] & ~B.MST_ACC)


@njit(cache=True)
def advance_profiles(axr, axi, tables, glob):
    """The motion phase of one cycle alone: APOS of every moving axis."""
    _profiles(axr, axi, tables, glob)


@njit(cache=True)
def _connect(axr, axi, g, pose_axes, pose, values, J, aux, need_model):
    # The band model runs when an axis uses the default connect, or when the model feed-forward
    # needs the pose, tensions and Jacobian it leaves in pose/aux (also with program formulas).
    need = need_model
    for a in range(8):
        if axi[a, CONNECT_MODE] == CONNECT_TRANSMISSION:
            need = True
    if need:
        for k in range(6):
            v = axr[pose_axes[k], APOS]
            pose[k] = v * 1e-3 if k < 3 else v * math.pi / 180.0
        R = np.empty((3, 3))
        K._evaluate(pose, R, g, K.LEVEL_FULL, values, J, aux)
    for a in range(8):
        mode = axi[a, CONNECT_MODE]
        if mode == CONNECT_NONE:
            axr[a, RPOS] = axr[a, APOS]
        elif mode == CONNECT_TRANSMISSION:
            axr[a, RPOS] = values[axi[a, MOTOR]] * 1e3
        else:
            axr[a, RPOS] = axr[a, EXT_RPOS]


@njit(cache=True)
def _pose_accelerations(axr, pose_axes, column, pose, acc_t, alpha):
    """Translational (m/s²) and angular (rad/s², base frame) acceleration from the pose axes' column.

    The column holds pose-axis accelerations in user units (mm/s², deg/s²); α = E(a, b)·[ä, b̈, c̈],
    leaving out the Ė·ė term.
    """
    deg = math.pi / 180.0
    e0 = axr[pose_axes[3], column] * deg
    e1 = axr[pose_axes[4], column] * deg
    e2 = axr[pose_axes[5], column] * deg
    for k in range(3):
        acc_t[k] = axr[pose_axes[k], column] * 1e-3
    a, b = pose[3], pose[4]
    alpha[0] = -math.sin(a) * e1 + math.cos(a) * math.cos(b) * e2
    alpha[1] = math.cos(a) * e1 + math.sin(a) * math.cos(b) * e2
    alpha[2] = e0 - math.sin(b) * e2


@njit(cache=True)
def _band_tensions(pose, aux, acc_t, alpha, gravity_scale, mass, inertia_body, gravity, com, f):
    """Tensions f (N) that give the platform accelerations acc_t (m/s²) and α (rad/s²) at a pose.

    Σ f_i·[u_i; (R·p_i) × u_i] = [m(s·g − a_c); (R·c) × m(s·g − a_c) − I·α] with s = gravity_scale
    (1: with the weight, 0: the inertial part alone); centripetal and gyroscopic terms are left out.
    Returns False where the bands cannot balance it (singular).
    """
    R = np.empty((3, 3))
    K.rotation_into(pose[3], pose[4], pose[5], R)
    rc = R @ com
    ac = acc_t + np.array([alpha[1] * rc[2] - alpha[2] * rc[1], alpha[2] * rc[0] - alpha[0] * rc[2],
                           alpha[0] * rc[1] - alpha[1] * rc[0]])
    load = mass * (gravity_scale * gravity - ac)
    spin = R @ inertia_body @ R.T @ alpha
    wrench = np.empty(6)
    wrench[0], wrench[1], wrench[2] = load[0], load[1], load[2]
    wrench[3] = rc[1] * load[2] - rc[2] * load[1] - spin[0]
    wrench[4] = rc[2] * load[0] - rc[0] * load[2] - spin[1]
    wrench[5] = rc[0] * load[1] - rc[1] * load[0] - spin[2]
    At = np.empty((6, 6))
    for i in range(6):
        u = aux[i, K.AUX_DIRECTION:K.AUX_DIRECTION + 3]
        px = aux[i, K.AUX_JOINT] - pose[0]
        py = aux[i, K.AUX_JOINT + 1] - pose[1]
        pz = aux[i, K.AUX_JOINT + 2] - pose[2]
        At[0, i], At[1, i], At[2, i] = u[0], u[1], u[2]
        At[3, i] = py * u[2] - pz * u[1]
        At[4, i] = pz * u[0] - px * u[2]
        At[5, i] = px * u[1] - py * u[0]
    return _solve_small(At, wrench, f)


@njit(cache=True)
def _model_feedforward(axr, pose_axes, pose, aux, mass, inertia_body, gravity, com, belt, mot):
    """Motor torques (N·m) that hold and accelerate the platform along the commanded pose profile.

    Inverse dynamics through the bands (``_band_tensions`` with the commanded acceleration and the
    weight) gives each motor −f_i·r_i/N_i.
    """
    acc_t = np.empty(3)
    alpha = np.empty(3)
    _pose_accelerations(axr, pose_axes, RACC, pose, acc_t, alpha)
    f = np.zeros(6)
    if _band_tensions(pose, aux, acc_t, alpha, 1.0, mass, inertia_body, gravity, com, f):
        for i in range(6):
            mot[i, TORQUE_FF] = -f[i] * aux[i, K.AUX_RADIUS] / belt[i]


@njit(cache=True)
def _solve_small(A, b, x):
    """Solve A x = b (6×6); False (x untouched) where A is singular or not finite."""
    for r in range(6):
        for c in range(6):
            if not math.isfinite(A[r, c]):
                return False
    return K._solve6(A, b, x) > 1e-12


@njit(cache=True)
def _encoder_mm(theta, mot, i):
    m = mot[i, MREF] - mot[i, RNOM] * theta
    counts = np.rint(mot[i, DIRECTION] * (m - mot[i, ZERO]) / mot[i, MPC])
    return (mot[i, ZERO] + mot[i, DIRECTION] * counts * mot[i, MPC]) * 1e3


@njit(cache=True)
def run_cycles(n_cycles, until_idle, profiles_done, axr, axi, tables, mot, glob, theta, theta_dot, brake, body, g, pose_axes,
               plant, sensors, dc_spec, dc_buf):
    """Advance the twin by at most n_cycles controller cycles; returns the number run.

    Stops early after a cycle in which a fault was raised or a motion ended; with until_idle, also
    once nothing moves. With profiles_done the first cycle's motion phase has already run (a caller
    evaluating CONNECT formulas in Python runs ``advance_profiles`` first). ``plant`` = (plat_rel, ea, damping, belt, inertia_drum, viscous_drum,
    coulomb_drum, mass, inertia_body, gravity, com, accelerometer).
    """
    plat_rel, ea, damping, belt, Jd, vis, cou, mass, inertia_body, inertia_inv, gravity, com, acc_point = plant
    ticks = int(glob[TICKS])
    cycle = glob[CYCLE]
    dt = cycle / ticks
    motor_axis = np.full(6, -1)
    for a in range(8):
        if axi[a, MOTOR] >= 0:
            motor_axis[axi[a, MOTOR]] = a
    pose = np.empty(6)
    values = np.empty(6)
    J = np.empty((6, 6))
    aux = np.empty((6, K.AUX_SIZE))
    band_aux = np.empty((6, K.AUX_SIZE))
    lin = np.empty((6, 6))
    torque = np.zeros(6)
    forces = np.zeros(6)
    accel = np.zeros(6)
    ref_end = np.empty(6)
    vff = np.empty(6)
    aff = np.empty(6)
    done = 0
    glob[NEW_FAULT] = 0.0
    glob[MOTION_ENDED] = 0.0
    # The model feed-forward reads the platform pose from the pose axes; when every motor follows
    # its own APOS (#DEFCON set: host-side streaming of motor lengths) they carry no pose, and the
    # drives keep the holding torque they took over at ENABLE.
    model_ff = glob[MODEL_FF] != 0.0
    if model_ff:
        pose_connected = False
        for i in range(6):
            if axi[motor_axis[i], CONNECT_MODE] != CONNECT_NONE:
                pose_connected = True
        model_ff = pose_connected
    for c in range(n_cycles):
        # 1. motion profiles → APOS; 2. CONNECT → RPOS
        if c > 0 or not profiles_done:
            _profiles(axr, axi, tables, glob)
        _connect(axr, axi, g, pose_axes, pose, values, J, aux, model_ff)
        if model_ff:
            _model_feedforward(axr, pose_axes, pose, aux, mass, inertia_body, gravity, com, belt, mot)
        # 3. software limits on the motor references
        for i in range(6):
            a = motor_axis[i]
            if axi[a, MST] & B.MST_ENABLE == 0:
                continue
            if axr[a, RPOS] > axr[a, SRLIMIT]:
                _fault(axi, glob, a, B.FAULT_SRL, B.MERR_SOFT_RIGHT_LIMIT)
            if axr[a, RPOS] < axr[a, SLLIMIT]:
                _fault(axi, glob, a, B.FAULT_SLL, B.MERR_SOFT_LEFT_LIMIT)
        # 4. servo ticks: reference interpolated linearly within the cycle, velocity and acceleration feed-forward
        for i in range(6):
            a = motor_axis[i]
            ref_end[i] = axr[a, RPOS] * 1e-3
            vff[i] = (ref_end[i] - mot[i, REF_PREV]) / cycle
            aff[i] = (vff[i] - mot[i, VFF_PREV]) / cycle
        for s in range(ticks):
            frac = (s + 1.0) / ticks
            for i in range(6):
                a = motor_axis[i]
                enabled = axi[a, MST] & B.MST_ENABLE != 0
                brake[i] = not enabled
                fpos = _encoder_mm(theta[i], mot, i) * 1e-3
                # Velocity from a second-order tracking observer on the quantised position (type 2: no
                # lag at constant velocity); a plain difference would turn each count into a spike.
                err = fpos - mot[i, EST_POS]
                mot[i, EST_POS] += (mot[i, VFILT] + 2.0 * glob[VEL_ALPHA] * err) * dt
                mot[i, VFILT] += (glob[VEL_ALPHA] * glob[VEL_ALPHA] * err + aff[i]) * dt
                mot[i, FPOS_PREV] = fpos
                if not enabled:
                    torque[i] = 0.0
                    continue
                ref = mot[i, REF_PREV] + (ref_end[i] - mot[i, REF_PREV]) * frac
                v_err = mot[i, KP] * (ref - fpos) + vff[i] - mot[i, VFILT]
                integ = mot[i, INTEG] + mot[i, KI] * v_err * dt
                tq = mot[i, KV] * (v_err + integ) + mot[i, KA] * aff[i] + mot[i, TORQUE_FF]
                lim = mot[i, TORQUE_LIMIT]
                if tq > lim:
                    tq = lim
                elif tq < -lim:
                    tq = -lim
                else:
                    mot[i, INTEG] = integ   # integrate only while unsaturated (anti-windup)
                torque[i] = tq
            slack = plant_step(theta, theta_dot, brake, body, torque, dt, g, plat_rel, ea, damping, belt, Jd, vis,
                               cou, mass, inertia_inv, inertia_body, gravity, forces, band_aux, accel, lin,
                               s % GEOMETRY_EVERY == 0)
        for i in range(6):
            mot[i, REF_PREV] = ref_end[i]
            mot[i, VFF_PREV] = vff[i]
            mot[i, TORQUE] = torque[i]
        glob[SLACK_BITS] = slack
        # 5. feedback, faults, sensors
        for i in range(6):
            a = motor_axis[i]
            if axi[a, INJECT] & INJECT_ENCODER == 0:
                axr[a, FPOS] = mot[i, FPOS_PREV] * 1e3
                axr[a, FVEL] = mot[i, VFILT] * 1e3
            axr[a, PE] = axr[a, RPOS] - axr[a, FPOS]
            enabled = axi[a, MST] & B.MST_ENABLE != 0
            if enabled and abs(axr[a, PE]) > axr[a, CERRV]:
                _fault(axi, glob, a, B.FAULT_CPE, B.MERR_CRITICAL_POSITION_ERROR)
            if axr[a, FPOS] > axr[a, RIGHT_SWITCH] or axi[a, INJECT] & INJECT_RIGHT_SWITCH:
                _fault(axi, glob, a, B.FAULT_RL, B.MERR_RIGHT_LIMIT)
            if axr[a, FPOS] < axr[a, LEFT_SWITCH] or axi[a, INJECT] & INJECT_LEFT_SWITCH:
                _fault(axi, glob, a, B.FAULT_LL, B.MERR_LEFT_LIMIT)
            if axi[a, INJECT] & INJECT_DRIVE:
                _fault(axi, glob, a, B.FAULT_DRIVE, B.MERR_DRIVE_FAULT)
            if axi[a, INJECT] & INJECT_ENCODER:
                _fault(axi, glob, a, B.FAULT_ENC, B.MERR_ENCODER_FAULT)
            # Slack is never silent: a band below f_min latches, drives enabled or not.
            if forces[i] < mot[i, FORCE_MIN]:
                _fault(axi, glob, a, B.FAULT_BAND_SLACK, B.MERR_BAND_SLACK)
            if forces[i] > mot[i, FORCE_MAX]:
                _fault(axi, glob, a, B.FAULT_BAND_OVERLOAD, B.MERR_BAND_OVERLOAD)
            if glob[ESTOP] != 0.0:
                _fault(axi, glob, a, B.FAULT_ES, B.MERR_EMERGENCY_STOP)
            sensors[SENSOR_FORCE + i] = forces[i]
            inpos = (not axi[a, ACTIVE]) and abs(axr[a, PE]) <= axr[a, TARGRAD] and enabled
            axi[a, MST] = (axi[a, MST] | B.MST_INPOS) if inpos else (axi[a, MST] & ~B.MST_INPOS)
        for a in range(8):
            if axi[a, MOTOR] < 0:
                axr[a, FPOS] = axr[a, RPOS]
                axr[a, FVEL] = axr[a, RVEL]
                axr[a, PE] = 0.0
        R = body[BODY_ROT:BODY_ROT + 9].reshape(3, 3)
        w = body[BODY_OMEGA:BODY_OMEGA + 3]
        arm = R @ acc_point - R @ com
        alpha = accel[3:]
        # Accelerometer: specific force a − g at its point, in platform axes.
        wa = np.array([w[1] * arm[2] - w[2] * arm[1], w[2] * arm[0] - w[0] * arm[2], w[0] * arm[1] - w[1] * arm[0]])
        a_point = accel[:3] + np.array([alpha[1] * arm[2] - alpha[2] * arm[1], alpha[2] * arm[0] - alpha[0] * arm[2],
                                        alpha[0] * arm[1] - alpha[1] * arm[0]]) + np.array(
            [w[1] * wa[2] - w[2] * wa[1], w[2] * wa[0] - w[0] * wa[2], w[0] * wa[1] - w[1] * wa[0]])
        specific = R.T @ (a_point - gravity)
        for r in range(3):
            sensors[SENSOR_ACCEL + r] = specific[r]
            sensors[SENSOR_VEL + r] = body[BODY_VEL + r]
            sensors[SENSOR_VEL + 3 + r] = w[r]
        body_pose(body, com, sensors[SENSOR_POSE:SENSOR_POSE + 6])
        # 6. data collection
        glob[TIME] += cycle
        if glob[DC_PERIOD] > 0.0:
            if glob[DC_PHASE] <= 0.0:
                n = int(glob[DC_COUNT])
                if n < dc_buf.shape[1]:
                    for v in range(dc_spec.shape[0]):
                        src, idx, col = dc_spec[v, 0], dc_spec[v, 1], dc_spec[v, 2]
                        if src == DC_TIME:
                            dc_buf[v, n] = glob[TIME]
                        elif src == DC_AXR:
                            dc_buf[v, n] = axr[idx, col]
                        elif src == DC_AXI:
                            dc_buf[v, n] = axi[idx, col]
                        else:
                            dc_buf[v, n] = sensors[idx]
                    glob[DC_COUNT] = n + 1
                glob[DC_PHASE] = glob[DC_PERIOD]
            glob[DC_PHASE] -= 1.0
        # 7. fault reaction: a coordinated stop along the path, then the motors are disabled
        if glob[NEW_FAULT] != 0.0:
            _start_stop(axr, axi, tables, glob, STOP_FAULT, g, pose_axes, mot, mass, inertia_body, gravity, com)
        if glob[STOPPING] != 0.0:
            idle = True
            for a in range(8):
                if axi[a, ACTIVE] != 0:
                    idle = False
            if idle and glob[STOP_KIND] == STOP_FAULT:
                still = True
                for i in range(6):
                    a = motor_axis[i]
                    # A failed encoder's frozen FVEL says nothing: its drive stops on its own feedback.
                    if axi[a, INJECT] & INJECT_ENCODER == 0 and abs(axr[a, FVEL]) > STANDSTILL_VEL:
                        still = False
                glob[SETTLE_ELAPSED] += cycle
                if still or glob[SETTLE_ELAPSED] >= SETTLE_MAX - 1e-12:
                    for a in range(8):
                        axi[a, MST] &= ~B.MST_ENABLE
                    glob[STOPPING] = 0.0
                    glob[SETTLE_ELAPSED] = 0.0
            elif idle:
                glob[STOPPING] = 0.0
        done += 1
        if glob[NEW_FAULT] != 0.0 or glob[MOTION_ENDED] != 0.0:
            break
        if until_idle:
            idle = glob[STOPPING] == 0.0
            for a in range(8):
                if axi[a, ACTIVE] != 0:
                    idle = False
            if idle:
                break
    glob[CYCLES_DONE] = done
    return done
