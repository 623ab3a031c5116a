"""The console's panels over the websocket: terminal, buffer editor, feed override, pivot and work
frame, teach points, triggered scope with export, limits in view, event log, referencing."""

from __future__ import annotations

import io
import tomllib
import urllib.request

import h5py
import numpy as np
import pytest

import hexaband
from hexaband.motion.program import check_program, parse_program


def test_terminal_answers_a_query_with_the_twins_value_and_a_bad_line_with_its_code(server, client):
    reply = client.command("terminal", line="?APOS(0)")
    assert reply["ok"]
    with server.host.locked():
        value = server.host.controller.variable("APOS", 0)
    assert float(reply["result"]["reply"]) == pytest.approx(value, abs=1e-9)
    assert client.command("terminal", line="VEL(0) = 42")["ok"]
    assert float(client.command("terminal", line="?VEL(0)")["result"]["reply"]) == 42.0
    bad = client.command("terminal", line="?NO_SUCH_VAR_XYZ")
    assert not bad["ok"] and bad["reason"] == "?1064 undefined variable"      # the code and its text
    assert bad["result"]["code"] == 1064 and bad["result"]["reply"] == "?1064"
    assert not client.command("terminal", line="?1\n?2")["ok"]          # one line at a time


def test_buffer_editor_compiles_with_errors_at_line_and_column_and_starts_and_stops(client):
    assert client.command("buffer_load", buffer=3, text="GLOBAL INT N\nN = 0\nLOOP 1000000\n  N = N + 1\nEND\nSTOP\n")["ok"]
    assert client.command("buffer_start", buffer=3)["result"]["running"]
    listing = client.command("buffer_list")["result"]
    assert len(listing) == 10 and listing[3]["running"] and "LOOP 1000000" in listing[3]["text"]
    assert client.command("buffer_stop", buffer=3)["ok"]
    assert not client.command("buffer_list")["result"][3]["running"]
    bad = client.command("buffer_load", buffer=4, text="REAL V1\nV1 = 1 +\n")
    assert not bad["ok"] and bad["result"]["line"] == 2 and bad["result"]["column"] > 0
    assert "line 2" in bad["reason"]
    assert not client.command("buffer_start", buffer=10)["ok"]


def _x_at(client, after_s: float) -> dict:
    """The first frame at least ``after_s`` of controller time after the newest one seen now."""
    t0 = client.next_frame()["time_s"]
    return client.wait_for(lambda f: f["time_s"] >= t0 + after_s)


def test_feed_override_slows_a_running_move_holds_it_at_zero_and_resumes(client):
    assert client.command("enable")["ok"]
    assert client.command("override", percent=50.0)["ok"]
    duration = client.command("move_to", pose_mm_deg=[40, 0, 0, 0, 0, 0])["result"]["duration_s"]   # at 100 %
    at = _x_at(client, duration)
    assert at["moving"] and at["pose_command_mm_deg"][0] < 36.0      # at 50 % it is far from there
    assert client.command("override", percent=0.0)["ok"]
    held = client.wait_for(lambda f: f["override"]["held"])
    first = _x_at(client, 0.3)
    second = _x_at(client, 0.3)
    assert second["pose_command_mm_deg"][0] == pytest.approx(first["pose_command_mm_deg"][0], abs=1e-9)
    assert second["moving"] and second["pose_command_mm_deg"][0] < 39.0       # held on the path
    assert client.command("override", percent=100.0)["ok"]
    done = client.wait_for(lambda f: not f["moving"], timeout=5)
    assert done["pose_command_mm_deg"][0] == pytest.approx(40.0, abs=1e-6) and not done["faults"]
    assert held["override"]["percent"] == 0.0


