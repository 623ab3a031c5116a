"""The controller-side watchdog: generated program, its timing on the twin, and over the link."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband
from hexaband.errors import InputError
from hexaband.link import watchdog_program
from hexaband.link.watchdog import trip_variable

TIMEOUT_MS = 200.0
LONG_MOVE = np.array([0.0, 0.0, 0.15, 0.0, 0.0, 0.0])     # 150 mm up at 20 mm/s: 7.5 s


@pytest.fixture
def twin(robot):
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.sleep(0.02)
    yield ctl
    ctl.close()


def beat(ctl, n: int) -> None:
    ctl.programs.immediate(f"WDOG_BEAT={n}")


def test_program_declares_the_heartbeat_and_kills_then_disables():
    text = watchdog_program(250, "HOST_BEAT")
    assert "GLOBAL INT HOST_BEAT" in text and "GLOBAL REAL HOST_BEAT_TRIP" in text
    assert "WHILE TIME - SEEN < 250" in text
    assert text.index("\nKILL ALL") < text.index("\nTILL ^(MST(0).#MOVE") < text.index("\nDISABLE ALL")
    assert "\nDISABLE ALL" not in watchdog_program(250, disable=False)


@pytest.mark.parametrize("kwargs, match", [
    ({"timeout_ms": 5}, "≥ 10 ms"), ({"timeout_ms": float("nan")}, "finite"),
    ({"timeout_ms": 100, "heartbeat": "1BAD"}, "ACSPL\\+ name"),
    ({"timeout_ms": 100, "heartbeat": "A; KILL ALL"}, "ACSPL\\+ name"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        watchdog_program(**kwargs)


def test_heartbeats_keep_it_quiet_and_silence_trips_it_on_time(twin, robot):
    twin.load_program(9, watchdog_program(TIMEOUT_MS))
    twin.start(9)
    twin.move_to(robot.home_pose + LONG_MOVE, limits={"translation_velocity": 20.0})
    for n in range(1, 11):              # 1 s of beats every 50 ms
        twin.sleep(0.05)
        beat(twin, n)
    assert twin.moving and twin.program_status(9)["running"]
    last_beat = twin.time
    twin.sleep(TIMEOUT_MS / 1000.0 - 0.02)
    assert twin.moving, "tripped before the timeout"
    twin.wait(timeout=5.0)
    trip = float(twin.programs.query(trip_variable("WDOG_BEAT"))) / 1000.0
    cycle = twin.cycle_time
    assert TIMEOUT_MS / 1000.0 <= trip - last_beat <= TIMEOUT_MS / 1000.0 + 5 * cycle
    twin.wait_program(9, timeout=5.0)
    assert not twin.program_status(9)["running"] and twin.program_status(9)["error"] is None
    assert not np.any(twin.enabled)                         # DISABLE ALL after the kill
    assert twin.state().faults == []
    assert twin.state().pose_command[2] < robot.home_pose[2] + 0.1


# Over a real-time link the host's threads share the machine with the twin: a wider timeout and a
# scheduling allowance keep the test about the watchdog, not about the test machine's load.
LINK_TIMEOUT_S = 0.5
SCHEDULING_S = 0.05


def test_watchdog_over_the_link_stops_motion_when_heartbeats_stop(realtime_server, robot, until):
    ctl = hexaband.connect(realtime_server.url, robot=robot)
    try:
        ctl.enable()
        heartbeat = ctl.start_watchdog(LINK_TIMEOUT_S, period=0.05)
        assert ctl.program_status(9)["running"]
        ctl.move_to(robot.home_pose + LONG_MOVE, limits={"translation_velocity": 20.0})
        ctl.sleep(1.5)                                      # three timeouts: the beats keep it going
        assert ctl.moving and ctl.program_status(9)["running"] and heartbeat.beats > 3
        heartbeat.stop()
        silent_from = ctl.time                              # the last beat was at or before this
        assert until(lambda: not ctl.moving, timeout=3.0)
        still = ctl.time
        trip = ctl.query(trip_variable("WDOG_BEAT")) / 1000.0
        cycle = ctl.cycle_time
        assert trip - silent_from <= LINK_TIMEOUT_S + 5 * cycle + SCHEDULING_S
        assert trip - silent_from >= LINK_TIMEOUT_S - heartbeat.period - 5 * cycle - SCHEDULING_S
        assert still - trip < 0.3                           # the KILL's stop, plus polling
        assert until(lambda: not ctl.program_status(9)["running"], timeout=3.0)
        assert not np.any(ctl.enabled)
        assert ctl.state().pose_command[2] < robot.home_pose[2] + 0.05
    finally:
        ctl.close()


def test_start_watchdog_twice_replaces_it(link):
    first = link.start_watchdog(1.0)
    second = link.start_watchdog(1.0)
    assert not first.running and second.running
    link.stop_watchdog()
    assert not second.running and not link.program_status(9)["running"]


def test_a_waiting_command_does_not_hold_up_the_heartbeat(realtime_server, robot):
    ctl = hexaband.connect(realtime_server.url, robot=robot)
    try:
        ctl.enable()
        ctl.start_watchdog(LINK_TIMEOUT_S, period=0.05)
        started = ctl.time
        ctl.command("PTP/ev (0,1,2,4,5,6), 0, 0, -560, 0, 0, 0, 20")   # 40 mm at 20 mm/s: about 4 timeouts
        assert ctl.query(trip_variable("WDOG_BEAT")) == 0
        assert ctl.time - started > 3 * LINK_TIMEOUT_S
        assert ctl.program_status(9)["running"] and np.all(ctl.enabled)
        assert ctl.variable("APOS", 2) == -560.0
    finally:
        ctl.close()


def test_heartbeats_stop_when_the_main_link_fails(link, until):
    heartbeat = link.start_watchdog(1.0, period=0.02)
    assert until(lambda: heartbeat.beats > 2)
    link.link.close()                       # as after a reply timeout
    assert until(lambda: not heartbeat.running, timeout=2.0)
    assert isinstance(heartbeat.error, hexaband.HexabandError)
