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
