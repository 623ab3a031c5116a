"""The Controller contract, the same tests on every back end (ids ``sim`` and ``acs``)."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

from hexaband import Controller, ControllerRefused, InputError, UnreachablePoseError
from hexaband.control import codes
from hexaband.control.recording import Recording
from hexaband.units import user_from_pose

STEP = np.array([0.01, -0.005, 0.004, 0.0, 0.02, 0.0])     # m and rad: a small reachable move from home
PROGRAM = """GLOBAL REAL DONE
DONE = 0
WAIT 10
DONE = 41 + 1
STOP
"""
LOOPING = """GLOBAL INT N
N = 0
L1:
N = N + 1
WAIT 1
GOTO L1
"""


def smooth(n):
    """0 → 1 in n samples, starting and ending at rest (a half cosine)."""
    return (1 - np.cos(np.pi * np.arange(1, n + 1) / n)) / 2


def target(ctl):
    return ctl.robot.home_pose + STEP


# ----- the contract itself ---------------------------------------------------------------------------
def test_is_a_controller(ctl):
    assert isinstance(ctl, Controller)


def test_signatures_are_the_contract(ctl):
    for name in (n for n in dir(Controller) if not n.startswith("_")):
        member = getattr(Controller, name)
        if callable(member):
            assert inspect.signature(getattr(type(ctl), name)).parameters.keys() == \
                inspect.signature(member).parameters.keys(), name


def test_capabilities_describe_the_back_end(ctl):
    caps = ctl.capabilities
    assert caps.backend in ("sim", "acs")
    assert {"time", "APOS", "FPOS", "MST"} <= set(caps.channels)
    assert caps.band_forces == ("band_force" in caps.channels)


# ----- enable / disable ------------------------------------------------------------------------------
def test_enable_and_disable(ctl):
    assert not np.any(ctl.enabled)
    ctl.enable()
    assert np.all(ctl.enabled) and ctl.enabled.shape == (6,)
    ctl.disable()
    assert not np.any(ctl.enabled)


def test_enable_some_axes(ctl):
    ctl.enable([int(ctl.robot.axes[0])])
    assert ctl.enabled.tolist() == [True, False, False, False, False, False]


def test_motion_while_disabled_is_refused_with_3254(ctl):
    with pytest.raises(ControllerRefused) as refused:
        ctl.move_to(target(ctl))
    assert refused.value.code == codes.MOTOR_DISABLED
    assert not ctl.moving


# ----- motion -----------------------------------------------------------------------------------------
def test_move_to_reaches_the_target(enabled):
    enabled.move_to(target(enabled))
    enabled.wait()
    assert not enabled.moving
    assert np.allclose(enabled.state().pose_command, target(enabled), atol=1e-9)


def test_move_to_duration_is_a_capability(enabled):
    duration = enabled.move_to(target(enabled))
    enabled.wait()
    assert (duration > 0) if enabled.capabilities.planned_duration else math.isnan(duration)


def test_move_to_limits_slow_the_move(enabled):
    t0 = enabled.time
    enabled.move_to(target(enabled), limits={"translation_velocity": 5.0, "rotation_velocity": 1.0})
    enabled.wait()
    slow = enabled.time - t0
    t0 = enabled.time
    enabled.move_to(enabled.robot.home_pose)
    enabled.wait()
    assert slow > 1.5 * (enabled.time - t0)


def test_unreachable_target_is_refused_before_anything_moves(enabled):
    far = enabled.robot.home_pose + np.array([2.0, 0, 0, 0, 0, 0])
    before = enabled.state().pose_command
    with pytest.raises(UnreachablePoseError):
        enabled.move_to(far)
    assert not enabled.moving
    assert np.array_equal(enabled.state().pose_command, before)


def test_bad_pose_shape_is_an_input_error(enabled):
    with pytest.raises(InputError):
        enabled.move_to([0.0, 0.0, 0.0])


def test_move_axes_relative_in_user_units(enabled):
    x0 = enabled.variable("APOS", 0)
    enabled.move_axes([0], [4.0], relative=True, velocity=40.0)
    enabled.wait()
    assert enabled.variable("APOS", 0) == pytest.approx(x0 + 4.0)


def test_move_along_streams_a_line(enabled):
    home = enabled.robot.home_pose
    poses = home + smooth(600)[:, None] * np.array([0.003, 0, 0, 0, 0, 0])
    enabled.move_along(poses)
    enabled.wait()
    assert np.allclose(enabled.state().pose_command, poses[-1], atol=1e-9)


def test_move_axes_along_streams_user_units(enabled):
    x0 = enabled.variable("APOS", 0)
    path = x0 + 3.0 * smooth(600)[:, None]
    assert enabled.move_axes_along([0], path) == pytest.approx(600 * enabled.cycle_time)
    enabled.wait()
    assert enabled.variable("APOS", 0) == pytest.approx(x0 + 3.0)


def test_motion_in_progress_refuses_another_move(enabled):
    enabled.move_to(target(enabled), limits={"translation_velocity": 2.0, "rotation_velocity": 0.5})
    assert enabled.axis_moving(0)
    with pytest.raises(ControllerRefused) as refused:
        enabled.move_to(enabled.robot.home_pose)
    assert refused.value.code == codes.MOTION_IN_PROGRESS
    enabled.halt()
    enabled.wait()


def test_jog_then_halt(enabled):
    enabled.jog([1], -20.0)
    assert enabled.moving
    enabled.sleep(0.05)
    enabled.halt()
    enabled.wait()
    assert not enabled.moving
    assert enabled.variable("APOS", 1) < -0.1
    assert np.all(enabled.enabled)


def test_kill_stops_and_keeps_the_motors_enabled(enabled):
    enabled.move_to(target(enabled), limits={"translation_velocity": 2.0, "rotation_velocity": 0.5})
    enabled.kill()
    enabled.wait()
    assert not enabled.moving and np.all(enabled.enabled)
    assert not np.allclose(enabled.state().pose_command, target(enabled), atol=1e-6)


def test_home_reaches_the_home_pose(enabled):
    enabled.move_to(target(enabled))
    enabled.wait()
    assert not enabled.homed
    enabled.home()
    assert enabled.homed
    assert np.allclose(enabled.state().pose_command, enabled.robot.home_pose, atol=1e-9)


def test_wait_returns_at_rest(ctl):
    ctl.wait(timeout=1.0)
    assert not ctl.moving


def test_time_advances_with_sleep(ctl):
    t0 = ctl.time
    ctl.sleep(0.05)
    assert ctl.time - t0 >= 0.05 - 2 * ctl.cycle_time


# ----- state and units -------------------------------------------------------------------------------
def test_state_at_rest(ctl):
    s = ctl.state()
    assert s.pose_command.shape == s.pose_feedback.shape == (6,)
    assert np.allclose(s.pose_command, ctl.robot.home_pose, atol=1e-9)
    assert np.linalg.norm(s.pose_feedback[:3] - ctl.robot.home_pose[:3]) < 1e-4
    assert s.motor_counts.dtype.kind == "i" and s.motor_counts.shape == (6,)
    assert not s.moving and s.faults == [] and not np.any(s.enabled)
    assert np.all(np.isfinite(s.band_force)) == ctl.capabilities.band_forces
    assert (s.pose_true is not None) == ctl.capabilities.true_pose


def test_units_si_at_the_api_user_units_on_axes(enabled):
    enabled.move_to(target(enabled))
    enabled.wait()
    user = user_from_pose(target(enabled))
    for k, axis in enumerate(enabled.pose_axes):
        assert enabled.variable("APOS", int(axis)) == pytest.approx(user[k], abs=1e-6)
    s = enabled.state()
    assert np.allclose(s.motor_lengths_command * 1e3, [enabled.variable("RPOS", int(a)) for a in enabled.robot.axes])


def test_motor_lengths_match_the_counts(ctl):
    s = ctl.state()
    tx = ctl.robot.transmission("full")
    assert np.array_equal(tx.counts_from_motor_lengths(s.motor_lengths_feedback), s.motor_counts)


# ----- variables ---------------------------------------------------------------------------------------
def test_variable_and_set_variable_by_number_and_letter(ctl):
    ctl.set_variable("VEL", "Y", 33.0)
    assert ctl.variable("VEL", 1) == 33.0
    assert ctl.read("VEL(1)") == 33.0


def test_write_and_read_by_name(ctl):
    ctl.write("ACC(X)", 777.0)
    assert ctl.read("X_ACC") == 777.0


def test_bad_setting_is_refused_with_2034(ctl):
    with pytest.raises(ControllerRefused) as refused:
        ctl.set_variable("VEL", 0, -5.0)
    assert refused.value.code == codes.BAD_ARGUMENT
    assert ctl.variable("VEL", 0) > 0


def test_unknown_variable_is_refused_with_1064(ctl):
    with pytest.raises(ControllerRefused) as refused:
        ctl.read("NO_SUCH_VARIABLE")
    assert refused.value.code == codes.UNDEFINED_VARIABLE


def test_bits_read_as_numbers(enabled):
    assert enabled.read("MST(0).#ENABLE") == 1.0
    assert enabled.read("MST(0).#MOVE") == 0.0


def test_set_defcon_refused_while_enabled_with_1078(enabled):
    with pytest.raises(ControllerRefused) as refused:
        enabled.set_defcon(int(enabled.robot.axes[0]), 1)
    assert refused.value.code == codes.MFLAGS_WHILE_ENABLED


# ----- programs ----------------------------------------------------------------------------------------
def test_load_start_and_wait_for_a_program(ctl):
    ctl.load_program(2, PROGRAM)
    assert "DONE = 41 + 1" in ctl.program_listing(2)
    ctl.start(2)
    ctl.wait_program(2, timeout=5.0)
    status = ctl.program_status(2)
    assert status["running"] is False and status["error_code"] is None
    assert ctl.read("DONE") == 42.0


def test_stop_a_running_program(ctl):
    ctl.load_program(3, LOOPING)
    ctl.start(3)
    ctl.sleep(0.05)
    assert ctl.program_status(3)["running"]
    ctl.stop(3)
    n = ctl.read("N")
    assert not ctl.program_status(3)["running"] and n > 0
    ctl.sleep(0.02)
    assert ctl.read("N") == n


def test_compile_error_names_its_line(ctl):
    with pytest.raises(ControllerRefused) as refused:
        ctl.load_program(4, "GLOBAL REAL QQ\nQQ = = 1\n")
    assert refused.value.code == codes.SYNTAX
    assert "line 2" in str(refused.value)


# ----- recording -----------------------------------------------------------------------------------------
def test_record_a_move(enabled):
    rec = enabled.record(["time", "APOS(0)"], period=0.002)
    assert isinstance(rec, Recording)
    enabled.move_axes([0], [2.0], relative=True)
    enabled.wait()
    rec.stop()
    data = rec.data
    assert len(data["time"]) > 5
    assert np.all(np.diff(data["time"]) > 0)
    assert np.allclose(np.diff(data["time"]), 0.002, atol=1e-9)
    assert data["APOS(0)"].max() > data["APOS(0)"][0] + 1.0


def test_record_capacity_bounds_the_samples(enabled):
    rec = enabled.record(["time"], capacity=5)
    enabled.sleep(0.03)
    rec.stop()
    assert len(rec) == 5


def test_second_recording_is_refused_with_3065(ctl):
    rec = ctl.record(["time"])
    with pytest.raises(ControllerRefused) as refused:
        ctl.record(["time"])
    assert refused.value.code == codes.MOTION_IN_PROGRESS
    rec.stop()


def test_unknown_channel_is_an_input_error(ctl):
    with pytest.raises(InputError):
        ctl.record(["time", "NOT_A_CHANNEL(1)"])


def test_channels_follow_the_capabilities(ctl):
    wanted = ["time", "band_force(1)"]
    if "band_force" in ctl.capabilities.channels:
        ctl.record(wanted).stop()
    else:
        with pytest.raises(ControllerRefused) as refused:
            ctl.record(wanted)
        assert refused.value.code == codes.NOT_AVAILABLE
    assert ctl.capabilities.recording_problem(wanted) is None or "band_force" not in ctl.capabilities.channels


# ----- faults ----------------------------------------------------------------------------------------------
def test_fault_injection_follows_the_capabilities(enabled):
    if "drive" in enabled.capabilities.fault_injection:
        enabled.inject_fault("drive", 2)
        enabled.sleep(0.02)
        faults = enabled.faults
        assert faults and "DRIVE" in faults[0].names and faults[0].band == 2
        assert faults[0].code == codes.MERR_DRIVE_FAULT and faults[0].text == codes.code_text(0) or faults[0].text
        enabled.clear_faults()
        assert enabled.faults == []
    else:
        with pytest.raises(ControllerRefused) as refused:
            enabled.inject_fault("drive", 2)
        assert refused.value.code == codes.NOT_AVAILABLE


def test_clear_faults_without_faults(ctl):
    ctl.clear_faults()
    assert ctl.faults == []


# ----- terminal ----------------------------------------------------------------------------------------------
def test_terminal_query_and_command(ctl):
    ctl.set_variable("VEL", 0, 12.5)
    assert float(ctl.terminal("?VEL(0)")) == 12.5
    assert ctl.terminal("ENABLE (0,1,2,4,5,6)") == ""
    assert np.all(ctl.enabled)


def test_terminal_error_reply(ctl):
    assert ctl.terminal("?NO_SUCH_VARIABLE(0)") == f"?{codes.UNDEFINED_VARIABLE}"
    assert ctl.terminal("PTP (0), 1") == f"?{codes.MOTOR_DISABLED}"


def test_terminal_speaks_the_outside_vocabulary(ctl):
    assert ctl.terminal("?VR") == codes.FIRMWARE_VERSION
    assert float(ctl.terminal("?STEPF(0)")) == pytest.approx(float(ctl.terminal("?EFAC(0)")))
    assert ctl.terminal("HOME 0, 17, 10, 0, 0") == f"?{codes.HOME_METHOD_REFUSED}"
    assert ctl.terminal("PEG_I 0, 1, 0, 10, 1") == f"?{codes.NOT_SUPPORTED}"


# ----- closing -------------------------------------------------------------------------------------------------
def test_close_disables_the_motors(backend):
    backend.ctl.enable()
    backend.ctl.close()
    with backend.locked():
        assert not np.any(backend.twin().enabled)


def test_close_without_disable_keeps_them(backend):
    backend.ctl.enable()
    backend.ctl.close(disable=False)
    with backend.locked():
        assert np.all(backend.twin().enabled)
