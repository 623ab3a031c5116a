"""The twin's cycle engine: controller cycles, servo ticks and the plant in one numba kernel.

One call of ``run_cycles`` advances the twin by up to n controller cycles, each a fixed sequence
of named phases (each an inlined numba function):

1. ``_profiles``          motion profiles → APOS
2. ``_connect``           CONNECT → RPOS (the band model at the compensation level), model feed-forward
3. ``_detect`` reference  software limits on the new RPOS
4. ``_servo_tick`` and ``plant.plant_step``, ``ticks`` times: encoders, velocity observer, PI, plant
5. ``_feedback`` and ``_detect`` feedback: FPOS, PE, in-position, the fault table's detectors
6. ``_sensors``           band forces, accelerometer, true pose and velocity (every cycle while they
                          are recorded, else after the last cycle of the call)
7. ``_collect``           data collection into the preallocated block
8. ``_fault_reaction``    a coordinated stop (``start_stop``), then disable once still

It returns early at a cycle where the Python side must act (a fault was raised, motion ended, or
a cycle-by-cycle caller asked for one cycle). Nothing is allocated inside the cycle loop: the
scratch arrays live in a ``Work`` record made once per controller (``new_work``).

Arrays (all float64 unless noted; user units: mm for X Y Z and motor axes, degrees for A B C):
``axr`` (8, AXR_SIZE) per-axis reals; ``axi`` (8, AXI_SIZE) int64 per-axis integers;
``tables`` (8, 3, K) motion profile samples per cycle [position, velocity, acceleration];
``mot`` (6, MOT_SIZE) per-motor servo gains and state; ``glob`` (GLOB_SIZE,) engine state;
plant state ``theta, theta_dot, brake, body``, constants ``plant`` (a ``plant.Plant``) and the
packed band geometry ``geo`` (``plant.pack_geometry``) of the machine as built; ``model`` and
``model_geo``, the same records made from the controller's robot file, are what the controller
believes (phases 2 and 8). The two meet only in encoder counts and sensor channels.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..control import faults as F
from ..errors import InputError
from ..motion.dynamics import motion_into
from ..robot import kernels as K
from ..robot import statics as S
from ..robot.jit import ROUNDING_FASTMATH
from ..control import codes as B
from .plant import (BODY_OMEGA, BODY_POS, BODY_ROT, BODY_VEL, GEO_BASE, GEO_CORE, GEO_MREF, GEO_PLAT, GEO_RNOM,
                    GEO_THICK, GEO_TOTAL, LIN_SIZE, departure_into, plant_step, seat_frame,
                    stretch_at)

# axr columns
APOS, RPOS, FPOS, FVEL, PE, VEL, ACC, DEC, JERK, KDEC = range(10)
SLLIMIT, SRLIMIT, CERRV, RVEL, RACC, TARGRAD, LEFT_SWITCH, RIGHT_SWITCH, CURSOR, EXT_RPOS = range(10, 20)
AXR_SIZE = 20
# axi columns
MST, FAULT, FMASK, MERR, MOTOR, CONNECT_MODE, ACTIVE, TABLE_LEN, INJECT, FDEF = range(10)
AXI_SIZE = 10
CONNECT_NONE, CONNECT_TRANSMISSION, CONNECT_EXTERNAL = 0, 1, 2
# mot columns
(KP, KV, KI, KA, TORQUE_LIMIT, MPC, ZERO, DIRECTION, MREF, RNOM, INTEG, VFILT, FPOS_PREV, REF_PREV, VFF_PREV,
 TORQUE, FORCE_MIN, FORCE_MAX, EST_POS, TORQUE_FF, RAMP) = range(21)
MOT_SIZE = 21
# RAMP (m): what a motor's reference still lies off its CONNECT value since ENABLE took it over at its
# feedback; it runs to zero at ENABLE_RAMP_RATE, so enabling never steps a reference (hexaband's
# choice of rate: 0.2 mm/s changes a packaged band's tension by about 160 N/s, which the drives follow).
ENABLE_RAMP_RATE = 0.2e-3    # m/s
# glob entries
(TIME, CYCLE, TICKS, STOPPING, STOP_KIND, STOP_ELAPSED, STOP_DURATION, ESTOP, VEL_ALPHA, NEW_FAULT,
 MOTION_ENDED, CYCLES_DONE, SLACK_BITS, DC_PERIOD, DC_COUNT, DC_PHASE, MODEL_FF, SETTLE_ELAPSED,
 LEVEL, BAND_ROWS, FAULT_DISABLE) = range(21)
GLOB_SIZE = 21
# Band table (Work.band_table, glob[BAND_ROWS] rows): the band model along the running motion as its
# check solved it, one row per table sample: the pose axes' APOS, RVEL, RACC (user units) it holds
# for, the motor lengths (m) and the model feed-forward torques (N·m). A cycle whose pose axes hold
# exactly a row's values takes CONNECT's lengths and the feed-forward from it instead of solving.
BT_APOS, BT_RVEL, BT_RACC, BT_LENGTH, BT_FF = 0, 6, 12, 18, 24
BT_SIZE = 30
# After a fault stop's profile ends the drives hold until every motor is still (|FVEL| below
# STANDSTILL_VEL, mm/s) or SETTLE_MAX s pass, and only then disable and brake: braking a drum
# that still swings makes the platform sway.
STANDSTILL_VEL = 0.2
SETTLE_MAX = 0.2
STOP_HALT, STOP_KILL, STOP_FAULT = 0, 1, 2
# Compensation levels of the built-in CONNECT (glob[LEVEL]): the robot's transmission levels, and
# elastic = full with each band's free length shortened by its stretch f/k under the static
# tensions of the pose (k = E·A/l_f, the plant's stiffness).
COMPENSATION = {"ideal": K.LEVEL_IDEAL, "winding": K.LEVEL_WINDING, "full": K.LEVEL_FULL, "elastic": 3, "thermal": 4}
LEVEL_ELASTIC = COMPENSATION["elastic"]
# thermal = elastic on the band geometry expanded to the temperature the controller reads: the engine
# runs it as elastic, and the controller rewrites its model geometry from its temperature channel
# (``SimController._follow_temperature``).
LEVEL_THERMAL = COMPENSATION["thermal"]
DEFAULT_COMPENSATION = "full"
# sensors
SENSOR_FORCE = 0        # 6 band tensions, N
SENSOR_ACCEL = 6        # 3 accelerometer specific force, m/s², platform frame
SENSOR_POSE = 9         # 6 true platform pose, m and rad (displacement channels)
SENSOR_VEL = 15         # 6 platform velocity [v (m/s), ω (rad/s)], base frame
SENSOR_TEMPERATURE = 21  # 1 the temperature channel's reading, °C (written between engine calls)
SENSOR_SIZE = 22
# data-collection sources
DC_TIME, DC_AXR, DC_AXI, DC_SENSOR = 0, 1, 2, 3

# ----- the fault table, compiled into the detector rows the cycle evaluates ------------------------
# axi[INJECT] bit of each fault kind injected on one band (control/faults.py, ``inject``).
INJECT_BITS = {f.inject: 1 << k for k, f in enumerate(fc for fc in F.FAULTS if fc.inject and fc.detect != "estop")}
INJECT_DRIVE, INJECT_ENCODER = INJECT_BITS["drive"], INJECT_BITS["encoder"]
INJECT_LEFT_SWITCH, INJECT_RIGHT_SWITCH = INJECT_BITS["left_limit"], INJECT_BITS["right_limit"]
# Detector rows: bit, MERR code, phase, enabled only, rule, value, |value|, limit, injection bit.
(D_BIT, D_CODE, D_PHASE, D_ENABLED, D_RULE, D_VALUE, D_ABS, D_LIMIT, D_INJECT) = range(9)
DETECTOR_SIZE = 9
PHASE_REFERENCE, PHASE_FEEDBACK = 0, 1
RULE_GREATER, RULE_LESS, RULE_INJECTED, RULE_ESTOP = 0, 1, 2, 3
VALUE_BAND_FORCE = -1             # D_VALUE: the band's tension instead of an axr column
LIMIT_MOT = 100                   # D_LIMIT ≥ LIMIT_MOT: mot column D_LIMIT − LIMIT_MOT instead of axr
_AXR_NAMES = {"RPOS": RPOS, "FPOS": FPOS, "PE": PE, "FVEL": FVEL, "VEL": VEL, "SRLIMIT": SRLIMIT, "SLLIMIT": SLLIMIT,
              "CERRV": CERRV, "TARGRAD": TARGRAD, "RIGHT_SWITCH": RIGHT_SWITCH, "LEFT_SWITCH": LEFT_SWITCH}
_MOT_NAMES = {"FORCE_MIN": FORCE_MIN, "FORCE_MAX": FORCE_MAX}


def detector_rows(table=F.FAULTS) -> NDArray[np.int64]:
    """The fault table's detection rules as the int64 rows (n, DETECTOR_SIZE) the cycle evaluates.

    Raises InputError naming the fault class whose rule does not parse (see control/faults.py).
    """
    rows = []
    for f in table:
        if f.detect is None:
            continue
        inject = INJECT_BITS.get(f.inject, 0)
        phase = {"reference": PHASE_REFERENCE, "feedback": PHASE_FEEDBACK}.get(f.phase)
        if phase is None:
            raise InputError(f"fault {f.name}: phase {f.phase!r}; allowed: reference, feedback")
        row = [f.bit, f.merr, phase, int(f.enabled_only), 0, 0, 0, 0, inject]
        rule = f.detect.split()
        if rule == ["injected"]:
            row[D_RULE] = RULE_INJECTED
        elif rule == ["estop"]:
            row[D_RULE] = RULE_ESTOP
        elif len(rule) == 3 and rule[1] in (">", "<"):
            value, op, limit = rule
            row[D_RULE] = RULE_GREATER if op == ">" else RULE_LESS
            row[D_ABS] = int(value.startswith("|") and value.endswith("|"))
            value = value.strip("|")
            if value == "band_force":
                row[D_VALUE] = VALUE_BAND_FORCE
            elif value in _AXR_NAMES:
                row[D_VALUE] = _AXR_NAMES[value]
            else:
                raise InputError(f"fault {f.name}: value {value!r} in {f.detect!r}; allowed: band_force, "
                                 f"{', '.join(_AXR_NAMES)}")
            if limit in _AXR_NAMES:
                row[D_LIMIT] = _AXR_NAMES[limit]
            elif limit in _MOT_NAMES:
                row[D_LIMIT] = LIMIT_MOT + _MOT_NAMES[limit]
            else:
                raise InputError(f"fault {f.name}: limit {limit!r} in {f.detect!r}; allowed: "
                                 f"{', '.join([*_AXR_NAMES, *_MOT_NAMES])}")
        else:
            raise InputError(f"fault {f.name}: rule {f.detect!r}; write '<value> > <limit>', "
                             "'<value> < <limit>', 'injected' or 'estop'")
        rows.append(row)
    return np.array(rows, dtype=np.int64).reshape(-1, DETECTOR_SIZE)


class Work(NamedTuple):
    """Scratch and cached state of the cycle engine, made once per controller (``new_work``).

    ``pose``, ``values``, ``aux``, ``R``: the last CONNECT evaluation (pose m and rad, motor lengths m,
    band details, rotation); ``conn_pose`` the pose it was made at (NaN: none, evaluate afresh);
    ``band_aux`` and ``lin``: the plant's band details and
    linearisation; ``tension``, ``swork``, ``motion``, ``rest`` (zeros: at rest): the statics solve
    (robot.statics); ``ff_rates``: the pose axes' RVEL and RACC of the last model feed-forward (NaN:
    solve again), ``rate`` and ``acc`` the same in SI; ``detect``: ``detector_rows()``;
    ``band_table``: see BT_SIZE (rows beyond glob[BAND_ROWS] unused; replace the field to grow it);
    ``stop_*``: the stop planner's scratch (``start_stop``), so that the cycle allocates nothing.
    """

    motor_axis: NDArray[np.int64]
    enabled: NDArray[np.bool_]
    pose: NDArray[np.float64]
    values: NDArray[np.float64]
    aux: NDArray[np.float64]
    R: NDArray[np.float64]
    conn_pose: NDArray[np.float64]
    band_aux: NDArray[np.float64]
    lin: NDArray[np.float64]
    torque: NDArray[np.float64]
    forces: NDArray[np.float64]
    accel: NDArray[np.float64]
    ref_end: NDArray[np.float64]
    vff: NDArray[np.float64]
    aff: NDArray[np.float64]
    tension: NDArray[np.float64]
    swork: NDArray[np.float64]
    motion: NDArray[np.float64]
    rest: NDArray[np.float64]
    ff_rates: NDArray[np.float64]
    rate: NDArray[np.float64]
    acc: NDArray[np.float64]
    detect: NDArray[np.int64]
    band_table: NDArray[np.float64]
    stop_plan: NDArray[np.float64]
    stop_pose: NDArray[np.float64]
    stop_aux: NDArray[np.float64]
    stop_R: NDArray[np.float64]
    stop_motion: NDArray[np.float64]
    stop_static: NDArray[np.float64]
    stop_rate: NDArray[np.float64]
    stop_swork: NDArray[np.float64]


def new_work() -> Work:
    """Fresh scratch arrays; every cached evaluation marked stale (NaN)."""
    return Work(motor_axis=np.full(6, -1, dtype=np.int64), enabled=np.zeros(6, dtype=np.bool_),
                pose=np.zeros(6), values=np.zeros(6), aux=np.full((6, K.AUX_SIZE), np.nan), R=np.eye(3),
                conn_pose=np.full(6, np.nan), band_aux=np.full((6, K.AUX_SIZE), np.nan),
                lin=np.full((6, LIN_SIZE), np.nan), torque=np.zeros(6), forces=np.zeros(6), accel=np.zeros(6),
                ref_end=np.zeros(6), vff=np.zeros(6), aff=np.zeros(6), tension=np.zeros(6),
                swork=np.zeros((6, 7)), motion=np.zeros(S.MOTION_SIZE), rest=np.zeros(S.MOTION_SIZE),
                ff_rates=np.full(12, np.nan), rate=np.zeros(6), acc=np.zeros(6), detect=detector_rows(),
                band_table=np.zeros((1, BT_SIZE)), stop_plan=np.zeros((8, 1)), stop_pose=np.zeros(6),
                stop_aux=np.zeros((6, K.AUX_SIZE)), stop_R=np.eye(3),
                stop_motion=np.zeros(S.MOTION_SIZE), stop_static=np.zeros(6), stop_rate=np.zeros(6),
                stop_swork=np.zeros((6, 8)))


# ----- faults and the stop planner ------------------------------------------------------------
# FAULT bits whose default response (FDEF bit set) kills the motion and keeps the motors enabled;
# every other fault's default response kills the motion and then disables the motors
# (control/faults.py, ``response``).
KILL_RESPONSE_BITS = sum(f.bit for f in F.FAULTS if f.response == "kill")


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
def _fault(axi, glob, axis, bit, code):
    """Latch a fault (FMASK bit set) and, with its FDEF bit set, start its default response."""
    if axi[axis, FMASK] & bit == 0:
        return
    if axi[axis, FAULT] & bit == 0:
        # The axis's first fault stores its code, also over a refused command's (sim/refusal.py).
        if axi[axis, MERR] == 0 or axi[axis, FAULT] == 0:
            axi[axis, MERR] = code
        axi[axis, FAULT] |= bit
        if axi[axis, FDEF] & bit != 0:
            glob[NEW_FAULT] = 1.0
            if bit & KILL_RESPONSE_BITS == 0:
                glob[FAULT_DISABLE] = 1.0


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _detect(phase, axr, axi, mot, glob, work):
    """The fault table's detectors of one phase, for every motor axis (rows of ``work.detect``).

    Row by row, each row's rule read once and applied to the six motors; an axis meets its rows in
    table order, so of two faults raised in one cycle MERR keeps the first row's code. A limit fault
    (KILL_RESPONSE_BITS) clears when its rule no longer fires; the others latch. The band-slack
    detector is the row whose value is VALUE_BAND_FORCE and limit FORCE_MIN.
    """
    rows = work.detect
    estop = glob[ESTOP] != 0.0
    for r in range(rows.shape[0]):
        if rows[r, D_PHASE] != phase:
            continue
        rule, inject, enabled_only = rows[r, D_RULE], rows[r, D_INJECT], rows[r, D_ENABLED] != 0
        col, absolute, lim = rows[r, D_VALUE], rows[r, D_ABS] != 0, rows[r, D_LIMIT]
        compare = rule == RULE_GREATER or rule == RULE_LESS
        for i in range(6):
            if enabled_only and not work.enabled[i]:
                continue
            a = work.motor_axis[i]
            if rule == RULE_ESTOP:
                fire = estop
            else:
                fire = inject != 0 and axi[a, INJECT] & inject != 0
            if compare:
                value = work.forces[i] if col == VALUE_BAND_FORCE else axr[a, col]
                if absolute:
                    value = abs(value)
                limit = mot[i, lim - LIMIT_MOT] if lim >= LIMIT_MOT else axr[a, lim]
                fire = fire or (value > limit if rule == RULE_GREATER else value < limit)
            if fire:
                _fault(axi, glob, a, rows[r, D_BIT], rows[r, D_CODE])
            elif rows[r, D_BIT] & KILL_RESPONSE_BITS != 0:
                # A limit fault shows the present state: its bit clears once the axis is back
                # inside (its MERR stays until FCLEAR or the next accepted command).
                axi[a, FAULT] &= ~rows[r, D_BIT]


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
def start_stop(axr, axi, tables, glob, kind, geo, pose_axes, mot, plant, work):
    """Begin a stop (STOP_HALT, STOP_KILL or STOP_FAULT) along the current path: every profile slows
    by the same factor ρ(τ).

    ρ = ½(1 + cos(πτ/T)) peaks at a deceleration (π/2)·v/T. T is the longer of what each axis's
    DEC (halt) or KDEC (kill, fault) allows and what keeps every band's tension inside
    [f_min, f_max] with a 10 % margin: the stop's deceleration, −(π/2T)·v along the path, adds
    tensions linear in 1/T to the static ones, so the bound on T is explicit. A stop that begins
    while the profile still accelerates meets faster path velocities v(σ) ahead of the cursor, so
    T is planned for the fastest velocity the stop can reach on its path (fixed-point on T). A stop
    of a kind no stronger than the one running changes nothing.
    """
    if glob[STOPPING] != 0.0 and glob[STOP_KIND] >= kind:
        return
    plan = work.stop_plan
    for a in range(8):
        plan[a, 0] = axr[a, RVEL]
    duration = _stop_duration(axr, axi, plan, kind, glob[CYCLE], geo, pose_axes, mot, plant, work)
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
        longer = _stop_duration(axr, axi, plan, kind, glob[CYCLE], geo, pose_axes, mot, plant, work)
        if longer <= duration * (1.0 + 1e-9):
            break
        duration = longer
    glob[STOPPING] = 1.0
    glob[STOP_KIND] = kind
    glob[STOP_ELAPSED] = 0.0
    glob[SETTLE_ELAPSED] = 0.0
    glob[STOP_DURATION] = duration


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
def _stop_duration(axr, axi, plan, kind, cycle, geo, pose_axes, mot, plant, work):
    """Stop duration T (s) for path velocities ``plan`` (8, 1) in user units/s at the present pose
    (the full band model solved cold there, in ``work``'s stop scratch)."""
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
        pose, aux, R, motion = work.stop_pose, work.stop_aux, work.stop_R, work.stop_motion
        static, per_rate = work.stop_static, work.stop_rate
        for k in range(6):
            v = axr[pose_axes[k], APOS]
            pose[k] = v * 1e-3 if k < 3 else v * math.pi / 180.0
        K.rotation_into(pose[3], pose[4], pose[5], R)
        for i in range(6):
            _band_length(pose, R, geo, i, K.LEVEL_FULL, False, aux[i])     # its details, in aux
        for q in range(S.MOTION_SIZE):
            motion[q] = 0.0
        acc_t = motion[S.MOTION_ACCELERATION:S.MOTION_ACCELERATION + 3]
        alpha = motion[S.MOTION_ALPHA:S.MOTION_ALPHA + 3]
        _pose_accelerations(plan, pose_axes, 0, pose, acc_t, alpha)   # the velocity as an "acceleration"
        dirs, joints = aux[:, K.AUX_DIRECTION:K.AUX_DIRECTION + 3], aux[:, K.AUX_JOINT:K.AUX_JOINT + 3]
        if S.static_and_dynamic_into(pose, dirs, joints, plant.platform, motion, work.stop_swork, static, per_rate):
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


# ----- phase 1: motion profiles -----------------------------------------------------------------
@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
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


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
def advance_profiles(axr, axi, tables, glob):
    """The motion phase of one cycle alone: APOS of every moving axis."""
    _profiles(axr, axi, tables, glob)


# ----- phase 2: CONNECT, the band model at the compensation level ------------------------------
@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _band_length(pose, R, geo, i, level, warm, aux):
    """Motor length (m) of band i at a pose with rotation R, band details into aux (AUX_SIZE,).

    Ideal and winding: the straight line from the base joint. Full (and elastic): Newton on the
    stretch G(θ) = 0, started from the previous solve moved by its first-order change
    −u·Δp/(dG/dθ) when ``warm`` (aux then holds that solve), else from the winding model's angle;
    a step below 1e-9 m of band ends it (the next would be below 1e-16 m). NaN where degenerate.
    """
    q0, q1, q2 = geo[i, GEO_PLAT], geo[i, GEO_PLAT + 1], geo[i, GEO_PLAT + 2]
    p0 = pose[0] + R[0, 0] * q0 + R[0, 1] * q1 + R[0, 2] * q2
    p1 = pose[1] + R[1, 0] * q0 + R[1, 1] * q1 + R[1, 2] * q2
    p2 = pose[2] + R[2, 0] * q0 + R[2, 1] * q1 + R[2, 2] * q2
    r0, t, L, r_nom, M = geo[i, GEO_CORE], geo[i, GEO_THICK], geo[i, GEO_TOTAL], geo[i, GEO_RNOM], geo[i, GEO_MREF]
    d0, d1, d2 = p0 - geo[i, GEO_BASE], p1 - geo[i, GEO_BASE + 1], p2 - geo[i, GEO_BASE + 2]
    dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if level < K.LEVEL_FULL:
        aux[K.AUX_JOINT], aux[K.AUX_JOINT + 1], aux[K.AUX_JOINT + 2] = p0, p1, p2
        aux[K.AUX_DIRECTION], aux[K.AUX_DIRECTION + 1], aux[K.AUX_DIRECTION + 2] = d0 / dist, d1 / dist, d2 / dist
        aux[K.AUX_DEPARTURE] = geo[i, GEO_BASE]
        aux[K.AUX_DEPARTURE + 1], aux[K.AUX_DEPARTURE + 2] = geo[i, GEO_BASE + 1], geo[i, GEO_BASE + 2]
        aux[K.AUX_WRAP_ANGLE] = 0.0
        aux[K.AUX_FREE_LENGTH] = dist
        aux[K.AUX_PAID_OUT] = dist
        if level == K.LEVEL_IDEAL:
            theta = (M - dist) / r_nom
            radius = r_nom
        else:
            if r0 * r0 + t * (L - dist) / math.pi < 0.0:
                return math.nan
            theta = K.wound_angle(L - dist, r0, t)
            radius = r0 + t * theta / K.TWO_PI
        aux[K.AUX_DRUM_ANGLE] = theta
        aux[K.AUX_RADIUS] = radius
        return M - r_nom * theta
    if warm:
        slope = aux[K.AUX_RADIUS] + t * aux[K.AUX_WRAP_ANGLE] / K.TWO_PI
        theta = aux[K.AUX_DRUM_ANGLE] - (aux[K.AUX_DIRECTION] * (p0 - aux[K.AUX_JOINT])
                                         + aux[K.AUX_DIRECTION + 1] * (p1 - aux[K.AUX_JOINT + 1])
                                         + aux[K.AUX_DIRECTION + 2] * (p2 - aux[K.AUX_JOINT + 2])) / slope
    else:
        theta = K.wound_angle(max(L - dist, 0.0), r0, t)
    # The seat frame depends on the joint alone: solved once, each step evaluates the drum plane.
    qu, qv, D, heading, rho, ex, ey, ez = seat_frame(geo, i, p0, p1, p2)
    aux[K.AUX_JOINT], aux[K.AUX_JOINT + 1], aux[K.AUX_JOINT + 2] = p0, p1, p2
    evaluated, radius, phi, free = theta, math.nan, math.nan, math.nan
    for _ in range(30):
        stretch, radius, phi, free = stretch_at(geo, i, theta, D, heading, rho)
        if not math.isfinite(stretch):
            return math.nan
        step = stretch / (radius + t * phi / K.TWO_PI)
        evaluated = theta
        theta -= step
        if abs(step) * radius < 1e-9:
            break
    # The details of the last evaluation (the Jacobian's and statics' band directions), the angle after its step.
    departure_into(geo, i, p0, p1, p2, evaluated, radius, phi, free, ex, ey, ez, aux)
    aux[K.AUX_DRUM_ANGLE] = theta
    return M - r_nom * theta


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
def band_lengths(pose, geo, level, plant, R, values, aux):
    """Motor lengths (m) of the built-in CONNECT at a pose (m, rad) into values (6,), band details into aux.

    ``level``: a value of COMPENSATION. Elastic subtracts from the full model's length each band's
    stretch under the static tensions of the pose, δ_i = f_i·l_f,i/(E·A)_i, as motor length:
    δ_i·r_nom/(dG/dθ) (the drum winds in δ_i more band). aux rows whose drum angle is finite are
    taken as the previous solve to start from. Returns False where a band is degenerate or the
    bands cannot hold the platform (values then hold NaN, or the full lengths).
    """
    K.rotation_into(pose[3], pose[4], pose[5], R)
    ok = True
    for i in range(6):
        warm = math.isfinite(aux[i, K.AUX_DRUM_ANGLE])
        values[i] = _band_length(pose, R, geo, i, level, warm, aux[i])
        if not math.isfinite(values[i]):
            aux[i, K.AUX_DRUM_ANGLE] = math.nan
            ok = False
    if level >= LEVEL_ELASTIC and ok:
        tension = np.empty(6)
        dirs, joints = aux[:, K.AUX_DIRECTION:K.AUX_DIRECTION + 3], aux[:, K.AUX_JOINT:K.AUX_JOINT + 3]
        if S.tensions_into(pose, dirs, joints, plant.platform, np.zeros(S.MOTION_SIZE), 1.0, np.empty((6, 7)), tension):
            _stretch_out(values, aux, tension, geo, plant)
        else:
            ok = False
    return ok


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _stretch_out(values, aux, tension, geo, plant):
    """values −= each band's stretch f·l_f/(E·A) under ``tension`` (N), as motor length (m)."""
    for i in range(6):
        slope = aux[i, K.AUX_RADIUS] + geo[i, GEO_THICK] * aux[i, K.AUX_WRAP_ANGLE] / K.TWO_PI
        values[i] -= geo[i, GEO_RNOM] * tension[i] * aux[i, K.AUX_FREE_LENGTH] / plant.ea[i] / slope


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _band_row(axr, axi, pose_axes, glob, work):
    """The band-table row (BT_SIZE) made for this cycle's pose-axis APOS, RVEL and RACC, or −1.

    Only the row at the cursor of the first pose axis that moves is compared, value for value: a
    stop, a re-timed table or any other motion of the pose axes matches no row and falls back to
    solving, and so does a cycle in which no pose axis moves.
    """
    k = -1
    for j in range(6):
        if axi[pose_axes[j], ACTIVE] != 0:
            k = int(axr[pose_axes[j], CURSOR])
            break
    if k < 0 or k >= int(glob[BAND_ROWS]):
        return -1
    row = work.band_table[k]
    for j in range(6):
        a = pose_axes[j]
        if (axr[a, APOS] != row[BT_APOS + j] or axr[a, RVEL] != row[BT_RVEL + j]
                or axr[a, RACC] != row[BT_RACC + j]):
            return -1
    return k


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _connect(axr, axi, geo, pose_axes, level, plant, work, need_model, row, mot):
    """RPOS of every axis: its APOS (no connect), the band model of the pose axes or a formula's value.

    The band model runs when an axis uses the default connect, or when the model feed-forward needs
    the pose, tensions and Jacobian it leaves in work.aux; it is solved again only when the pose
    axes' APOS changed since the last solve (work.conn_pose), and not at all in a cycle that has a
    band-table row (``row`` ≥ 0, ``_band_row``): its lengths are taken, and the next solve starts
    cold. A connected motor still ramping in from ENABLE (mot RAMP ≠ 0) gets its CONNECT value plus
    the ramp.
    Returns True when it solved afresh.
    """
    need = need_model
    fresh = False
    for a in range(8):
        if axi[a, CONNECT_MODE] == CONNECT_TRANSMISSION:
            need = True
    if need and row >= 0:
        for i in range(6):
            work.values[i] = work.band_table[row, BT_LENGTH + i]
            work.aux[i, K.AUX_DRUM_ANGLE] = math.nan
            work.conn_pose[i] = math.nan
    elif need:
        pose = work.pose
        same = True
        for k in range(6):
            v = axr[pose_axes[k], APOS]
            pose[k] = v * 1e-3 if k < 3 else v * math.pi / 180.0
            if pose[k] != work.conn_pose[k]:
                same = False
        if not same:
            fresh = True
            for k in range(6):
                work.conn_pose[k] = pose[k]
            K.rotation_into(pose[3], pose[4], pose[5], work.R)
            for i in range(6):
                warm = math.isfinite(work.aux[i, K.AUX_DRUM_ANGLE])
                work.values[i] = _band_length(pose, work.R, geo, i, level, warm, work.aux[i])
                if not math.isfinite(work.values[i]):
                    work.aux[i, K.AUX_DRUM_ANGLE] = math.nan
            if level >= LEVEL_ELASTIC and S.tensions_into(
                    pose, work.aux[:, K.AUX_DIRECTION:K.AUX_DIRECTION + 3], work.aux[:, K.AUX_JOINT:K.AUX_JOINT + 3],
                    plant.platform, work.rest, 1.0, work.swork, work.tension):
                _stretch_out(work.values, work.aux, work.tension, geo, plant)
    for a in range(8):
        mode = axi[a, CONNECT_MODE]
        if mode == CONNECT_NONE:
            axr[a, RPOS] = axr[a, APOS]
        elif mode == CONNECT_TRANSMISSION:
            axr[a, RPOS] = (work.values[axi[a, MOTOR]] + mot[axi[a, MOTOR], RAMP]) * 1e3
        elif axi[a, MOTOR] >= 0:
            axr[a, RPOS] = axr[a, EXT_RPOS] + mot[axi[a, MOTOR], RAMP] * 1e3
        else:
            axr[a, RPOS] = axr[a, EXT_RPOS]
    return fresh


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH)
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


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _model_feedforward(axr, pose_axes, plant, work, mot, fresh, row):
    """Motor torques (N·m) that hold and accelerate the platform along the commanded pose profile.

    Inverse dynamics through the bands (``robot.statics.tensions_into`` with the weight and the
    commanded motion: a, α = E·ë + Ė·ė and ω = E·ė from the pose axes' RVEL and RACC, as the
    planner's check takes them, ``motion.dynamics.motion_into``) gives each motor −f_i·r_i/N_i.
    A band-table row (``row`` ≥ 0) holds the torques its check worked out; otherwise they are solved
    again only when CONNECT solved afresh (``fresh``) or RVEL or RACC changed (work.ff_rates; NaN: solve).
    """
    if row >= 0:
        for i in range(6):
            mot[i, TORQUE_FF] = work.band_table[row, BT_FF + i]
            work.ff_rates[i] = math.nan
        return
    if not fresh:
        same = True
        for k in range(6):
            a = pose_axes[k]
            if axr[a, RVEL] != work.ff_rates[k] or axr[a, RACC] != work.ff_rates[6 + k]:
                same = False
        if same:
            return
    deg = math.pi / 180.0
    for k in range(6):
        a = pose_axes[k]
        work.ff_rates[k], work.ff_rates[6 + k] = axr[a, RVEL], axr[a, RACC]
        scale = 1e-3 if k < 3 else deg
        work.rate[k], work.acc[k] = axr[a, RVEL] * scale, axr[a, RACC] * scale
    motion_into(work.pose, work.rate, work.acc, work.motion)
    if S.tensions_into(work.pose, work.aux[:, K.AUX_DIRECTION:K.AUX_DIRECTION + 3], work.aux[:, K.AUX_JOINT:K.AUX_JOINT + 3],
                       plant.platform, work.motion, 1.0, work.swork, work.tension):
        for i in range(6):
            mot[i, TORQUE_FF] = -work.tension[i] * work.aux[i, K.AUX_RADIUS] / plant.belt[i]


