"""The safety envelope: the generated program's limits hold on a bare controller, and the twin's own
check holds for any profile value given at the terminal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import hexaband
from hexaband.acspl.envelope import JERK_RAMP_S
from hexaband.acspl.generator import generate_connect_program, generate_supervisor_program
from hexaband.control import codes
from hexaband.motion.envelope import safety_envelope

PROBE = ["VEL(Z)=1e9", "ACC(Z)=1e12", "DEC(Z)=1e12", "JERK(Z)=1e15", "PTP Z, -900", "VEL(0)=1e300"]


@pytest.fixture(scope="module")
def robot():
    return hexaband.load_robot()


@pytest.fixture(scope="module")
def envelope(robot):
    return safety_envelope(robot)


def _slack(ctl) -> bool:
    return any("BAND_SLACK" in f.names for f in ctl.faults)


def _terminal(ctl, line: str) -> str:
    try:
        return ctl.terminal(line)
    except hexaband.HexabandError as exc:
        return f"refused: {exc}"


def _bare_with_programs(robot, envelope, policy: str = "refuse"):
    """A twin without hexaband's checks (as a SPiiPlus), running only the generated programs."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.checked, ctl.profile_policy = False, policy
    ctl.load_program(0, generate_connect_program(robot, "full", envelope))
    ctl.start(0)
    ctl.load_program(1, generate_supervisor_program(robot, envelope))
    ctl.start(1, "AUTOEXEC")
    ctl.sleep(0.05)
    ctl.enable()
    ctl.sleep(0.05)
    assert ctl.program_status(0)["error"] is None and ctl.program_status(1)["running"]
    return ctl


def test_envelope_is_inside_the_band_limits_and_the_robot_file(robot, envelope):
    J = np.abs(robot.jacobian_euler(robot.home_pose))
    pose = list(codes.POSE_AXES)
    si = envelope.xvel[pose] / np.array([1e3, 1e3, 1e3, 180 / math.pi, 180 / math.pi, 180 / math.pi])
    assert np.all(J @ si <= 500e-3 * (1 + 1e-9))                  # band speed at home, all axes at once
    axes = list(robot.axes)
    lo, hi = robot.free_length_limits.T * 1e3
    assert np.all(envelope.sllimit[axes] >= lo) and np.all(envelope.srlimit[axes] <= hi)
    assert np.all(envelope.sllimit[axes] < envelope.srlimit[axes])
    # the twin's default profiles fit inside
    assert envelope.xvel[2] >= 100 and envelope.xacc[2] >= 1000 and envelope.xvel[4] >= 20


@pytest.mark.parametrize("policy", ["refuse", "clip"])
def test_probe_on_a_bare_twin_running_only_the_generated_programs(robot, envelope, policy):
    ctl = _bare_with_programs(robot, envelope, policy)
    replies = [_terminal(ctl, line) for line in PROBE]
    if policy == "refuse":
        assert all(r.startswith("refused") or r == "?2034" for k, r in enumerate(replies) if k != 4), replies
        assert ctl.variable("VEL", 0) <= envelope.xvel[0]
    else:
        assert ctl.variable("VEL", "Z") == pytest.approx(envelope.xvel[2], rel=1e-8)
        assert ctl.variable("JERK", "Z") == pytest.approx(envelope.xacc[2] / JERK_RAMP_S, rel=1e-8)
    for _ in range(200):
        ctl.sleep(0.05)
        if not ctl.moving:
            break
    ctl.sleep(0.3)
    assert not _slack(ctl), [str(f) for f in ctl.faults]
    # the platform went no further than the supervisor's workspace box (plus the kill's distance)
    assert ctl.variable("APOS", "Z") > envelope.box_low[2] - 20.0


def test_programs_of_every_level_write_the_envelope(robot, envelope):
    for level in ("ideal", "winding", "full", "elastic"):
        text = generate_connect_program(robot, level, envelope)
        assert f"XVEL(2) = {envelope.xvel[2]:.9g}" in text and "SRLIMIT(0)" in text and "FDEF(0) = FDEF(0) |" in text
    ctl = hexaband.connect("sim", robot=robot)
    ctl.load_program(0, generate_connect_program(robot, "ideal", envelope))
    ctl.start(0)
    ctl.sleep(0.05)
    assert ctl.variable("XACC", "A") == pytest.approx(envelope.xacc[4], rel=1e-8)
    assert ctl.variable("SRLIMIT", 0) == pytest.approx(envelope.srlimit[0], rel=1e-8)
    assert int(ctl.variable("FMASK", 0)) & envelope.fmask == envelope.fmask


