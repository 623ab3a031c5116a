"""The IOC in front of a controller on the link (the twin's TCP server): the same PVs, readback
within a micrometre, and the IOC's own E-stop latch where software cannot raise the input."""

from __future__ import annotations

import time

from .conftest import caget, epics, message

UM = 1e-3   # mm


def test_a_controller_on_the_link_moves_reads_back_and_latches_the_emergency_stop(link_ioc):
    p = link_ioc
    start = caget(p + "X.RBV")
    assert epics.caput(p + "X.VAL", start + 2.0, wait=True, timeout=30) == 1
    assert abs(caget(p + "X.RBV", use_monitor=False) - (start + 2.0)) <= UM
    epics.caput(p + "ESTOP", 1, wait=True)
    time.sleep(0.2)
    assert caget(p + "ESTOP", use_monitor=False) == 1
    epics.caput(p + "X.VAL", start, wait=True, timeout=10)
    assert "emergency stop latched" in message(p)
    assert caget(p + "X.SEVR", use_monitor=False) == 2
    assert abs(caget(p + "X.RBV", use_monitor=False) - (start + 2.0)) <= UM
    epics.caput(p + "CLEAR", 1, wait=True)
    time.sleep(0.2)
    assert caget(p + "ESTOP", use_monitor=False) == 0
    assert epics.caput(p + "X.VAL", start, wait=True, timeout=30) == 1
    assert caget(p + "X.SEVR", use_monitor=False) == 0


def test_a_lost_controller_puts_every_positioner_in_comm_alarm(link_ioc, sim_server):
    sim_server.kill()
    sim_server.wait(timeout=10)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and caget(link_ioc + "A.STAT", use_monitor=False) != 9:   # COMM
        time.sleep(0.2)
    assert caget(link_ioc + "A.SEVR", use_monitor=False) == 3                                 # INVALID
    assert "controller poll failed" in message(link_ioc)