# ----- phase 4: servo ticks -------------------------------------------------------------------
@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _servo_tick(mot, theta, work, frac, dt, alpha, plant):
    """One servo tick of every drive: encoder, velocity observer, position and velocity loops → torque.

    The reference is interpolated linearly within the cycle (REF_PREV → ref_end) with velocity and
    acceleration feed-forward; the encoder is the plant's (``plant.Plant`` enc_*), the count scale
    the controller's (mot ZERO, DIRECTION, MPC); the velocity comes from a second-order tracking observer on the
    quantised position (type 2: no lag at constant velocity; a plain difference would turn each
    count into a spike).
    """
    for i in range(6):
        # The encoder as built gives counts; the controller reads them with its robot file's scale.
        m = plant.enc_reference[i] - plant.enc_radius[i] * theta[i]
        counts = np.rint(plant.enc_direction[i] * (m - plant.enc_zero[i]) * plant.enc_per_metre[i])
        fpos = mot[i, ZERO] + mot[i, DIRECTION] * counts * mot[i, MPC]
        err = fpos - mot[i, EST_POS]
        mot[i, EST_POS] += (mot[i, VFILT] + 2.0 * alpha * err) * dt
        mot[i, VFILT] += (alpha * alpha * err + work.aff[i]) * dt
        mot[i, FPOS_PREV] = fpos
        if not work.enabled[i]:
            work.torque[i] = 0.0
            continue
        ref = mot[i, REF_PREV] + (work.ref_end[i] - mot[i, REF_PREV]) * frac
        v_err = mot[i, KP] * (ref - fpos) + work.vff[i] - mot[i, VFILT]
        integ = mot[i, INTEG] + mot[i, KI] * v_err * dt
        tq = mot[i, KV] * (v_err + integ) + mot[i, KA] * work.aff[i] + mot[i, TORQUE_FF]
        lim = mot[i, TORQUE_LIMIT]
        if tq > lim:
            tq = lim
        elif tq < -lim:
            tq = -lim
        else:
            mot[i, INTEG] = integ   # integrate only while unsaturated (anti-windup)
        work.torque[i] = tq


