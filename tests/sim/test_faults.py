"""Fault reaction of the twin: every fault class raised during a move stops the robot as one, latches
its FAULT bit and MERR code, keeps the band tensions in their limits, ends with the motors disabled on
their brakes, refuses motion until cleared, and recovers after clear_faults() and enable()."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pytest

import hexaband
from hexaband.sim import ControllerError
from hexaband.control import codes as B
from hexaband.sim import engine as E
from hexaband.units import user_from_pose

X_STEP = 0.040          # m: every case runs home → home + 40 mm in x (0.55 s, 100 mm/s cruise)
INJECT_AT = 0.25        # s into the move: at cruise speed
HOLD_S = 0.5            # s recorded after the stop
GENTLE = {"translation_acceleration": 200.0, "translation_jerk": 2000.0}    # the recovery move


def target_of(robot) -> np.ndarray:
    return robot.home_pose + np.array([X_STEP, 0, 0, 0, 0, 0])


def midway_motor_length(band: int) -> Callable:
    """Motor length (mm) of ``band`` halfway between home and the target: a software limit the move crosses."""
    def value(robot) -> float:
        tx = robot.transmission("full")
        return float(0.5 * (tx.motor_lengths(robot.home_pose) + tx.motor_lengths(target_of(robot)))[band - 1] * 1e3)
    return value


@dataclass(frozen=True)
class Case:
    """One fault class: how it is provoked and what must be latched (on the motor axis of ``band``)."""

    kind: str
    band: int                        # band whose axis latches the fault (every band for estop)
    bit: int
    merr: int
    inject: bool = False             # inject_fault(kind, band) INJECT_AT s into the move
    setting: tuple | None = None     # (variable, band, value(robot)) written before the move
    monitor: tuple | None = None     # (engine column FORCE_MIN or FORCE_MAX, N): the twin's detector threshold
    provoked: bool = False           # the fault is a band tension outside its limits

    def __str__(self) -> str:
        return self.kind


# The uninterrupted move (measured): band 1 shortens by 16.2 mm, band 3 lengthens by 9.8 mm, so a
# software limit halfway is crossed about 0.27 s in; |PE| ≤ 2.8 µm, so CERRV = 1.5 µm is crossed in
# the first acceleration phase; band 3's tension falls to 4.1 N (static along the line ≥ 5.69 N), so
# f_min = 5 N is crossed only dynamically, and band 1's rises to 13.1 N (static ≤ 11.38 N), so
# f_max = 12.3 N is too. A move accepted for a robot never slackens or overloads its bands (the
# band-space check of every move, tests/sim/test_safety.py), so these two faults are provoked with
# the twin's detector set stricter than the robot file the move is planned for.
CASES = [
    Case("drive", 2, B.FAULT_DRIVE, B.MERR_DRIVE_FAULT, inject=True),
    Case("encoder", 2, B.FAULT_ENC, B.MERR_ENCODER_FAULT, inject=True),
    Case("left_limit", 4, B.FAULT_LL, B.MERR_LEFT_LIMIT, inject=True),
    Case("right_limit", 5, B.FAULT_RL, B.MERR_RIGHT_LIMIT, inject=True),
    Case("estop", 0, B.FAULT_ES, B.MERR_EMERGENCY_STOP, inject=True),
    Case("software_right_limit", 3, B.FAULT_SRL, B.MERR_SOFT_RIGHT_LIMIT,
         setting=("SRLIMIT", 3, midway_motor_length(3))),
    Case("software_left_limit", 1, B.FAULT_SLL, B.MERR_SOFT_LEFT_LIMIT,
         setting=("SLLIMIT", 1, midway_motor_length(1))),
    Case("critical_position_error", 2, B.FAULT_CPE, B.MERR_CRITICAL_POSITION_ERROR,
         setting=("CERRV", 2, lambda robot: 0.0015)),
    Case("band_slack", 3, B.FAULT_BAND_SLACK, B.MERR_BAND_SLACK, monitor=(E.FORCE_MIN, 5.0), provoked=True),
    Case("band_overload", 1, B.FAULT_BAND_OVERLOAD, B.MERR_BAND_OVERLOAD, monitor=(E.FORCE_MAX, 12.3),
         provoked=True),
]


@dataclass
class Outcome:
    """A faulted move: the live controller and what was captured the moment the robot had stopped."""

    case: Case
    ctl: object
    run: object
    start: np.ndarray               # commanded pose before the move, user units
    goal: np.ndarray                # target, user units
    fault_at: int                   # first sample with a FAULT bit set
    off_at: int                     # first sample with every motor disabled
    faults: list
    restore: Callable[[], None]

    def expected_axes(self) -> set[int]:
        robot = self.ctl.robot
        return set(int(a) for a in robot.axes) if self.case.kind == "estop" else {int(robot.axes[self.case.band - 1])}


@pytest.fixture(scope="module", params=CASES, ids=str)
def faulted(request, robot, record_run):
    """The x move interrupted by one fault class, HOLD_S recorded after the stop (one run per case)."""
    case: Case = request.param
    rb = robot
    ctl = hexaband.connect("sim", robot=rb)
    ctl.enable()
    ctl.home()
    ctl.sleep(0.2)
    restore = lambda: None
    if case.setting:
        name, band, value = case.setting
        axis = int(rb.axes[band - 1])
        original = ctl.variable(name, axis)
        ctl.set_variable(name, axis, value(rb))
        restore = lambda: ctl.set_variable(name, axis, original)
    if case.monitor:
        column, value = case.monitor
        original_threshold = float(ctl.mot[case.band - 1, column])
        ctl.mot[case.band - 1, column] = value

        def restore() -> None:
            ctl.mot[case.band - 1, column] = original_threshold
    start = user_from_pose(ctl.state().pose_command)
    target = target_of(rb)

    def move(c):
        c.move_to(target)
        if case.inject:
            c.sleep(INJECT_AT)
            c.inject_fault(case.kind, case.band if case.kind != "estop" else None)
        c.wait()

    run = record_run(ctl, move, HOLD_S)
    fault = np.any(run.motors("FAULT") != 0, axis=0)
    enabled = (run.motors("MST").astype(np.int64) & B.MST_ENABLE) != 0
    off = ~np.any(enabled, axis=0)
    if case.bit & E.KILL_RESPONSE_BITS:
        # A limit fault's default response kills the motion and keeps the motors enabled.
        assert fault.any() and np.all(enabled[:, -1]), f"{case}: no fault was raised or the motors were disabled"
        off = np.zeros_like(fault)
        off[-1] = True            # "off_at": the end of the run, the motors still enabled
    assert fault.any() and off.any(), f"{case}: no fault was raised or the motors stayed enabled"
    outcome = Outcome(case, ctl, run, start, user_from_pose(target), int(np.argmax(fault)), int(np.argmax(off)),
                      list(ctl.faults), restore)
    yield outcome
    ctl.close()


def test_fault_is_latched_with_its_bit_and_code(faulted):
    """The fault's FAULT bit and MERR code are latched on the axis of its band (on all six motor axes
    for the emergency stop) and on no other axis. Measured: an encoder fault also latches CPE on the
    same axis (its frozen FPOS makes PE grow) with MERR staying the first cause, 5018."""
    expected = faulted.expected_axes()
    assert {f.axis for f in faulted.faults} == expected, faulted.faults
    name = B.FAULT_NAMES[faulted.case.bit]
    for f in faulted.faults:
        assert name in f.names and f.code == faulted.case.merr, f
        assert f.text == B.MERR_TEXT[faulted.case.merr]
    for a in expected:
        assert int(faulted.run.data[f"FAULT({a})"][-1]) & faulted.case.bit


def test_all_motors_stop_together_along_the_path(faulted):
    """After the fault the six motors stop as one: every pose axis's MOVE bit falls in the same cycle
    and every motor is disabled in the same cycle, at most 3 cycles later; each motor's reference
    stops changing in the same cycle (3 allowed); the drives hold until every motor stands still
    (|FVEL| ≤ STANDSTILL_VEL, at most SETTLE_MAX), so at the disabling every motor is in position
    (|PE| ≤ TARGRAD) and still; the command stays on the straight line of the move and never runs
    backwards.

    Measured: the stop takes 134 ms from cruise (injected faults at 0.25 s; 131–133 ms for the
    software limits, crossed 268–286 ms into the move), 4 ms for the CPE raised 10 ms into the move,
    25–28 ms for the slack and overload faults raised 38–40 ms into the move; the references of all
    motors stop in the same cycle, the motors are disabled 2 cycles after the last MOVE cycle;
    largest distance of the command from the line 8e-14 mm. Without the hold the short stops from
    the acceleration phase disabled the motors at |FVEL| up to 1.6 mm/s, and the brakes made the
    platform sway by 31 µm.
    """
    run, k_fault, k_off = faulted.run, faulted.fault_at, faulted.off_at
    moving = (run.motors("MST").astype(np.int64) & B.MST_MOVE) != 0
    last_move = [int(np.flatnonzero(m)[-1]) for m in moving]
    assert len(set(last_move)) == 1, f"last cycle with MOVE per motor axis: {last_move}"
    enabled = (run.motors("MST").astype(np.int64) & B.MST_ENABLE) != 0
    first_off = [int(np.argmax(~e)) for e in enabled]
    if faulted.case.bit & E.KILL_RESPONSE_BITS:
        assert enabled.all(), "a limit fault's response keeps the motors enabled"
    else:
        assert len(set(first_off)) == 1 and not enabled[:, k_off:].any(), f"disabled at samples {first_off}"
    settle = int(round(E.SETTLE_MAX / faulted.ctl.cycle_time))
    assert k_fault <= last_move[0] < k_off, (k_fault, last_move[0], k_off)
    if not faulted.case.bit & E.KILL_RESPONSE_BITS:       # disabled within the settling time
        assert k_off <= last_move[0] + settle + 3, (k_fault, last_move[0], k_off)

    step = np.abs(np.diff(run.motors("RPOS"), axis=1))
    still_after = [int(np.flatnonzero(s > 1e-3 * s.max())[-1]) for s in step]
    assert max(still_after) - min(still_after) <= 3, f"last cycle of reference motion per motor: {still_after}"
    # An encoder fault freezes the axis's reported FPOS and FVEL: judge the other five there.
    judged = np.arange(6) != (faulted.case.band - 1 if faulted.case.kind == "encoder" else -1)
    speed = np.abs(run.motors("FVEL")[judged, k_off - 1])
    assert np.all(speed <= E.STANDSTILL_VEL), f"|FVEL| {speed} mm/s at disabling"
    error = np.abs(run.motors("PE")[judged, k_off - 1])
    targrad = np.array([faulted.ctl.variable("TARGRAD", a) for a in faulted.ctl.robot.axes])[judged]
    assert np.all(error <= targrad), f"|PE| {error * 1e3} µm at disabling"

    command = run.pose_command()
    travel = faulted.goal - faulted.start
    fraction = (command - faulted.start) @ travel / (travel @ travel)
    assert np.abs(command - faulted.start - fraction[:, None] * travel).max() < 1e-9, "the stop left the path"
    assert np.diff(fraction).min() >= -1e-12, "the command ran backwards during the stop"
    assert fraction[-1] < 1.0, "the faulted move reached its target: no stop happened"


def test_band_tensions_stay_in_limits_during_the_stop(faulted):
    """From the fault to the disabling every band's tension stays inside [f_min, f_max].

    For a provoked slack or overload fault the offending band is already outside its limit when the
    fault latches (the fault is that very crossing); the stop cannot undo it at once, but it must not
    drive the band further out: the tension may overshoot the value it had at the fault by at most
    0.3 N (measured 0.083 N for slack, 4.950 → 4.867 N against f_min 5 N; 0.059 N for overload,
    12.303 → 12.362 N against f_max 12.3 N: the platform's lag behind the stop) and is back inside
    the limits when the robot stands. The other bands stay inside their limits. Measured tensions
    during the stops: 5.8–12.9 N from cruise, 2.8–17.0 N for the stops from the acceleration phase
    (limits 1–300 N).
    """
    run, k_fault, k_off = faulted.run, faulted.fault_at, faulted.off_at
    limits = faulted.ctl.mot[:, [E.FORCE_MIN, E.FORCE_MAX]]     # the detector's thresholds
    forces = run.forces()[:, k_fault:k_off + 1]
    others = np.ones(6, dtype=bool)
    if faulted.case.provoked:
        i = faulted.case.band - 1
        others[i] = False
        at_fault, band = forces[i, 0], forces[i]
        if faulted.case.kind == "band_slack":
            assert at_fault < limits[i, 0]
            assert band.min() >= at_fault - 0.3, f"band {i + 1} fell from {at_fault:.2f} N to {band.min():.2f} N"
        else:
            assert at_fault > limits[i, 1]
            assert band.max() <= at_fault + 0.3, f"band {i + 1} rose from {at_fault:.2f} N to {band.max():.2f} N"
        assert limits[i, 0] < band[-1] < limits[i, 1], f"band {i + 1} at {band[-1]:.2f} N when stopped"
    lo, hi = limits[others, 0:1], limits[others, 1:2]
    inside = (forces[others] > lo) & (forces[others] < hi)
    assert inside.all(), (forces[others].min(axis=1), forces[others].max(axis=1))


def test_motors_end_disabled_on_their_brakes_and_the_platform_holds(faulted):
    """Once stopped every motor is disabled with its brake applied, and over the HOLD_S = 0.5 s that
    follow the platform stays where it stopped: no drop, only the sway of braking.

    Measured: after stops from cruise drift ≤ 5.1 µm in x, 0.23 µm in z, 11.5 µrad in pitch; after the
    short stops from the acceleration phase (CPE, slack, overload), whose motors are still moving at
    ≤ 1.6 mm/s when the brakes close, ≤ 30.6 µm in x, 0.43 µm in z and 67.4 µrad in pitch.
    """
    if faulted.case.bit & E.KILL_RESPONSE_BITS:
        pytest.skip("a limit fault keeps the motors enabled and lets them move back (test_replay_tech80.py)")
    ctl, run, k_off = faulted.ctl, faulted.run, faulted.off_at
    assert not ctl.enabled.any() and ctl.brake.all()
    assert run.time[-1] - run.time[k_off] >= HOLD_S - 0.01
    pose = run.pose_true()[k_off:]
    drift = np.abs(pose - pose[0]).max(axis=0)
    assert drift[2] < 5e-6, f"the platform dropped {drift[2] * 1e6:.2f} µm"
    assert drift[:3].max() < 50e-6 and drift[3:].max() < 100e-6, f"drift {drift * 1e6} µm, µrad"


def test_latched_fault_refuses_motion_until_cleared(faulted, snapshot):
    """While the fault is latched move_to and enable() raise ControllerError ?3254 and change nothing;
    after restoring the provoking setting, clear_faults() and enable(), a gentle move home completes
    without a fault and ends on home (measured 13.6 µm from it: the bands' sag in z)."""
    if faulted.case.bit & E.KILL_RESPONSE_BITS:
        pytest.skip("a limit fault keeps the motors enabled and lets them move back (test_replay_tech80.py)")
    ctl = faulted.ctl
    robot = ctl.robot
    before = snapshot(ctl)
    for command in (lambda: ctl.move_to(robot.home_pose), ctl.enable):
        with pytest.raises(ControllerError) as refused:
            command()
        assert refused.value.code == B.MOTOR_DISABLED
        assert "faults latched" in str(refused.value) and B.FAULT_NAMES[faulted.case.bit] in str(refused.value)
    assert before.changed(ctl) == []

    faulted.restore()
    ctl.clear_faults()
    assert ctl.faults == []
    ctl.enable()
    ctl.move_to(robot.home_pose, limits=GENTLE)
    ctl.wait()
    ctl.sleep(0.2)
    s = ctl.state()
    assert not s.faults, s.faults
    assert s.enabled.all()
    assert np.allclose(s.pose_command, robot.home_pose, rtol=0, atol=1e-12)
    assert np.abs(s.pose_true[:3] - robot.home_pose[:3]).max() < 30e-6


def test_disable_applies_the_brakes_and_the_platform_holds(enabled_ctl, record_run):
    """disable() at rest after a move: all motors lose ENABLE at once, their brakes close, and over
    1 s the platform stays put. Measured drift: 1.09 µm in x, 0.07 µm in z, 2.5 µrad in pitch (the
    drives' holding torque hands over to the brakes)."""
    ctl = enabled_ctl
    ctl.move_to(target_of(ctl.robot))
    ctl.wait()
    ctl.sleep(0.2)
    run = record_run(ctl, lambda c: c.disable(), 1.0)
    assert not ctl.enabled.any() and ctl.brake.all()
    assert not np.any(run.motors("MST").astype(np.int64) & B.MST_ENABLE)
    drift = np.abs(run.pose_true() - run.pose_true()[0]).max(axis=0)
    assert drift[:3].max() < 3e-6 and drift[3:].max() < 8e-6, f"drift {drift * 1e6} µm, µrad"
    assert not ctl.faults


@pytest.mark.parametrize("stop_at", [
    pytest.param(0.25, id="cruise"),
    pytest.param(0.05, id="accelerating"),
])
def test_emergency_stop_does_not_slacken_a_band_the_move_keeps_taut(robot_variant, record_run, stop_at):
    """Band 1 with f_min = 5 N: the uninterrupted x move keeps it at ≥ 7.31 N and its static tension
    along the line is ≥ 9.1 N. An emergency stop must not slacken it — the stop's duration T is
    planned so that the tensions at its peak deceleration (π/2T)·v stay inside the limits with a
    margin (README "Safety"; engine._start_stop) — so band 1 stays above 5 N, the only latched fault
    is ES, and the commanded deceleration does not exceed the planned peak (π/2T)·v_plan (5 %
    allowed), v_plan the fastest path velocity the stop can reach: at most the axis's VEL.

    A stop that begins while the profile still accelerates meets faster path velocities ahead of
    the cursor; planning T from the velocity at the stop's start alone gave, from 50 ms into the
    move, T = 76.6 ms and a commanded peak of 1201 mm/s², 2.3 times the planned 513 mm/s², and
    band 1 fell to 4.51 N. Measured now: from cruise T = 235 ms, peak 669 mm/s², band 1 ≥ 8.09 N;
    from 50 ms into the move T = 294 ms, peak 534 mm/s², band 1 ≥ 7.56 N; only ES latches.
    """
    robot = robot_variant(1, force=[5.0, 300.0])
    plan = {}

    def stop(c):
        c.move_to(target_of(robot))
        c.sleep(stop_at)
        plan["speed"] = float(c.axr[0, E.RVEL])      # mm/s: X, the only moving pose axis
        c.inject_fault("estop")
        c.sleep(c.cycle_time)
        plan["duration"] = float(c.glob[E.STOP_DURATION])
        # The fastest X velocity of the interrupted profile within the stop's reach (T/2 of path time).
        cursor, reach = int(c.axr[0, E.CURSOR]), int(0.5 * plan["duration"] / c.cycle_time) + 2
        plan["fastest"] = float(np.abs(c.tables[0, 1, cursor:cursor + reach + 1]).max())
        c.wait()

    with hexaband.connect("sim", robot=robot) as ctl:
        ctl.enable()
        ctl.home()
        ctl.sleep(0.2)
        run = record_run(ctl, stop, 0.1)
        faults = ctl.faults
    lowest = run.forces()[0].min()
    planned_peak = 0.5 * np.pi / plan["duration"] * max(plan["speed"], plan["fastest"])
    commanded_peak = -np.diff(run.pose_command()[:, 0], 2).min() / ctl.cycle_time**2
    assert all(f.names == ["ES"] for f in faults), faults
    assert lowest > robot.force_limits[0, 0], f"band 1 fell to {lowest:.2f} N"
    assert commanded_peak <= 1.05 * planned_peak, \
        f"peak deceleration {commanded_peak:.0f} mm/s², planned {planned_peak:.0f} mm/s²"
