"""The console keeps working while pages come and go: a move goes on, a hold-to-run jog stops."""

from __future__ import annotations

import time


def test_client_disconnects_and_reconnects_mid_move(server, open_client):
    first = open_client(server)
    assert first.command("enable")["ok"]
    assert first.command("jog", axis="x", step=12.0, speed=10.0)["ok"]      # 1.2 s at 10 mm/s
    first.wait_for(lambda f: f["moving"] and f["pose_feedback_mm_deg"][0] > 1.0)
    first.close()
    time.sleep(0.2)
    second = open_client(server)
    moving = second.wait_for(lambda f: f["moving"])
    assert 0.5 < moving["pose_feedback_mm_deg"][0] < 12.0
    done = second.wait_for(lambda f: not f["moving"], timeout=5)
    assert abs(done["pose_feedback_mm_deg"][0] - 12.0) < 0.01
    assert second.command("jog", axis="x", step=2.0, direction=-1, speed=20.0)["ok"]
    assert second.wait_for(lambda f: not f["moving"] and abs(f["pose_command_mm_deg"][0] - 10.0) < 1e-3)


def test_continuous_jog_is_hold_to_run(server, open_client):
    c = open_client(server)
    c.command("enable")
    assert c.command("jog", axis="y", mode="continuous", direction=1, speed=20.0)["ok"]
    start = time.monotonic()
    c.wait_for(lambda f: f["jogging"] and f["moving"])
    stopped = c.wait_for(lambda f: not f["moving"], timeout=3)      # no jog_hold: the dead-man halts it
    assert time.monotonic() - start < 1.5 and not stopped["jogging"]


def test_continuous_jog_of_a_client_that_goes_away_is_halted(server, open_client):
    jogger, watcher = open_client(server), open_client(server)
    jogger.command("enable")
    assert jogger.command("jog", axis="z", mode="continuous", direction=-1, speed=20.0)["ok"]
    watcher.wait_for(lambda f: f["moving"])
    for _ in range(2):
        jogger.command("jog_hold")
        time.sleep(0.1)
    jogger.close()
    watcher.wait_for(lambda f: not f["moving"], timeout=2)