# ----- phases 5 and 6: feedback and sensors -----------------------------------------------------
@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _feedback(axr, axi, mot, work):
    """FPOS, FVEL and PE of every axis; the in-position bit of the motor axes."""
    for i in range(6):
        a = work.motor_axis[i]
        if axi[a, INJECT] & INJECT_ENCODER == 0:
            axr[a, FPOS] = mot[i, FPOS_PREV] * 1e3
            axr[a, FVEL] = mot[i, VFILT] * 1e3
        axr[a, PE] = axr[a, RPOS] - axr[a, FPOS]
    for a in range(8):
        if axi[a, MOTOR] < 0:
            axr[a, FPOS] = axr[a, RPOS]
            axr[a, FVEL] = axr[a, RVEL]
            axr[a, PE] = 0.0


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _in_position(axr, axi, work):
    for i in range(6):
        a = work.motor_axis[i]
        inpos = (not axi[a, ACTIVE]) and abs(axr[a, PE]) <= axr[a, TARGRAD] and work.enabled[i]
        axi[a, MST] = (axi[a, MST] | B.MST_INPOS) if inpos else (axi[a, MST] & ~B.MST_INPOS)


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _sensors(body, plant, work, sensors):
    """Band forces, accelerometer (specific force a − g at its point, platform axes), true pose, velocity."""
    for i in range(6):
        sensors[SENSOR_FORCE + i] = work.forces[i]
    R = body[BODY_ROT:BODY_ROT + 9]
    w0, w1, w2 = body[BODY_OMEGA], body[BODY_OMEGA + 1], body[BODY_OMEGA + 2]
    c, q = plant.com, plant.accelerometer
    d0, d1, d2 = q[0] - c[0], q[1] - c[1], q[2] - c[2]
    r0 = R[0] * d0 + R[1] * d1 + R[2] * d2
    r1 = R[3] * d0 + R[4] * d1 + R[5] * d2
    r2 = R[6] * d0 + R[7] * d1 + R[8] * d2
    al0, al1, al2 = work.accel[3], work.accel[4], work.accel[5]
    wa0, wa1, wa2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
    g = plant.gravity
    s0 = work.accel[0] + (al1 * r2 - al2 * r1) + (w1 * wa2 - w2 * wa1) - g[0]
    s1 = work.accel[1] + (al2 * r0 - al0 * r2) + (w2 * wa0 - w0 * wa2) - g[1]
    s2 = work.accel[2] + (al0 * r1 - al1 * r0) + (w0 * wa1 - w1 * wa0) - g[2]
    sensors[SENSOR_ACCEL] = R[0] * s0 + R[3] * s1 + R[6] * s2
    sensors[SENSOR_ACCEL + 1] = R[1] * s0 + R[4] * s1 + R[7] * s2
    sensors[SENSOR_ACCEL + 2] = R[2] * s0 + R[5] * s1 + R[8] * s2
    for r in range(3):
        sensors[SENSOR_VEL + r] = body[BODY_VEL + r]
        sensors[SENSOR_POSE + r] = body[BODY_POS + r] - (R[3 * r] * c[0] + R[3 * r + 1] * c[1] + R[3 * r + 2] * c[2])
    sensors[SENSOR_VEL + 3], sensors[SENSOR_VEL + 4], sensors[SENSOR_VEL + 5] = w0, w1, w2
    # Angles of R = Rz(a)·Ry(b)·Rx(c), as kernels.angles_into with a and c near 0.
    sb = min(1.0, max(-1.0, -R[6]))
    cb = math.hypot(R[0], R[3])
    sensors[SENSOR_POSE + 4] = math.atan2(sb, cb)
    if cb < 1e-12:
        sensors[SENSOR_POSE + 5] = 0.0
        sensors[SENSOR_POSE + 3] = -math.atan2(R[1], R[4]) if sb > 0.0 else math.atan2(-R[1], R[4])
    else:
        sensors[SENSOR_POSE + 3] = math.atan2(R[3], R[0])
        sensors[SENSOR_POSE + 5] = math.atan2(R[7], R[8])


