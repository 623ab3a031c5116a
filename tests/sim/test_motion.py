"""Pose motion of the twin: a straight move along x, the settled pose against a derived bound,
synchronised multi-axis moves, large rotations, HALT along the path and refused unreachable targets."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.errors import InputError, UnreachablePoseError
from hexaband.robot.reachability import static_band_forces
from hexaband.robot.rotation import rate_map
from hexaband.control import codes as B
from hexaband.sim.plan_cache import arrays_in
from hexaband.units import user_from_pose

X_STEP = 0.040              # m, the move along x
SETTLE_S = 0.5              # s of rest after a move before the settled pose is judged
PE_COUNTS_AT_REST = 10      # encoder counts the servo is allowed to sit off its reference at rest


def offset(robot, dx=0.0, dy=0.0, dz=0.0, a=0.0, b=0.0, c=0.0) -> np.ndarray:
    """The home pose plus translations (m) and rotations (deg)."""
    return robot.home_pose + np.array([dx, dy, dz, *np.radians([a, b, c])])


def pose_jacobian(robot, pose) -> np.ndarray:
    """d(motor length)/d(pose) of the full transmission (6×6), pose rates [ẋ ẏ ż ȧ ḃ ċ] in m/s and rad/s."""
    J = robot.transmission("full").jacobian(pose).copy()
    J[:, 3:] = J[:, 3:] @ rate_map(pose[3:])
    return J


@pytest.fixture
def homed_ctl(enabled_ctl):
    """An enabled twin after home(): the command is exactly the home pose, the platform at rest on it."""
    enabled_ctl.home()
    enabled_ctl.sleep(0.05)
    assert not enabled_ctl.faults
    return enabled_ctl


def test_x_move_moves_the_platform_along_x_only(homed_ctl, robot, record_run):
    """move_to(home + 40 mm in x), 0.55 s, then 0.35 s of rest: the true platform pose leaves y, z and
    its angles where they were and x ends on the target.

    Measured (from the homed pose, over the move and the rest): |Δy| ≤ 0.27 µm, |Δz| ≤ 1.7 µm (the
    bands' elastic sag at the target differs from the one at home), largest angle change 52.5 µrad
    (pitch b: 37 µrad of it is the sag at the target, the rest the acceleration phases). x never
    passes the target (closest 11.4 µm short), steps back by at most 0.46 µm in a cycle and ends
    11.8 µm short of it, which is the sag in x at the target (see the next test); the commanded X
    ends exactly on 40 mm and Y Z A B C stay put (ruckig's round-off, 1e-13 mm).
    """
    ctl = homed_ctl
    start = ctl.state().pose_true
    target = offset(robot, dx=X_STEP)
    run = record_run(ctl, lambda c: c.move_to(target), 0.9)
    pose = run.pose_true()
    change = pose - start
    assert np.abs(change[:, 1]).max() < 3e-6, f"y moved {np.abs(change[:, 1]).max() * 1e6:.2f} µm"
    assert np.abs(change[:, 2]).max() < 10e-6, f"z moved {np.abs(change[:, 2]).max() * 1e6:.2f} µm"
    tilt = np.abs(change[:, 3:]).max()
    assert tilt < 100e-6, f"the platform turned by {tilt * 1e6:.1f} µrad"
    assert pose[:, 0].max() <= target[0] + 2e-6, "x overshoots the target"
    assert np.diff(pose[:, 0]).min() > -2e-6, "x runs backwards during the move"
    assert abs(pose[-1, 0] - target[0]) < 25e-6, f"x ends {(pose[-1, 0] - target[0]) * 1e6:.1f} µm off"
    command = run.pose_command()
    assert command[-1, 0] == pytest.approx(target[0] * 1e3, abs=1e-9)
    assert np.ptp(command[:, 1:], axis=0).max() < 1e-9, "an axis other than X was commanded to move"
    assert not ctl.faults and not ctl.moving


def test_settled_pose_matches_command_within_derived_bound(homed_ctl, robot):
    """0.5 s after a move to home + (0, 30, 20) mm, (5.7°, 0, 2.9°), the feedback and the true pose
    lie within bounds derived from the encoder resolution and the band stretch under gravity.

    Derivation. A motor length error Δm maps to a pose error J⁻¹·Δm, J = ∂m/∂pose of the full
    transmission at the commanded pose (angular columns through the Euler rate map), so a bound
    |Δm_i| ≤ e_i bounds pose coordinate k by Σ_i |J⁻¹|_ki·e_i.

    * Encoders: the feedback pose is the forward kinematics of FPOS, quantised to q = 2π·r_nom /
      (belt·counts_per_rev) = 52.3 nm of motor length per count, and the servo holds FPOS within
      |PE| ≤ N counts of RPOS = m(command) (N = 10 allowed, measured ≤ 6 after 0.5 s: the drum's
      stiction leaves a creep). So |fb − cmd|_k ≤ Σ|J⁻¹|_ki·N·q_i (2.1 µm in x and y, 0.58 µm in
      z, 11 µrad in a), and to first order fb − cmd = −J⁻¹·PE. Measured: |PE| ≤ 4.3 counts, largest
      |fb − cmd| 0.23 µm and 1.32 µrad, equal to −J⁻¹·PE within 1e-13.
    * Stretch: the encoders measure the drum, not the band. Each band carries its static tension
      f_i (static_band_forces at the command) and stretches by δ_i = f_i / k_i, k_i = E·A / l_i
      (l_i its free length); with the drum's paid-out band per radian r + t·φ/2π against the
      nominal radius that defines motor length, the motor-length equivalent is
      δ'_i = δ_i·r_nom/(r + t·φ/2π) (8.3–15.8 µm here). So the true pose is cmd + J⁻¹·(δ' − PE)
      (the platform hangs lower: measured −14.1 µm in z, −38.5 µrad in a, 18.6 µrad in c), bounded
      by Σ|J⁻¹|_ki·(δ'_i + N·q_i) (14.6 µm in z, 265 µrad in a). Measured difference to the
      prediction: ≤ 0.03 µm and 0.07 µrad (asserted: 5 % + 0.5 µm).

    The measured band tensions equal the static ones within 0.01 N (measured 0.004 N).
    """
    ctl = homed_ctl
    target = offset(robot, dy=0.03, dz=0.02, a=np.degrees(0.1), c=np.degrees(0.05))
    ctl.move_to(target)
    ctl.wait()
    ctl.sleep(SETTLE_S)
    s = ctl.state()
    assert np.allclose(s.pose_command, target, rtol=0, atol=1e-12)

    tx = robot.transmission("full")
    q = tx.metres_per_count
    pe = s.following_error                                   # m, RPOS − FPOS
    assert np.all(np.abs(pe) <= PE_COUNTS_AT_REST * q), f"|PE| = {np.abs(pe / q).max():.1f} counts at rest"
    J_inv = np.linalg.inv(pose_jacobian(robot, s.pose_command))
    spread = np.abs(J_inv)

    encoder_bound = spread @ (PE_COUNTS_AT_REST * q) + spread @ np.full(6, 1e-10)   # + forward-kinematics tolerance
    feedback_error = s.pose_feedback - s.pose_command
    assert np.all(np.abs(feedback_error) <= encoder_bound), (feedback_error, encoder_bound)
    assert np.allclose(feedback_error, -J_inv @ pe, rtol=0, atol=0.01 * np.abs(feedback_error).max() + 1e-12)

    bands = tx.bands(s.pose_command)
    tension = static_band_forces(robot, s.pose_command, bands.direction, bands.joint)
    assert np.allclose(s.band_force, tension, rtol=0, atol=0.01), (s.band_force, tension)
    stiffness = robot.youngs_modulus * robot.width * robot.thickness / bands.free_length    # N/m
    slope = bands.radius + robot.thickness * bands.wrap_angle / (2 * np.pi)
    stretch = tension / stiffness * robot.nominal_radius / slope                          # m of motor length
    true_error = s.pose_true - s.pose_command
    true_bound = encoder_bound + spread @ stretch
    assert np.all(np.abs(true_error) <= true_bound), (true_error, true_bound)
    predicted = J_inv @ (stretch - pe)
    mismatch = np.abs(true_error - predicted)
    assert np.all(mismatch <= 0.05 * np.abs(predicted) + 0.5e-6), (true_error, predicted)


def test_multi_axis_move_is_synchronised(homed_ctl, robot, record_run):
    """move_to(home + 30 mm in x, 20 mm in z, 8° about x): X, Z and C leave their start in the same
    cycle, keep the same fraction of their travel in every cycle (phase synchronisation, so the
    command runs on the straight line in pose space) and arrive in the same cycle; Y, A and B do
    not move; the MOVE bits of all six pose axes rise and fall together.

    Measured: all three start in the first recorded cycle and arrive in the same cycle, 0.549 s
    later (duration 0.55 s); largest difference of the travelled fractions 5e-15; 0.2 s after the
    end the true pose is within 13.7 µm and 22.9 µrad of the target (the bands' sag).
    """
    ctl = homed_ctl
    target = offset(robot, dx=0.03, dz=0.02, c=8.0)
    start = user_from_pose(ctl.state().pose_command)
    goal = user_from_pose(target)
    durations = []
    run = record_run(ctl, lambda c: durations.append(c.move_to(target)), 0.8)
    command = run.pose_command()
    moving, still = [0, 2, 5], [1, 3, 4]
    fraction = (command[:, moving] - start[moving]) / (goal[moving] - start[moving])
    assert np.abs(fraction - fraction[:, :1]).max() < 1e-9, "the axes are not phase-synchronised"
    departs = [int(np.argmax(np.abs(f) > 1e-12)) for f in fraction.T]
    arrives = [int(np.argmax(np.abs(f - 1.0) < 1e-12)) for f in fraction.T]
    assert len(set(departs)) == 1, f"first cycle of motion per axis: {departs}"
    assert max(arrives) - min(arrives) <= 1, f"arrival cycle per axis: {arrives}"
    assert run.time[arrives[0]] - run.time[0] == pytest.approx(durations[0], abs=2e-3)
    assert np.abs(command[:, still] - start[still]).max() < 1e-9, "an axis that should stand still moved"
    moves = np.stack([(run.data[f"MST({a})"].astype(np.int64) & B.MST_MOVE) != 0 for a in B.POSE_AXES])
    assert np.all(moves == moves[0]), "the pose axes' MOVE bits do not rise and fall together"
    error = ctl.state().pose_true - target
    assert np.abs(error[:3]).max() < 30e-6 and np.abs(error[3:]).max() < 100e-6, error
    assert not ctl.faults


@pytest.mark.parametrize("angle", [0, 1, 2], ids=["a", "b", "c"])
@pytest.mark.parametrize("sign", [1, -1], ids=["+20deg", "-20deg"])
def test_large_rotation_completes_within_force_limits(enabled_ctl, robot, record_run, angle, sign):
    """A 20° rotation about one axis from home (1.15 s at 20 °/s) ends without a fault, every band's
    tension stays inside [f_min, f_max] throughout and the platform ends on the rotation.

    Measured over the six rotations: tensions 3.34–14.63 N (limits 1–300 N: the static tension of
    the least loaded bands falls to 3.4 N at ±20° about z), final error of the rotated angle
    ≤ 0.0092° (the elastic twist of the bands), other angles ≤ 0.0011°, |PE| ≤ 2.5 µm.
    """
    ctl = enabled_ctl
    target = robot.home_pose.copy()
    target[3 + angle] = sign * np.radians(20.0)
    run = record_run(ctl, lambda c: (c.move_to(target), c.wait()), 0.2)
    assert not ctl.faults, ctl.faults
    forces = run.forces()
    lo, hi = robot.force_limits[:, 0:1], robot.force_limits[:, 1:2]
    assert np.all(forces > lo) and np.all(forces < hi), (forces.min(axis=1), forces.max(axis=1))
    error = np.degrees(ctl.state().pose_true[3:] - target[3:])
    assert abs(error[angle]) < 0.03, f"rotated angle off by {error[angle]:.4f}°"
    assert np.abs(np.delete(error, angle)).max() < 0.01, f"other angles off by {error}°"
    assert np.abs(run.motors("PE")).max() < 0.01, "following error above 10 µm"


def test_halt_stops_on_the_line_and_keeps_motors_enabled(homed_ctl, robot, record_run):
    """halt() 0.2 s into the 40 mm x move (at 100 mm/s): the command decelerates along the straight
    line to the target with at most DEC, stops short of the target without reversing, the motors
    stay enabled without faults, and a new move_to afterwards reaches the target.

    Measured: the command stops at 51.0 % of the way (20.4 mm); its peak acceleration over the run
    is 1000.0 mm/s², which is ACC and DEC: the halt's deceleration (π/2)·v/T peaks at exactly DEC,
    so T = (π/2)·v/DEC is DEC's and not the tension bound here; the true pose stays within 1.7 µm in
    y and z and 52.5 µrad in angle of its start.
    """
    ctl = homed_ctl
    start = user_from_pose(ctl.state().pose_command)
    start_true = ctl.state().pose_true
    target = offset(robot, dx=X_STEP)
    goal = user_from_pose(target)

    def halt_midway(c):
        c.move_to(target)
        c.sleep(0.2)
        c.halt()
        c.wait()

    run = record_run(ctl, halt_midway, 0.3)
    command = run.pose_command()
    travel = goal - start
    fraction = (command - start) @ travel / (travel @ travel)
    off_line = command - start - fraction[:, None] * travel
    assert np.abs(off_line).max() < 1e-9, "the halted command left the straight line"
    assert np.diff(fraction).min() >= -1e-12, "the command reversed during the halt"
    assert 0.3 < fraction[-1] < 0.95, f"stopped at {fraction[-1]:.1%} of the way"
    acceleration = np.diff(command[:, 0], 2) / ctl.cycle_time**2          # mm/s²
    limit = max(ctl.variable("ACC", "X"), ctl.variable("DEC", "X"))
    assert np.abs(acceleration).max() <= 1.01 * limit, f"peak |acceleration| {np.abs(acceleration).max():.0f} mm/s²"
    assert np.all((ctl.state().enabled)), "halt() disabled motors"
    mst = run.motors("MST").astype(np.int64)
    assert np.all(mst & B.MST_ENABLE), "a motor was disabled during the halt"
    assert not ctl.faults and not ctl.moving
    deviation = run.pose_true() - start_true
    assert np.abs(deviation[:, 1:3]).max() < 10e-6 and np.abs(deviation[:, 3:]).max() < 100e-6

    ctl.move_to(target)
    ctl.wait()
    ctl.sleep(0.2)
    s = ctl.state()
    assert np.allclose(s.pose_command, target, rtol=0, atol=1e-12)
    assert abs(s.pose_true[0] - target[0]) < 25e-6
    assert not ctl.faults


# A target that is reachable on its own but whose straight line from a reachable start is not:
# the static tension of band 4 dips to 0.98 N (f_min 1 N) about 68 % of the way.
LINE_START = np.array([-0.02, 0.01, -0.61, 0.11, -0.34, 0.09])
LINE_TARGET = np.array([0.07, -0.06, -0.55, 0.16, 0.05, 0.36])


@pytest.mark.parametrize("move, reason, detail", [
    (dict(dx=0.3), "band_force", "static tension -20.33 N, allowed [1, 300] N"),
    (dict(dz=-0.7), "free_length", "is 1318.14 mm, allowed [300.00, 1200.00] mm"),
    (dict(c=60.0), "ball_cone", "deg off its ball-joint axis, allowed 45.00 deg"),
], ids=["x+300mm", "z-700mm", "c+60deg"])
def test_unreachable_target_is_refused_before_anything_moves(enabled_ctl, robot, snapshot, move, reason, detail):
    """move_to of an unreachable target raises UnreachablePoseError whose reasons name the broken
    constraint with its value, and leaves every state array of the twin as it was; 0.1 s later
    APOS and RPOS of all axes are still bit for bit the same."""
    refused = refuse_without_motion(enabled_ctl, snapshot, offset(robot, **move), reason)
    assert "is not reachable" in str(refused)
    assert any(detail in r for r in refused.reasons), refused.reasons


def test_target_whose_line_leaves_the_workspace_is_refused(enabled_ctl, robot, snapshot):
    """From a reachable start (reached first), a reachable target whose straight line crosses a pose
    where band 4's static tension is 0.98 N < f_min is refused naming the line and band_force."""
    ctl = enabled_ctl
    assert robot.check(LINE_TARGET).ok
    assert not np.all(robot.check(LINE_START + np.linspace(0, 1, 41)[:, None] * (LINE_TARGET - LINE_START)).ok)
    ctl.move_to(LINE_START)
    ctl.wait()
    assert not ctl.faults, ctl.faults
    refused = refuse_without_motion(ctl, snapshot, LINE_TARGET, "band_force")
    assert "the straight line leaves the workspace at 68% of the way" in str(refused)
    assert any("band 4 static tension 0.98" in r for r in refused.reasons), refused.reasons


def test_bad_limits_are_named_as_bad_input_even_for_an_unreachable_target(enabled_ctl, robot, snapshot):
    """move_to with a limit that is not a positive number raises InputError naming the limit and its
    value before the target's geometry is looked at; nothing moves."""
    before = snapshot(enabled_ctl)
    with pytest.raises(InputError, match="translation_velocity = -5.0"):
        enabled_ctl.move_to(offset(robot, dz=-0.7), limits={"translation_velocity": -5.0})
    before.assert_nothing_moves(enabled_ctl, 0.1)


def refuse_without_motion(ctl, snapshot, pose, reason) -> UnreachablePoseError:
    """move_to(pose) raises UnreachablePoseError naming ``reason``; nothing changes, nothing moves."""
    before = snapshot(ctl)
    with pytest.raises(UnreachablePoseError) as refused:
        ctl.move_to(pose)
    assert any(r.startswith(reason + ":") for r in refused.value.reasons), refused.value.reasons
    before.assert_nothing_moves(ctl, 0.1)
    return refused.value


def test_a_short_move_back_to_home_is_planned(enabled_ctl):
    """5 mm out and back: ruckig 0.19 throws on the way back planned in absolute user units
    (5.000000000000002 mm → 0); the twin plans relative to the start and gets there."""
    ctl = enabled_ctl
    home = ctl.robot.home_pose
    ctl.move_to(home + np.array([0.005, 0, 0, 0, 0, 0]))
    ctl.wait()
    ctl.move_to(home)
    ctl.wait()
    assert ctl.read("X_APOS") == 0.0 and not ctl.faults


def test_a_move_asked_again_runs_the_plan_checked_the_first_time(enabled_ctl, robot):
    """A PTP asked again from the same start with the same limits loads, bit for bit, the profile
    planned and checked the first time (kept read-only); other limits plan afresh; a refused move
    is refused again with its reasons, nothing kept for it."""
    from hexaband.sim import engine as E

    ctl = enabled_ctl
    target, home = offset(robot, dx=0.03, c=5.0), ctl.axr[list(B.POSE_AXES), E.APOS].copy()
    first = ctl.move_to(target)
    n = int(ctl.axi[B.POSE_AXES[0], E.TABLE_LEN])
    loaded = ctl.tables[list(B.POSE_AXES), :, :n].copy()
    ctl.wait()
    ctl.move_axes(list(B.POSE_AXES), list(home))
    ctl.wait()
    kept = len(ctl._plans)
    assert ctl.move_to(target) == first
    assert np.array_equal(ctl.tables[list(B.POSE_AXES), :, :n], loaded)
    assert len(ctl._plans) == kept
    ctl.wait()
    ctl.move_axes(list(B.POSE_AXES), list(home))
    ctl.wait()
    slower = ctl.move_to(target, limits={"translation_velocity": 20.0})
    assert slower > first
    ctl.wait()
    arrays = [a for plan in ctl._plans.values() for a in arrays_in(plan)]
    assert arrays and not any(a.flags.writeable for a in arrays)
    for _ in range(2):
        with pytest.raises(UnreachablePoseError, match="is not reachable"):
            ctl.move_to(offset(robot, dx=0.3))
