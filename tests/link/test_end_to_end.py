"""End to end over TCP against the twin server: connect, enable, move, read back, a fault, and the
watchdog killing motion after the host dies with its links (a client process killed with SIGKILL)."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import numpy as np

import hexaband

TIMEOUT_S = 0.5          # watchdog timeout
HOST_SCRIPT = textwrap.dedent("""
    import sys, time
    import hexaband
    ctl = hexaband.connect(sys.argv[1])
    ctl.enable()
    ctl.start_watchdog({timeout})
    ctl.move_to(ctl.robot.home_pose + [0.0, 0.0, 0.15, 0.0, 0.0, 0.0], limits={{"translation_velocity": 20.0}})
    print("moving", flush=True)
    time.sleep(60)
""")


def test_connect_move_read_back_fault_and_recover(server, robot):
    """Over the link: enable, a PTP that ends where commanded (feedback within 50 µm), variables read
    back, a critical-position-error fault provoked by a tiny CERRV that latches (FAULT bit, MERR 5023),
    refuses motion, and clears with FCLEAR and ENABLE."""
    with hexaband.connect(server.url, robot=robot) as ctl:
        ctl.enable()
        target = robot.home_pose + np.array([0.02, -0.01, 0.03, 0.0, np.radians(5.0), 0.0])
        ctl.move_to(target)
        ctl.wait()
        ctl.sleep(0.3)
        state = ctl.state()
        assert np.abs(state.pose_feedback[:3] - target[:3]).max() < 50e-6
        assert abs(ctl.read("X_APOS") - target[0] * 1e3) < 1e-9
        assert not ctl.faults
        ctl.write("CERRV(0)", 1e-4)                       # mm: far below any following error of a move
        ctl.move_to(robot.home_pose)
        ctl.wait()
        faults = ctl.faults
        assert faults and faults[0].axis == 0 and "CPE" in faults[0].names and faults[0].code == 5023
        assert not np.any(ctl.enabled)
        ctl.write("CERRV(0)", 2.0)
        ctl.clear_faults()
        ctl.enable()
        ctl.move_to(robot.home_pose)
        ctl.wait()
        assert not ctl.faults


def test_watchdog_kills_motion_when_the_host_dies(realtime_server, until):
    """A host process starts the watchdog and a 7.5 s move, then is killed (SIGKILL: its links drop,
    its heartbeat stops); the twin stops moving within the timeout plus the stop, and the watchdog
    disables the motors."""
    host = subprocess.Popen([sys.executable, "-c", HOST_SCRIPT.format(timeout=TIMEOUT_S), realtime_server.url],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert host.stdout.readline().strip() == "moving"
        twin = realtime_server.controller

        def moving() -> bool:
            with realtime_server.twin.locked():
                return twin.moving

        assert moving()
        host.send_signal(signal.SIGKILL)
        host.wait(timeout=10)
        wall = time.monotonic()
        assert until(lambda: not moving(), timeout=5.0)
        stopped_after = time.monotonic() - wall
        assert stopped_after < TIMEOUT_S + 1.0, f"motion went on {stopped_after:.2f} s after the host died"
        assert until(lambda: not np.any(twin.enabled), timeout=5.0)
        with realtime_server.twin.locked():
            assert not twin.faults
    finally:
        if host.poll() is None:
            host.kill()
