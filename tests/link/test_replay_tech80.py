"""The older EPICS driver for the SPiiPlus, replayed line for line: epics-motor/motorAcsTech80,
acsTech80App/src/drvSPiiPlus.cc (connect and the poll sequence of ``set_status``), drvSPiiPlus.h
(the query strings) and devSPiiPlus.cc (the move lines ``SPiiPlus_build_trans`` writes), in its
three command modes: DIRECT (``ptp``/``halt`` of the motor), CONNECT (feedback read as ``?FPOSX``)
and BUFFER (an ACSPL+ program per axis, started with ``start <axis>, 1``).

As that driver does, move lines are written without reading their reply (``send_mess``) and every
request flushes what came before; a poll reply containing ``?`` is a communication error.
"""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path

import pytest

from hexaband.control import codes

PROGRAMS = Path(__file__).parent / "programs"
LETTERS = "XYZTABCD"          # the driver's ACSPL_axis[]
MST_INPOSITION, MST_MOVING, MST_ENABLED = 0x10, 0x20, 0x1
FAULT_SRL, FAULT_SLL = 0x20, 0x40


class OldDriver:
    """drvSPiiPlus's side of the wire: CR as input and output end of string."""

    def __init__(self, address: tuple[str, int], mode: str):
        self.sock = socket.create_connection(address, timeout=10)
        self.mode = mode

    def _flush(self) -> None:
        self.sock.setblocking(False)
        try:
            while self.sock.recv(65536):
                pass
        except BlockingIOError:
            pass
        finally:
            self.sock.setblocking(True)
            self.sock.settimeout(10)

    def send_recv(self, line: str) -> str:
        """send_recv_mess: flush, write, read to the first CR."""
        self._flush()
        self.sock.sendall(line.encode() + b"\r")
        reply = b""
        while not reply.endswith(b"\r"):
            reply += self.sock.recv(1)
        return reply[:-1].decode().lstrip(":")

    def send(self, line: str) -> None:
        """send_mess: flush and write; the reply is never read (the next request flushes it). The
        replay lets the reply arrive before the next request, as a poll period (≥ 1/60 s) does for
        the driver against a controller that replies within it."""
        self._flush()
        self.sock.sendall(line.encode() + b"\r")
        pending = b""
        while not pending.endswith(b":"):
            pending += self.sock.recv(1)

    def init(self) -> int:
        """motor_init: ?VR, halt all, ?VR, then ?APOS(n) until an error gives the axis count."""
        assert not self.send_recv("?VR").startswith("?")
        self.send_recv("halt all")
        self.send_recv("?VR")
        axes = 0
        while not self.send_recv(f"?APOS({axes})").startswith("?"):
            axes += 1
        return axes

    def poll(self, axis: int) -> dict[str, str]:
        """set_status: the query list of the mode, stopping at the first error."""
        fpos = f"?FPOS{LETTERS[axis]}" if self.mode == "CONNECT" else f"?FPOS({axis})"
        queries = {"status": f"?D/MST({axis})", "fault": f"?D/FAULT({axis})", "pos": f"?APOS({axis})",
                   "enc": fpos, "vel": f"?FVEL({axis})"}
        if self.mode == "BUFFER":
            queries.update(home=f"?opReq({axis})", done=f"?Done({axis})")
        out = {}
        for key, query in queries.items():
            reply = self.send_recv(query)
            assert reply and "?" not in reply, f"{query} -> {reply!r}: a communication error for the driver"
            out[key] = reply
        return out

    def done(self, axis: int) -> bool:
        state = self.poll(axis)
        if self.mode == "BUFFER":
            return bool(int(state["done"]))
        return bool(int(state["status"]) & MST_INPOSITION) and not int(state["status"]) & MST_MOVING

    def wait_done(self, axis: int, timeout: float = 60.0) -> dict[str, str]:
        end = time.monotonic() + timeout
        time.sleep(0.05)
        while not self.done(axis):
            assert time.monotonic() < end, "the move did not end"
        return self.poll(axis)

    def close(self) -> None:
        self.sock.close()