def test_override_scales_the_profile_of_moves_over_the_link():
    from hexaband.console.override import FeedOverride

    ctl = hexaband.connect("sim", robot=hexaband.load_robot(), realtime=False)
    override = FeedOverride(50.0)
    limits = override.limits(ctl)
    assert limits["translation_velocity"] == pytest.approx(0.5 * ctl.variable("VEL", 0))
    assert limits["rotation_acceleration"] == pytest.approx(0.25 * ctl.variable("ACC", 4))
    assert FeedOverride(100.0).limits(ctl) is None


def test_pivot_jog_keeps_the_pivot_point_still_and_work_targets_land_where_asked(make_server, tmp_path):
    from tests.console.conftest import Client
    from hexaband.console.workframes import pivot_in_base

    server = make_server(record_dir=tmp_path / "rec")
    c = Client(server)
    assert c.command("enable")["ok"]
    assert c.command("set_frames", pivot_mm=[0, 0, 80], work_mm_deg=[10, 0, -520, 90, 0, 0])["ok"]
    before = np.array(_x_at(c, 0.05)["pose_command_si"])       # a frame from after the enable
    assert c.command("jog", axis="b", step=3.0, direction=1, frame="pivot", speed=10.0)["ok"]
    after = np.array(c.wait_for(lambda f: not f["moving"] and abs(f["pose_command_mm_deg"][4] - 3) < 1e-3)
                     ["pose_command_si"])
    pivot = np.array([0, 0, 0.08])
    assert np.allclose(pivot_in_base(after, pivot), pivot_in_base(before, pivot), atol=1e-7)
    assert abs(after[0] - before[0]) > 1e-3                  # the platform origin moved to keep it there
    # The tool at 5 mm along work x, turned back by −90° about z: the platform level again.
    reply = c.command("move_to", pose_mm_deg=[5, 0, 0, -90, 0, 0], frame="work")
    assert reply["ok"], reply["reason"]
    frame = c.wait_for(lambda f: not f["moving"] and abs(f["frames"]["tool_in_work_mm_deg"][0] - 5) < 1e-3)
    assert np.allclose(frame["frames"]["tool_in_work_mm_deg"], [5, 0, 0, -90, 0, 0], atol=1e-3)
    assert np.allclose(frame["pose_command_mm_deg"][3:], 0, atol=1e-6)
    # Work x is base y (the work frame is turned 90° about z): the pivot sits 5 mm along base y from 10, 0.
    assert frame["frames"]["pivot_base_m"][0] == pytest.approx(0.010, abs=1e-6)
    assert frame["frames"]["pivot_base_m"][1] == pytest.approx(0.005, abs=1e-6)
    assert not c.command("jog", axis="x", mode="continuous", frame="work", speed=5.0)["ok"]
    c.close()
    server.close()
    again = Client(make_server(record_dir=tmp_path / "rec"))                 # the session is saved
    assert again.next_frame()["frames"]["pivot_mm"] == [0, 0, 80]
    again.close()


def test_teach_points_store_go_to_and_export_a_program_that_runs(client):
    assert client.command("enable")["ok"]
    assert client.command("teach_store", name="start")["ok"]
    assert client.command("move_to", pose_mm_deg=[6, -3, 2, 0, 1, 0])["ok"]
    client.wait_for(lambda f: not f["moving"] and abs(f["pose_command_mm_deg"][0] - 6) < 1e-6)
    assert client.command("teach_store", name="corner")["ok"]
    points = client.command("teach_list")["result"]
    assert list(points) == ["start", "corner"] and points["corner"][0] == pytest.approx(6.0)
    assert client.command("teach_goto", name="start")["ok"]
    client.wait_for(lambda f: not f["moving"] and abs(f["pose_command_mm_deg"][0]) < 1e-4)
    assert not client.command("teach_goto", name="nowhere")["ok"]
    assert not client.command("teach_store", name="bad name!")["ok"]
    text = client.command("teach_export", names=["corner", "start"], program="two points")["result"]["toml"]
    robot = hexaband.load_robot()
    program = parse_program(tomllib.loads(text), source="taught.toml")
    checked = check_program(robot, program, robot.home_pose)
    assert checked.ok and [s.label for s in checked.steps][0].endswith("(corner)")
    assert client.command("program_check", text=text)["result"]["ok"]