# ----- phases 7 and 8: data collection, fault reaction --------------------------------------------
@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _collect(axr, axi, glob, sensors, dc_spec, dc_buf):
    """One sample of every recorded channel into the next column of dc_buf, every DC_PERIOD cycles."""
    if glob[DC_PERIOD] <= 0.0:
        return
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


@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, inline="always")
def _fault_reaction(axr, axi, tables, glob, geo, pose_axes, mot, plant, work):
    """A new fault starts a coordinated stop along the path; once it has ended, a fault whose default
    response disables (glob[FAULT_DISABLE]) disables every motor when they are still (or SETTLE_MAX
    has passed); a limit fault's response ends with the stop, the motors enabled."""
    if glob[NEW_FAULT] != 0.0:
        start_stop(axr, axi, tables, glob, STOP_FAULT, geo, pose_axes, mot, plant, work)
    if glob[STOPPING] == 0.0:
        return
    for a in range(8):
        if axi[a, ACTIVE] != 0:
            return
    if glob[STOP_KIND] != STOP_FAULT or glob[FAULT_DISABLE] == 0.0:
        glob[STOPPING] = 0.0
        return
    still = True
    for i in range(6):
        a = work.motor_axis[i]
        # A failed encoder's frozen FVEL says nothing: its drive stops on its own feedback.
        if axi[a, INJECT] & INJECT_ENCODER == 0 and abs(axr[a, FVEL]) > STANDSTILL_VEL:
            still = False
    glob[SETTLE_ELAPSED] += glob[CYCLE]
    if still or glob[SETTLE_ELAPSED] >= SETTLE_MAX - 1e-12:
        for a in range(8):
            axi[a, MST] &= ~B.MST_ENABLE
        glob[STOPPING] = 0.0
        glob[SETTLE_ELAPSED] = 0.0
        glob[FAULT_DISABLE] = 0.0