@pytest.fixture
def old_driver(server):
    drivers = []

    def make(mode: str) -> OldDriver:
        drivers.append(OldDriver(server.address, mode))
        return drivers[-1]

    yield make
    for d in drivers:
        d.close()


def test_direct_mode_moves_stops_and_reads_back(old_driver, server):
    driver = old_driver("DIRECT")
    assert driver.init() == 8
    driver.send_recv("enable(0)")          # ENABLE_TORQUE of each motor record
    for axis in (1, 2, 4, 5, 6):
        driver.send_recv(f"enable({axis})")
    start = float(driver.poll(0)["pos"])
    driver.send(f"VEL0=20;ptp (0), {round(start) + 5};")     # SET_VELOCITY then MOVE_ABS, one message
    state = driver.wait_done(0)
    assert float(state["pos"]) == pytest.approx(round(start) + 5, abs=1e-3)
    assert int(state["status"]) & MST_ENABLED and int(state["fault"]) == 0
    driver.send("VEL0=20;ptp/r (0), -3;")                      # MOVE_REL
    state = driver.wait_done(0)
    assert float(state["pos"]) == pytest.approx(round(start) + 2, abs=1e-3)
    driver.send("VEL0=20;jog/v (0), 5;")                       # JOG: runs until the STOP_AXIS
    time.sleep(0.05)
    assert int(driver.poll(0)["status"]) & MST_MOVING
    driver.send("halt (0);")                                   # STOP_AXIS
    state = driver.wait_done(0)
    assert float(state["pos"]) > round(start) + 2 and driver.send_recv("?VEL(0)") == "20"
    driver.send("disable(1);")                                 # DISABL_TORQUE, ENABLE_TORQUE (CNEN)
    assert not int(driver.poll(1)["status"]) & MST_ENABLED
    driver.send("enable(1);")
    assert int(driver.poll(1)["status"]) & MST_ENABLED


def test_connect_mode_polls_the_axis_letter_names(old_driver, server):
    driver = old_driver("CONNECT")
    driver.init()
    for axis in (0, 1, 2, 4, 5, 6):
        state = driver.poll(axis)
        assert float(state["enc"]) == pytest.approx(float(driver.send_recv(f"?FPOS({axis})")))


def test_a_software_limit_kills_the_motion_and_keeps_the_motors_enabled(old_driver, server):
    driver = old_driver("DIRECT")
    driver.init()
    for axis in (0, 1, 2, 4, 5, 6):
        driver.send_recv(f"enable({axis})")
    length = float(driver.send_recv("?RPOS(0)"))
    assert driver.send_recv(f"SRLIMIT(0)={length + 0.5:.4f}") == ""
    # A move of the platform that winds band 1 out past its software limit.
    for dx in (8, -8):
        driver.send(f"ptp (0), {dx};")
        time.sleep(0.2)
        state = driver.poll(0)
        if int(state["fault"]) & FAULT_SRL:
            break
    state = driver.wait_done(0)                         # in position once killed: the record's DMOV
    assert int(state["fault"]) & FAULT_SRL, state      # the driver's RA_PLUS_LS
    assert int(driver.send_recv("?MERR(0)")) == codes.MERR_SOFT_RIGHT_LIMIT
    for axis in (0, 1, 2, 4, 5, 6):                     # killed, not disabled
        assert int(driver.poll(axis)["status"]) & MST_ENABLED
    driver.send("ptp (0), 0;")                          # back inside: allowed, and the bit clears
    state = driver.wait_done(0)
    assert int(state["fault"]) & FAULT_SRL == 0 and float(state["pos"]) == pytest.approx(0, abs=1e-3)


def _buffer_mode_file() -> str:
    """The driver's install (its README): buffer N holds the axis program for axis N, buffer 8 the
    stop routines, in one exported program file."""
    axis = (PROGRAMS / "epics_axis.prg").read_text()
    parts = ["#/ Controller version = 3.10", "#/ Date = 24/12/2026 06:00", "#/ User remarks = #0"]
    for n in (0, 1, 2, 4, 5, 6):
        parts += ([] if n == 0 else [f"#{n}"]) + [axis.replace("{AXIS}", str(n))]
    parts += ["#8", (PROGRAMS / "epics_stop.prg").read_text()]
    return "\n".join(parts)