def test_the_triggered_scope_captures_a_moves_start_and_exports_it(server, client):
    assert client.command("scope", channels=["APOS(0)", "band_force(1)"])["ok"]
    assert client.command("enable")["ok"]
    armed = client.command("scope_trigger", channel="APOS(0)", level=0.5, edge="rising", pre_s=0.3, post_s=0.5)
    assert armed["ok"] and armed["result"]["state"] == "armed"
    assert not client.command("scope_trigger", channel="PE(7)", level=0.0)["ok"]     # not on the scope
    client.wait_for(lambda f: f["scope"]["time_s"] > 0.5)        # some history before the move
    assert client.command("move_to", pose_mm_deg=[10, 0, 0, 0, 0, 0])["ok"]
    frame = client.wait_for(lambda f: f["scope"]["capture_id"] >= 1, timeout=5)
    capture = client.command("scope_capture")["result"]
    t, x = np.array(capture["time_s"]), np.array(capture["values"][0], dtype=float)
    fired = frame["scope"]["trigger"]["fired_at_s"]
    assert capture["units"] == ["mm", "N"]
    assert t[0] <= fired - 0.2 and t[-1] >= fired + 0.45             # pre- and post-trigger kept
    assert x[t < fired].max() < 0.5 <= x[t > fired].min()               # the move's start is in the window
    assert x[0] == pytest.approx(0.0, abs=1e-4)
    base, query = f"http://127.0.0.1:{server.port}", f"?token={server.policy.token}"
    with urllib.request.urlopen(base + "/scope/capture.csv" + query, timeout=5) as r:
        lines = r.read().decode().splitlines()
    assert lines[0] == "time_s,APOS(0) [mm],band_force(1) [N]" and len(lines) == len(t) + 1
    with urllib.request.urlopen(base + "/scope/capture.h5" + query, timeout=5) as r:
        with h5py.File(io.BytesIO(r.read()), "r") as f:
            assert np.allclose(f["time"][:], t) and f["APOS(0)"].attrs["unit"] == "mm"


def test_frames_show_each_bands_distance_to_its_limits_and_the_workspace_boundary(client):
    frame = client.next_frame()
    limits = frame["limits"]
    assert len(limits) == 6
    for band in limits:
        for key in ("free_length_mm", "force_n", "hinge_deg", "cone_deg"):
            e = band[key]
            assert e["lo"] < e["hi"] and e["margin"] is not None and -1 <= e["margin"] <= 1
    boundary = np.array(frame["workspace_xy_m"])
    assert boundary.shape == (48, 3)
    radius = np.hypot(boundary[:, 0], boundary[:, 1])
    assert 0.02 < radius.min() and radius.max() < 0.4
    robot = hexaband.load_robot()
    inside = robot.home_pose.copy()
    inside[:2] = 0.95 * boundary[0, :2]
    outside = robot.home_pose.copy()
    outside[:2] = 1.05 * boundary[0, :2]
    assert robot.check(inside).ok and not robot.check(outside).ok
    # At rest every band carries about 9 N, far from both force limits (1 … 300 N): nothing is "near".
    assert all(band[key]["level"] == "ok" for band in limits for key in band)
    motors = frame["motors"]
    assert set(motors) == {"rpos_mm", "fpos_mm", "fvel_mm_s"} and all(len(v) == 6 for v in motors.values())
    assert all(abs(r - f) < 0.05 for r, f in zip(motors["rpos_mm"], motors["fpos_mm"]))   # mm: at rest, brakes on


