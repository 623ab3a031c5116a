"""The console on a controller over the link (acs://): the same views, E-stop as KILL plus a latch."""

from __future__ import annotations

import pytest

import hexaband
from hexaband.link import TwinServer


@pytest.fixture
def twin_server():
    with TwinServer(hexaband.load_robot(), port=0, realtime=True) as server:
        yield server


def test_console_over_the_link_jogs_and_latches_its_estop(twin_server, make_server, open_client):
    console = make_server(controller=twin_server.url)
    c = open_client(console)
    assert c.model["controller"].startswith("acs://")
    assert c.command("enable")["ok"]
    assert c.command("jog", axis="y", step=10.0, speed=10.0)["ok"]
    c.wait_for(lambda f: f["moving"] and f["pose_feedback_mm_deg"][1] > 0.5, timeout=5)
    assert c.command("estop")["ok"]
    frame = c.wait_for(lambda f: f["estop"] and not f["moving"], timeout=5)
    assert frame["pose_feedback_mm_deg"][1] < 9.5
    reply = c.command("jog", axis="y", step=1.0, speed=10.0)
    assert not reply["ok"] and "emergency stop latched" in reply["reason"]
    assert c.command("clear_faults")["ok"]
    assert c.command("jog", axis="y", step=1.0, speed=10.0)["ok"]


def test_terminal_buffers_and_override_over_the_link(twin_server, make_server, open_client):
    console = make_server(controller=twin_server.url)
    c = open_client(console)
    reply = c.command("terminal", line="?APOS(0)")
    assert reply["ok"] and float(reply["result"]["reply"]) == pytest.approx(0.0, abs=1e-3)
    bad = c.command("terminal", line="?NO_SUCH_VAR_XYZ")
    assert not bad["ok"] and bad["result"]["code"] == 1064 and "NO_SUCH_VAR_XYZ" in bad["reason"]
    assert c.command("buffer_load", buffer=2, text="GLOBAL REAL G2\nG2 = 7\nSTOP\n")["ok"]
    failed = c.command("buffer_load", buffer=2, text="REAL V1\nV1 = 1 +\n")
    assert not failed["ok"] and failed["result"]["line"] == 2
    assert c.command("buffer_load", buffer=2, text="GLOBAL REAL G2\nG2 = 7\nSTOP\n")["ok"]
    assert c.command("buffer_start", buffer=2)["ok"]
    c.wait_for(lambda f: True)
    assert float(c.command("terminal", line="?G2")["result"]["reply"]) == 7.0
    assert "G2 = 7" in c.command("buffer_list")["result"][2]["text"]
    zero = c.command("override", percent=0.0)
    assert not zero["ok"] and "cannot hold a running move" in zero["reason"]
    assert c.command("override", percent=50.0)["ok"]
    assert c.command("enable")["ok"]
    assert c.command("move_to", pose_mm_deg=[20, 0, 0, 0, 0, 0])["ok"]
    start = c.wait_for(lambda f: f["moving"])["time_s"]
    end = c.wait_for(lambda f: not f["moving"], timeout=5)["time_s"]
    assert end - start > 0.5                                # 0.35 s at 100 %: the profile is scaled
    refused = c.command("reference")
    assert not refused["ok"] and "twin" in refused["reason"]