def test_buffer_mode_runs_the_driver_program(old_driver, server):
    with server.twin.locked():
        assert server.controller.load_program_file(_buffer_mode_file()) == [0, 1, 2, 4, 5, 6, 8]
    driver = old_driver("BUFFER")
    driver.init()
    with server.twin.locked():
        assert "Buffer 4: Axis: 4" in server.controller.programs.display
        server.controller.enable()
    start = float(driver.poll(0)["pos"])
    # MOVE_ABS: SET_VELOCITY, SET_ACCEL and the buffer's variables in one message, then GO alone.
    driver.send(f"VEL0=20;ACC0=400;Done(0)=0;target_pos(0)={round(start) + 4};opReq(0)=1;")
    driver.send("start 0, 1")
    state = driver.wait_done(0)
    assert float(state["pos"]) == pytest.approx(round(start) + 4, abs=1e-3)
    assert int(driver.send_recv("?moves(0)")) == 1 and int(state["home"]) == 0
    driver.send("Done(0)=0;target_pos(0)=-2;opReq(0)=2;")          # MOVE_REL
    driver.send("start 0, 1")
    state = driver.wait_done(0)
    assert float(state["pos"]) == pytest.approx(round(start) + 2, abs=1e-3)
    # JOG, then STOP_AXIS through the stop buffer's autoroutine.
    driver.send("Done(0)=0;jog_vel(0)=5; opReq(0)=3;")
    driver.send("start 0,1")
    time.sleep(0.1)
    driver.send("Done(0)=0;stop_all(0)=1;")
    state = driver.wait_done(0)
    assert int(driver.send_recv("?stop_all(0)")) == 0
    assert int(state["status"]) & MST_ENABLED and not int(state["status"]) & MST_MOVING


@pytest.mark.skipif(not os.environ.get("HEXABAND_TECH80_PRG"), reason="set HEXABAND_TECH80_PRG to the driver's "
                    "SPiiPlus_EPICS.prg to run its own program (not part of this repository)")
def test_the_drivers_shipped_program_serves_a_buffer_mode_move(server):
    """The driver's SPiiPlus_EPICS.prg as it ships: buffer 0 (axis 0) and buffer 8."""
    text = Path(os.environ["HEXABAND_TECH80_PRG"]).read_text(errors="replace")
    with server.twin.locked():
        assert server.controller.load_program_file(text) == [0, 8]
    driver = OldDriver(server.address, "BUFFER")
    try:
        driver.init()
        with server.twin.locked():
            server.controller.wait_program(0, timeout=5)      # its AUTOEXEC configures the axis
            server.controller.enable()
        start = float(driver.poll(0)["pos"])
        driver.send("VEL0=20;ACC0=400;Done(0)=0;target_pos(0)=3;opReq(0)=2;")
        driver.send("start 0, 1")
        assert float(driver.wait_done(0)["pos"]) == pytest.approx(start + 3, abs=1e-3)
    finally:
        driver.close()


def test_protect_mode_covers_the_axis_suffixed_names(robot):
    """--protect refuses SRLIMIT0= and FDEF0= as it refuses SRLIMIT(0)=; VEL0= stays allowed."""
    from hexaband.link.server import TwinServer

    with TwinServer(robot, port=0, realtime=False, protect=True) as srv:
        driver = OldDriver(srv.address, "DIRECT")
        try:
            before = driver.send_recv("?SRLIMIT(0)")
            for line in ("SRLIMIT0=1", "fdef0=0", "FDEF(0).#SRL = 0", "VEL0=20;SRLIMITX=1"):
                assert driver.send_recv(line) == f"?{codes.PROTECTED}", line
            assert driver.send_recv("?SRLIMIT(0)") == before and driver.send_recv("?FDEF(0)") == "-1"
            assert driver.send_recv("VEL0=20") == "" and driver.send_recv("?VEL0") == "20"
        finally:
            driver.close()