# ----- the cycle --------------------------------------------------------------------------------
# Compiled without numba's reference counting (``_nrt=False``): the cycle allocates nothing, and the
# count updates of the arrays in the Plant and Work records handed to every inlined phase, which
# numba's pruning leaves in the loops, cost about a fifth of a cycle (measured side by side: 5.8 →
# 4.6 µs at rest, 6.6 → 5.2 µs moving). Any allocation added to the cycle fails to compile here.
@njit(cache=True, error_model="numpy", fastmath=ROUNDING_FASTMATH, _nrt=False)
def run_cycles(n_cycles, until_idle, profiles_done, axr, axi, tables, mot, glob, theta, theta_dot, brake, body, geo,
               pose_axes, plant, work, sensors, dc_spec, dc_buf, model_geo, model):
    """Advance the twin by at most n_cycles controller cycles; returns the number run.

    Stops early after a cycle in which a fault was raised or a motion ended; with until_idle, also
    once nothing moves. With profiles_done the first cycle's motion phase has already run (a caller
    evaluating CONNECT formulas in Python runs ``advance_profiles`` first). ``plant``: plant.Plant and
    ``geo``: plant.pack_geometry of the machine as built (mechanics, encoders, sensors); ``model`` and
    ``model_geo`` the same records of the controller's robot file (CONNECT, model feed-forward, the
    stop planner); ``work``: new_work().
    """
    ticks = int(glob[TICKS])
    cycle = glob[CYCLE]
    dt = cycle / ticks
    alpha = glob[VEL_ALPHA]
    level = int(glob[LEVEL])
    for a in range(8):
        if axi[a, MOTOR] >= 0:
            work.motor_axis[axi[a, MOTOR]] = a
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
            if axi[work.motor_axis[i], CONNECT_MODE] != CONNECT_NONE:
                pose_connected = True
        model_ff = pose_connected
    slack = int(glob[SLACK_BITS])
    # The sensors are a function of the plant's state at a cycle's end: worked out every cycle only
    # while data collection records one of them, otherwise once, after the last cycle run.
    sensors_every_cycle = False
    if glob[DC_PERIOD] > 0.0:
        for v in range(dc_spec.shape[0]):
            if dc_spec[v, 0] == DC_SENSOR:
                sensors_every_cycle = True
    for c in range(n_cycles):
        for i in range(6):
            work.enabled[i] = axi[work.motor_axis[i], MST] & B.MST_ENABLE != 0
            brake[i] = not work.enabled[i]
        # 1. motion profiles → APOS; 2. CONNECT → RPOS
        if c > 0 or not profiles_done:
            _profiles(axr, axi, tables, glob)
        row = _band_row(axr, axi, pose_axes, glob, work)
        for i in range(6):
            if mot[i, RAMP] != 0.0:
                left = abs(mot[i, RAMP]) - ENABLE_RAMP_RATE * cycle
                mot[i, RAMP] = 0.0 if left <= 0.0 else math.copysign(left, mot[i, RAMP])
        fresh = _connect(axr, axi, model_geo, pose_axes, level, model, work, model_ff, row, mot)
        if model_ff:
            _model_feedforward(axr, pose_axes, model, work, mot, fresh, row)
        # 3. software limits on the motor references
        _detect(PHASE_REFERENCE, axr, axi, mot, glob, work)
        # 4. servo ticks with the plant
        for i in range(6):
            ref_end = axr[work.motor_axis[i], RPOS] * 1e-3
            work.ref_end[i] = ref_end
            work.vff[i] = (ref_end - mot[i, REF_PREV]) / cycle
            work.aff[i] = (work.vff[i] - mot[i, VFF_PREV]) / cycle
        for s in range(ticks):
            _servo_tick(mot, theta, work, (s + 1.0) / ticks, dt, alpha, plant)
            slack = plant_step(theta, theta_dot, brake, body, work.torque, dt, geo, plant, work.forces,
                               work.band_aux, work.accel, work.lin)
        for i in range(6):
            mot[i, REF_PREV] = work.ref_end[i]
            mot[i, VFF_PREV] = work.vff[i]
            mot[i, TORQUE] = work.torque[i]
        glob[SLACK_BITS] = slack
        # 5. feedback, faults; 6. sensors
        _feedback(axr, axi, mot, work)
        _detect(PHASE_FEEDBACK, axr, axi, mot, glob, work)
        _in_position(axr, axi, work)
        if sensors_every_cycle:
            _sensors(body, plant, work, sensors)
        # 7. data collection. The clock is a whole number of cycles times the cycle, the count recovered
        # from the time itself: a float sum of 1 ms steps would drift (2.7e-7 s after an hour).
        glob[TIME] = (math.floor(glob[TIME] / cycle + 0.5) + 1.0) * cycle
        _collect(axr, axi, glob, sensors, dc_spec, dc_buf)
        # 8. fault reaction
        _fault_reaction(axr, axi, tables, glob, model_geo, pose_axes, mot, model, work)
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
    if done > 0 and not sensors_every_cycle:
        _sensors(body, plant, work, sensors)
    glob[CYCLES_DONE] = done
    return done
