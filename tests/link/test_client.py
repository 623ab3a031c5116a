"""LinkController on the twin server: the Controller API over the link, compared with the in-process twin."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest

from hexaband.errors import ControllerRefused

import hexaband
from hexaband.errors import InputError, UnreachablePoseError
from hexaband.link import LinkController, LinkError, TwinServer
from hexaband.sim.controller import ControllerError

TOL_M = 0.05e-3            # m: feedback pose within 0.05 mm of the target


def target_pose(robot) -> np.ndarray:
    """A move of 30 mm in x, -20 mm in y, +40 mm in z and 5° about z from home (m, rad)."""
    return robot.home_pose + np.array([0.03, -0.02, 0.04, np.radians(5.0), 0.0, 0.0])


def count_sent(ctl: LinkController) -> list[list[str]]:
    """Record every batch of lines the client sends from now on."""
    sent: list[list[str]] = []
    exchange = ctl.link.exchange

    def spy(lines, timeout=None):
        sent.append(list(lines))
        return exchange(lines, timeout)

    ctl.link.exchange = spy
    return sent


def test_connect_gives_a_link_controller(link, server):
    assert isinstance(link, LinkController)
    assert link.link.port == server.address[1]


def test_move_to_reaches_the_pose(link, robot):
    link.enable()
    target = target_pose(robot)
    assert np.isnan(link.move_to(target))
    link.wait()
    s = link.state()
    assert not s.moving
    assert np.allclose(s.pose_command, target, atol=1e-12)
    assert np.linalg.norm(s.pose_feedback[:3] - target[:3]) < TOL_M
    assert np.max(np.abs(s.pose_feedback[3:] - target[3:])) < np.radians(0.01)


def test_same_behaviour_as_the_in_process_twin(link, robot):
    twin = hexaband.connect("sim", robot=robot)
    target = target_pose(robot)
    results = []
    for ctl in (twin, link):
        ctl.enable()
        ctl.sleep(0.05)
        ctl.move_to(target)
        ctl.wait()
        ctl.sleep(0.1)
        results.append(ctl.state())
    a, b = results
    assert np.allclose(a.pose_command, b.pose_command, atol=1e-12)
    assert np.linalg.norm(a.pose_feedback[:3] - b.pose_feedback[:3]) < TOL_M
    assert np.allclose(a.motor_lengths_command, b.motor_lengths_command, atol=1e-7)
    assert np.allclose(a.motor_lengths_feedback, b.motor_lengths_feedback, atol=TOL_M)
    assert np.array_equal(a.enabled, b.enabled) and a.moving == b.moving == False  # noqa: E712
    assert a.faults == b.faults == []
    # what the protocol cannot measure
    assert np.all(np.isfinite(a.band_force)) and np.all(np.isnan(b.band_force))
    assert a.pose_true is not None and b.pose_true is None
    twin.close()


def test_refusals_carry_the_same_codes_as_the_twin(link, robot):
    twin = hexaband.connect("sim", robot=robot)
    target = target_pose(robot)
    with pytest.raises(ControllerError) as in_process:
        twin.move_to(target)
    with pytest.raises(LinkError) as over_link:
        link.move_to(target)
    assert in_process.value.code == over_link.value.code == 3254
    assert "motor must be enabled" in over_link.value.text


def test_unreachable_move_is_refused_before_anything_is_sent(link, robot):
    link.enable()
    sent = count_sent(link)
    far = robot.home_pose + np.array([2.0, 0, 0, 0, 0, 0])
    with pytest.raises(UnreachablePoseError) as err:
        link.move_to(far)
    assert err.value.reasons
    assert sent == []
    with pytest.raises(InputError, match="shape"):
        link.move_to([0.0, 0.0])
    assert sent == []


def test_move_to_with_limits_restores_the_profile(link, robot):
    link.enable()
    vel = link.variable("VEL", 0)
    target = robot.home_pose + np.array([0.01, 0, 0, 0, 0, 0])
    started = link.time
    link.move_to(target, limits={"translation_velocity": 10.0})
    assert link.variable("VEL", 0) == vel
    link.wait()
    assert link.time - started >= 1.0           # 10 mm at 10 mm/s
    with pytest.raises(InputError, match="allowed"):
        link.move_to(target, limits={"speed": 1.0})


def test_move_axes_relative_and_jog_then_halt(link, until):
    link.enable()
    link.move_axes([0], [5.0], relative=True, velocity=50.0)
    link.wait()
    assert link.variable("APOS", 0) == pytest.approx(5.0)
    link.jog([1], -20.0)
    assert until(lambda: link.variable("APOS", 1) < -1.0)
    link.halt()
    link.wait()
    assert not link.moving
    with pytest.raises(UnreachablePoseError):
        link.move_axes([2], [5000.0])


def test_kill_stops_a_move(link, robot):
    link.enable()
    link.move_to(robot.home_pose + np.array([0.0, 0.0, 0.1, 0, 0, 0]), limits={"translation_velocity": 20.0})
    time.sleep(0.05)
    assert link.moving
    link.kill()
    link.wait(timeout=5.0)
    assert not link.moving
    assert link.variable("APOS", 2) < -600.0 + 100.0 - 1.0


def test_state_before_enabling(link, robot):
    s = link.state()
    assert not np.any(s.enabled) and not s.moving
    assert s.time > 0
    assert np.linalg.norm(s.pose_feedback[:3] - robot.home_pose[:3]) < 0.1e-3
    assert s.motor_counts.dtype == np.int64 and s.band_lengths.shape == (6,)


def test_faults_over_the_link(link, server):
    with server.twin.locked():
        server.controller.inject_fault("drive", 2)
    link.sleep(0.05)
    faults = link.faults
    assert [(f.axis, f.band) for f in faults] == [(1, 2)]
    assert "DRIVE" in faults[0].names and faults[0].text == "drive fault"
    assert link.state().faults == faults
    with pytest.raises(LinkError) as err:
        link.enable()
    assert err.value.code == 3254 and err.value.text.startswith("enable refused: faults latched")


def test_clear_faults_over_the_link(link, server):
    with server.twin.locked():
        server.controller.inject_fault("drive", 2)
    link.sleep(0.05)
    assert link.faults
    link.clear_faults()
    assert link.faults == []


def test_variables(link):
    link.set_variable("VEL", "X", 42.5)
    assert link.variable("VEL", 0) == 42.5
    assert link.variable("mst", 0) == 0
    with pytest.raises(LinkError) as err:
        link.set_variable("VEL", 0, -1.0)
    assert err.value.code == 2034 and "must be > 0" in err.value.text
    with pytest.raises(LinkError) as err:
        link.set_variable("FPOS", 0, 1.0)
    assert err.value.code == 1023
    with pytest.raises(InputError, match="axis must be 0..7"):
        link.variable("VEL", 9)
    with pytest.raises(InputError, match="ACSPL\\+ name"):
        link.variable("VEL(0);KILL", 0)


def test_time_and_sleep(link):
    t0, w0 = link.time, time.monotonic()
    link.sleep(0.1)
    assert time.monotonic() - w0 >= 0.1
    assert link.time > t0
    with pytest.raises(InputError):
        link.sleep(-1.0)


def test_programs(link, until):
    text = "GLOBAL INT TICKS\nLOOP 50\n  TICKS = TICKS + 1\nEND\nSTOP\n"
    link.load_program(4, text)
    assert link.program_listing(4) == text.rstrip("\n")
    link.start(4)
    link.wait_program(4, timeout=10.0)
    status = link.program_status(4)
    assert status["running"] is False and status["error_code"] is None
    assert link.query("TICKS") == 50
    link.load_program(5, "GLOBAL INT FOREVER\nWHILE 1\nFOREVER = FOREVER + 1\nEND\n")
    link.start(5)
    assert until(lambda: link.program_status(5)["running"] and link.query("FOREVER") > 5)
    link.stop(5)
    assert not link.program_status(5)["running"]


def test_program_errors_name_the_place(link):
    with pytest.raises(LinkError) as err:
        link.load_program(6, "GLOBAL REAL Z6\nZ6 = (1 +\n")
    assert err.value.code in (1001, 2033)
    assert err.value.text.startswith("buffer 6, line 2, column")
    link.load_program(6, "GLOBAL REAL Z6\nZ6 = 1 / 0\n")
    link.start(6)
    link.wait_program(6, timeout=10.0)
    status = link.program_status(6)
    assert status["error_code"] == 3042 and "buffer 6, line 2" in status["error"]
    with pytest.raises(InputError, match="'#'"):
        link.load_program(6, "#\n")


def test_record_over_dc(link, tmp_path):
    link.enable()
    recording = link.record(["time", "FPOS(0)", "X_APOS"], period=0.002, path=tmp_path / "link.h5")
    link.move_axes([0], [3.0], velocity=30.0)
    link.wait()
    recording.stop()
    data = recording.data
    n = len(recording)
    assert n > 20
    assert np.allclose(np.diff(data["time"]), 0.002)
    assert data["X_APOS"][0] == pytest.approx(0.0, abs=1e-3) and data["X_APOS"][-1] == pytest.approx(3.0)
    assert np.all(data["FPOS(0)"] > 0)
    from hexaband.sim.recording import read_recording
    stored, units, period = read_recording(tmp_path / "link.h5")
    assert period == 0.002 and len(stored["time"]) == n and units["X_APOS"] == "mm"


def test_record_refuses_what_the_link_cannot_measure(link):
    with pytest.raises(ControllerRefused, match="not measured by the acs back end") as refused:
        link.record(["time", "band_force(1)"])
    assert refused.value.code == 3105
    with pytest.raises(ControllerRefused, match="at most 9"):
        link.record([f"FPOS({a % 8})" for a in range(10)])
    with pytest.raises(InputError, match="not understood"):
        link.record(["KILL ALL"])


def test_close_disables_the_motors(server, robot):
    ctl = hexaband.connect(server.url, robot=robot)
    ctl.enable()
    ctl.close()
    with server.twin.locked():
        assert not np.any(server.controller.enabled)
    with pytest.raises(LinkError, match="closed"):
        ctl.query("1")


def test_no_reply_times_out_with_a_link_error(robot):
    silent = socket.create_server(("127.0.0.1", 0))
    accepted = []
    threading.Thread(target=lambda: accepted.append(silent.accept()), daemon=True).start()
    ctl = LinkController(robot, "127.0.0.1", silent.getsockname()[1], timeout=0.3)
    started = time.monotonic()
    with pytest.raises(LinkError, match="no reply within 0.3 s") as err:
        ctl.query("TIME")
    assert 0.25 < time.monotonic() - started < 2.0
    assert err.value.code is None
    with pytest.raises(LinkError, match="closed"):
        ctl.query("TIME")
    silent.close()


def test_connection_refused_is_a_link_error(robot):
    free = socket.create_server(("127.0.0.1", 0))
    port = free.getsockname()[1]
    free.close()
    with pytest.raises(LinkError, match="cannot connect"):
        hexaband.connect(f"acs://127.0.0.1:{port}", robot=robot, timeout=1.0)


def test_connect_refuses_unknown_urls(robot):
    with pytest.raises(InputError, match="acs://host"):
        hexaband.connect("tcp://127.0.0.1:701", robot=robot)


def test_two_recordings_in_a_row_keep_their_own_samples(link):
    first = link.record(["time", "FPOS(0)"], capacity=500)
    link.sleep(0.02)
    first.stop()
    second = link.record(["time", "FPOS(0)"], capacity=500)
    link.sleep(0.01)
    second.stop()
    assert len(first) > 0 and len(second) > 0
    assert second.data["time"][0] > first.data["time"][-1]
    assert np.all(np.diff(second.data["time"]) > 0)


def test_an_ipv6_loopback_server(robot):
    if not socket.has_ipv6:
        pytest.skip("no IPv6")
    try:
        server = TwinServer(robot, host="::1", port=0, realtime=False)
    except LinkError as exc:
        pytest.skip(f"IPv6 loopback not available: {exc}")
    with server:
        ctl = hexaband.connect(f"acs://[::1]:{server.address[1]}", robot=robot)
        assert ctl.query("6*7") == 42
        ctl.close()


def test_read_and_write_by_name(link):
    """read/write work on axis variables, globals and their elements, and arrays come back whole."""
    link.write("VEL(X)", 33.0)
    assert link.read("VEL(0)") == 33.0
    link.command("GLOBAL REAL HB_RW(2)(3)")
    link.write("HB_RW(1)(2)", 2.5)
    assert link.read("HB_RW(1)(2)") == 2.5
    whole = link.read("HB_RW")
    assert whole.shape == (2, 3) and whole[1, 2] == 2.5 and whole.sum() == 2.5
    with pytest.raises(InputError):
        link.write("VEL(X)", float("nan"))
    with pytest.raises(InputError):
        link.write("VEL(X); KILL ALL", 1.0)