def test_a_ptp_that_would_take_too_long_is_refused(robot):
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.terminal("VEL(Z)=1e-300")
    assert ctl.terminal("PTP Z, -620") == f"?{codes.COMMAND_REFUSED}"
    with pytest.raises(hexaband.HexabandError, match="a PTP may take at most"):
        ctl.move_axes([2], [-620.0])
    assert not ctl.moving


_NAMES = ("VEL", "ACC", "DEC", "JERK", "KDEC")
# Any float (NaN, ±inf, subnormal, negative), the extremes of the probes, and any magnitude in between.
_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([0.0, -1.0, 1e-300, 1e-9, 1e9, 1e12, 1e15, 1e300, 5e-324]),
                    st.integers(-3, 18).map(lambda k: 10.0 ** k))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.tuples(*[_VALUES] * len(_NAMES)), axis=st.sampled_from(["X", "Y", "Z", "A", "B", "C"]),
       target=st.floats(-1000, 1000), halt=st.booleans())
@example(values=(1e9, 1e12, 1e12, 1e15, 3000.0), axis="Z", target=-300.0, halt=False)      # the probe
def test_any_profile_values_through_the_terminal_never_slacken_a_band(robot, values, axis, target, halt):
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    for name, value in zip(_NAMES, values):
        _terminal(ctl, f"{name}({axis}) = {value!r}")
        assert math.isfinite(ctl.variable(name, axis)) and 0 < ctl.variable(name, axis)
    origin = ctl.variable("APOS", axis)
    reply = _terminal(ctl, f"PTP {axis}, {origin + target * (0.1 if axis in 'ABC' else 1.0)!r}")
    ctl.sleep(0.05)
    if halt:
        _terminal(ctl, "HALT")
    for _ in range(100):
        if not ctl.moving:
            break
        ctl.sleep(0.1)
    if ctl.moving:
        ctl.kill()
        ctl.sleep(1.0)
    assert not _slack(ctl), (reply, [str(f) for f in ctl.faults])


def test_a_lower_xvel_bounds_the_next_move_and_clip_stores_the_maximum(robot):
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.terminal("VEL(Z) = 100")
    ctl.terminal("XVEL(Z) = 10")
    assert ctl.move_axes([2], [ctl.variable("APOS", 2) - 5.0]) >= 0.5        # 5 mm at ≤ 10 mm/s
    ctl.wait()
    assert ctl.terminal("VEL(Z) = 50") == "?2034" and ctl.variable("VEL", "Z") == 100
    assert ctl.terminal("VEL(0) = 1e300") == "?2034" and ctl.variable("VEL", 0) == 100     # factory XVEL 1e4
    ctl.profile_policy = "clip"
    assert ctl.terminal("VEL(Z) = 50") == "" and ctl.variable("VEL", "Z") == 10
    assert ctl.terminal("JERK(Z) = 1e300") == "" and ctl.variable("JERK", "Z") == pytest.approx(1e6 / JERK_RAMP_S)


def test_supervisor_kills_once_at_the_workspace_box_and_lets_the_robot_move_back(robot, envelope):
    ctl = _bare_with_programs(robot, envelope)
    home_z = ctl.variable("APOS", "Z")
    ctl.terminal("PTP Z, -900")
    ctl.sleep(6.0)
    stopped = ctl.variable("APOS", "Z")
    assert envelope.box_low[2] - 20.0 < stopped < envelope.box_low[2] and not ctl.moving
    assert ctl.read("HXSTOP") == 3
    ctl.terminal(f"PTP Z, {home_z!r}")
    ctl.sleep(6.0)
    assert ctl.variable("APOS", "Z") == pytest.approx(home_z, abs=1e-6) and ctl.read("HXSTOP") == 0
    assert not _slack(ctl) and ctl.faults == []