def test_limit_colours_mean_near_a_limit_in_the_quantitys_unit():
    from hexaband.console.limits import NEAR, band_limits
    from hexaband.console.scope import unit_of

    robot = hexaband.load_robot()
    forces = np.array([9.0, 4.5, 1.0 + NEAR["force_n"] / 2, 300.0 - NEAR["force_n"] / 2, 0.5, 300.0])
    levels = [band["force_n"]["level"] for band in band_limits(robot, robot.home_pose, forces)]
    assert levels == ["ok", "ok", "near", "near", "limit", "limit"]
    assert unit_of("pose(x)") == "mm" and unit_of("pose(b)") == "deg" and unit_of("FVEL(0)") == "mm/s"


def test_event_log_keeps_commands_refusals_faults_and_clears_across_a_restart(make_server, tmp_path):
    from tests.console.conftest import Client

    server = make_server(record_dir=tmp_path / "rec")
    c = Client(server)
    assert c.command("enable")["ok"]
    assert not c.command("jog", axis="x", step=500.0)["ok"]
    assert c.command("estop")["ok"]
    c.wait_for(lambda f: f["estop"])
    assert c.command("clear_faults")["ok"]
    c.wait_for(lambda f: not f["faults"])
    c.close()
    server.close()
    lines = (tmp_path / "rec" / "events.jsonl").read_text().splitlines()
    assert len(lines) >= 6
    restarted = make_server(record_dir=tmp_path / "rec")
    again = Client(restarted)
    kinds = {}
    for e in again.command("events")["result"]:
        kinds.setdefault(e["kind"], []).append(e)
    assert any(e["cmd"] == "enable" for e in kinds["command"])
    assert any("step 500" in e["text"] for e in kinds["refusal"])
    assert any("ES" in e["text"] for e in kinds["fault"]) and any("ES" in e["text"] for e in kinds["clear"])
    assert [e["seq"] for e in again.command("events")["result"]] == sorted(e["seq"] for e in
                                                                          again.command("events")["result"])
    with urllib.request.urlopen(restarted.policy.url("/events.jsonl"), timeout=5) as r:
        assert len(r.read().decode().splitlines()) >= len(lines)
    again.close()


def test_referencing_latches_every_index_and_writes_the_zero_offsets_to_a_copy(make_server, tmp_path):
    from tests.console.conftest import Client

    server = make_server(realtime=False, record_dir=tmp_path / "rec")
    c = Client(server)
    assert c.command("enable")["ok"]
    assert c.command("reference")["ok"]
    assert not c.command("jog", axis="x", step=1.0)["ok"]           # refused while it runs
    frame = c.wait_for(lambda f: f["reference"]["phase"] in ("done", "failed"), timeout=60)
    status = frame["reference"]
    assert status["ok"], status["message"]
    assert all(status["latched"]) and all(a["homed"] for a in frame["axes"])
    copy = hexaband.load_robot(status["robot_file"])
    assert np.allclose(copy.zero_offset, status["result"]["zero_offset_m"], atol=1e-12)
    c.close()


@pytest.mark.parametrize("limits, faster", [(None, False), ({"translation_velocity": 5.0}, True)])
def test_override_above_100_percent_speeds_up_only_what_the_robot_may_do(limits, faster):
    from hexaband.console.override import FeedOverride

    robot = hexaband.load_robot()
    ctl = hexaband.connect("sim", robot=robot, realtime=False)
    ctl.enable()
    planned = ctl.move_to(robot.home_pose + np.array([0.02, 0, 0, 0, 0, 0]), limits=limits)
    override = FeedOverride(100.0, robot)
    ctl.sleep(0.05)
    override.set(ctl, 150.0, twin=True)
    ratio = override.effective
    start = ctl.time
    while ctl.moving:
        ctl.sleep(0.01)
        override.update(ctl)
    took = ctl.time - start + 0.05
    assert not ctl.faults                                  # never a slack or overloaded band
    assert np.allclose(ctl.state().pose_command, robot.home_pose + np.array([0.02, 0, 0, 0, 0, 0]), atol=1e-9)
    if faster:
        assert 1.0 < ratio <= 1.5 and took < 0.9 * planned
    else:
        assert ratio == pytest.approx(1.0) and took >= 0.95 * planned
