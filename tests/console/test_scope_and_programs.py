"""Scope channels, recording to HDF5, and the program runner's dry run, run and progress."""

from __future__ import annotations

import pytest

from hexaband.sim.recording import read_recording

PROGRAM = """
name = "console test"
[[steps]]
type = "move"
pose_mm_deg = [3.0, 0.0, 2.0, 0.0, 0.0, 0.0]
[[steps]]
type = "dwell"
seconds = 0.1
[[steps]]
type = "move"
pose_mm_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
"""
UNREACHABLE = PROGRAM.replace("[3.0, 0.0, 2.0, 0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0, 60.0, 0.0, 0.0]")


def test_scope_samples_chosen_channels_and_refuses_unknown_ones(client):
    assert client.command("scope", channels=["band_force(3)", "X_FPOS", "accel(z)", "PE(1)"])["ok"]
    frame = client.wait_for(lambda f: f["scope"]["channels"][0] == "band_force(3)")
    force, fpos, accel, pe = frame["scope"]["values"]
    assert 1.0 < force < 300.0 and fpos > 0 and accel == pytest.approx(9.81, abs=0.5) and abs(pe) < 0.1
    reply = client.command("scope", channels=["band_force(9)"])
    assert not reply["ok"] and "band_force(9)" in reply["reason"]


def test_scope_records_to_hdf5(client, server):
    client.command("scope", channels=["band_force(1)", "PE(0)"])
    started = client.command("record_start")
    assert started["ok"]
    client.wait_for(lambda f: f["scope"]["recording"] is not None)
    client.command("enable")
    client.command("jog", axis="z", step=2.0, speed=20.0)
    client.wait_for(lambda f: not f["moving"] and f["time_s"] > 0.3)
    path = client.command("record_stop")["result"]["path"]
    assert path == started["result"]["path"]
    data, _units, period = read_recording(path)
    assert set(data) == {"time", "band_force(1)", "PE(0)"} and len(data["time"]) > 100 and period == 0.001
    assert not client.command("record_stop")["result"]["path"]


def test_recording_refuses_channels_the_data_collection_cannot_take(client):
    client.command("scope", channels=["MST(0)", "TIME"])
    reply = client.command("record_start")
    assert not reply["ok"] and "TIME" in reply["reason"]


def test_program_dry_run_refuses_an_unreachable_step_before_anything_moves(client):
    ok = client.command("program_check", text=PROGRAM)
    assert ok["ok"] and [s["type"] for s in ok["result"]["steps"]] == ["move", "dwell", "move"]
    bad = client.command("program_check", text=UNREACHABLE)
    assert not bad["ok"] and "band_force" in bad["reason"]
    assert not client.command("program_check", text="this is = not [toml")["ok"]


def test_program_runs_with_progress_and_refuses_other_motion_meanwhile(client):
    assert client.command("program_run", text=PROGRAM)["ok"]
    running = client.wait_for(lambda f: f["program"]["running"] and f["program"]["step"] is not None)
    assert running["program"]["name"] == "console test"
    reply = client.command("jog", axis="x", step=1.0, speed=10.0)
    assert not reply["ok"] and "program is running" in reply["reason"]
    done = client.wait_for(lambda f: not f["program"]["running"], timeout=10)
    assert done["program"]["ok"] is True, done["program"]["message"]


def test_estop_stops_a_running_program(client):
    assert client.command("program_run", text=PROGRAM)["ok"]
    client.wait_for(lambda f: f["program"]["running"] and f["moving"])
    client.command("estop")
    done = client.wait_for(lambda f: not f["program"]["running"], timeout=5)
    assert done["program"]["ok"] is False and done["estop"]
