"""Commands are validated on the server: refused with their reason, and then nothing moves."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest


def _still(client, seconds: float = 0.3) -> tuple[list[float], list[float]]:
    first = client.next_frame()
    time.sleep(seconds)
    last = client.next_frame()
    assert not last["moving"]
    return first["pose_command_mm_deg"], last["pose_command_mm_deg"]


@pytest.mark.parametrize("cmd, args, words", [
    ("jog", {"axis": "x", "step": 500.0, "speed": 10.0}, ["step 500 mm", "≤ 50 mm"]),
    ("jog", {"axis": "a", "step": 30.0, "speed": 5.0}, ["step 30 deg", "≤ 10 deg"]),
    ("jog", {"axis": "x", "step": 1.0, "speed": 5000.0}, ["speed 5000 mm/s", "VEL 100 mm/s"]),
    ("jog", {"axis": "x", "step": 1.0, "speed": -1.0}, ["speed", "greater than 0"]),
    ("jog", {"axis": "q", "step": 1.0}, ["axis"]),
    ("move_to", {"pose_mm_deg": [0, 0, 0, 60, 0, 0]}, ["band_force", "static tension"]),
    ("move_to", {"pose_mm_deg": [0, 0, 0, 0, 0]}, ["pose_mm_deg", "at least 6"]),
    ("move_to", {"pose_mm_deg": [0, 0, 5000, 0, 0, 0], "frame": "absolute"}, ["refused"]),
    ("frobnicate", {}, ["frobnicate"]),
])
def test_out_of_range_command_is_refused_with_its_reason_and_nothing_moves(client, cmd, args, words):
    assert client.command("enable")["ok"]
    client.next_frame()                      # may have been built before the enable took effect
    before = client.next_frame()["pose_command_mm_deg"]
    reply = client.command(cmd, **args)
    assert not reply["ok"]
    for word in words:
        assert word in reply["reason"], reply["reason"]
    first, last = _still(client)
    assert np.allclose(first, before, atol=1e-9) and np.allclose(last, before, atol=1e-9)


def test_non_finite_value_is_refused(client):
    client.command("enable")
    client.ws.send('{"id": 99, "cmd": "jog", "axis": "x", "step": NaN}')
    while True:
        message = json.loads(client.ws.recv(timeout=5))
        if message["type"] == "reply":
            break
    assert not message["ok"] and "NaN is not JSON: give a finite number" in message["reason"]


def test_motion_before_enable_is_refused_by_the_controller(client):
    reply = client.command("jog", axis="x", step=1.0, speed=10.0)
    assert not reply["ok"] and "enabled" in reply["reason"]


def test_preview_names_the_broken_constraints_before_anything_is_sent(client):
    bad = client.command("preview", pose_mm_deg=[0, 0, 0, 60, 0, 0])["result"]
    assert not bad["ok"] and any("band_force" in r for r in bad["reasons"])
    good = client.command("preview", pose_mm_deg=[10, 0, 5, 0, 0, 0])["result"]
    assert good["ok"] and good["reasons"] == []
    assert good["target_mm_deg"][0] == pytest.approx(10.0) and good["target_mm_deg"][2] == pytest.approx(-595.0)


def test_move_to_jog_and_home(client):
    assert client.command("enable")["ok"]
    assert client.command("move_to", pose_mm_deg=[4, 0, 0, 0, 0, 0])["ok"]
    client.wait_for(lambda f: not f["moving"] and abs(f["pose_feedback_mm_deg"][0] - 4) < 0.01, timeout=5)
    assert client.command("jog", axis="c", step=1.0, speed=10.0)["ok"]
    client.wait_for(lambda f: not f["moving"] and abs(f["pose_feedback_mm_deg"][5] - 1) < 0.01, timeout=5)
    assert client.command("home")["ok"]
    frame = client.wait_for(lambda f: all(a["homed"] for a in f["axes"]), timeout=5)
    assert np.allclose(frame["pose_command_mm_deg"], client.model["home_mm_deg"], atol=1e-6)


def test_estop_latches_and_only_clear_faults_and_enable_restore_motion(client):
    client.command("enable")
    assert client.command("estop")["ok"]
    # The console latches at once; the twin's cycle then latches ES on every axis, stops and disables.
    # A frame sent between the two shows the latch with nothing moving yet: wait for the axes' ES.
    frame = client.wait_for(lambda f: f["estop"] and all(a["faults"]["ES"] for a in f["axes"]) and not f["moving"])
    assert not any(a["enabled"] for a in frame["axes"])
    assert "emergency stop latched" in client.command("enable")["reason"]
    assert client.command("clear_faults")["ok"] and client.command("enable")["ok"]
    assert client.command("jog", axis="y", step=1.0, speed=10.0)["ok"]
