"""An outside SPiiPlus client, replayed byte for byte: what the EPICS motorAcsMotion driver
(acsMotionApp/src/SPiiPlusDriver.cpp, SPiiPlusCommDriver.cpp, SPiiPlusBinComm.cpp) sends on connect,
on every poll and for a move, a stop and a jog, with its replies parsed the way that driver parses
them: text replies read up to the first CR (its input end-of-string), the rest flushed before the
next request, a reply starting with ``?`` an error; binary replies read as exactly data + 5 bytes,
an error when byte 4 is ``?`` and byte 9 is CR, bit 7 of byte 3 meaning another slice follows.
"""

from __future__ import annotations

import math
import socket
import struct
import time

import pytest

from hexaband.control import codes

AXES = 8          # the driver's numAxes: it addresses axes 0 .. numAxes-1


class Driver:
    """The driver's side of the wire (asyn octet port with CR as input and output end-of-string)."""

    def __init__(self, address: tuple[str, int]):
        self.sock = socket.create_connection(address, timeout=10)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sent: list[bytes] = []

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

    def text(self, line: str) -> str:
        """writeReadController: flush, write line + CR, read to the first CR."""
        self._flush()
        data = line.encode() + b"\r"
        self.sent.append(data)
        self.sock.sendall(data)
        reply = b""
        while not reply.endswith(b"\r"):
            reply += self.sock.recv(1)
        return reply[:-1].decode()

    def ack(self, line: str) -> None:
        """writeReadAck: an error is a reply starting with '?'."""
        reply = self.text(line)
        assert not reply.startswith("?"), f"{line!r} -> {reply}"

    def number(self, line: str) -> float:
        """writeReadDouble / writeReadInt: stringstream >> value of the reply."""
        reply = self.text(line)
        assert not reply.startswith("?"), f"{line!r} -> {reply}"
        return float(reply.split()[0])

    def _binary(self, command: bytes, in_bytes: int) -> tuple[bytes, bool]:
        self._flush()
        self.sent.append(command)
        self.sock.sendall(command)
        packet = b""
        while len(packet) < 4:
            packet += self.sock.recv(4 - len(packet))
        n = packet[2] | (packet[3] & 0x7F) << 8
        want = min(in_bytes, n + 5)
        while len(packet) < want:
            packet += self.sock.recv(want - len(packet))
        if packet[4:5] == b"?" and packet[9:10] == b"\r":            # binaryErrorCheck
            raise AssertionError(f"binary error {packet[5:9].decode()} for {command!r}")
        return packet[4:-1], bool(packet[3] & 0x80)

    def array(self, var: str, real: bool) -> list[float]:
        """getDoubleArray / getIntegerArray of var(0, numAxes-1)(0, 0), slices joined."""
        size = 8 if real else 4
        text = f"{var}(0,{AXES - 1})(0,0)".encode()
        data_bytes = AXES * size
        cmd = (0xF0 if real else 0xF1) if data_bytes <= 1400 else (0x41 if real else 0x44)
        body = b"%??" + bytes([size]) + text
        data, more = self._binary(bytes([0xD3, cmd, len(body) & 0xFF, len(body) >> 8]) + body + b"\xd6",
                                  min(data_bytes, 1400) + 5)
        assert not more
        return list(struct.unpack(f"<{AXES}{'d' if real else 'i'}", data))

    def global_array(self, var: str, rows: int, cols: int) -> list[list[float]]:
        """getDoubleArray(var, 0, rows-1, 0, cols-1) of a 2-D global (readbackProfile): a sliced
        read, 41 then 42 with %N for slice N while bit 7 of the reply's length says more follow."""
        text = f"{var}(0,{rows - 1})(0,{cols - 1})".encode()
        total = rows * cols * 8
        data, more, n = b"", True, 0
        while more:
            body = (f"%{n}".encode() if n else b"") + b"%??" + bytes([8]) + text
            cmd = (0x42 if n else 0x41) if total > 1400 else 0xF0
            part, more = self._binary(bytes([0xD3, cmd, len(body) & 0xFF, len(body) >> 8]) + body + b"\xd6",
                                      min(total - len(data), 1400) + 5)
            data += part
            n += 1
        values = struct.unpack(f"<{rows * cols}d", data)
        return [list(values[r * cols:(r + 1) * cols]) for r in range(rows)]

    def close(self) -> None:
        self.sock.close()


def connect(driver: Driver) -> dict[str, list[float]]:
    """SPiiPlusController's constructor and initializeProfile(2000)."""
    firmware = driver.text("?VR")
    assert firmware and not firmware.startswith("?")
    setup = {"MFLAGS": driver.array("MFLAGS", False), "STEPF": driver.array("STEPF", True),
             "EFAC": driver.array("EFAC", True), "E2FAC": driver.array("E2FAC", True),
             "E_TYPE": driver.array("E_TYPE", False), "E2_TYPE": driver.array("E2_TYPE", False)}
    for axis in range(AXES):
        if setup["E_TYPE"][axis] > 4:
            driver.ack(f"FCLEAR {axis}")
    for i in range(8):
        driver.ack(f"#VGV DC_DATA_{i + 1}")
        driver.ack(f"GLOBAL REAL DC_DATA_{i + 1} (3)(2000)")
    return setup


def poll(driver: Driver) -> dict[str, list[float]]:
    """SPiiPlusController::poll: every value by a binary array read."""
    reals = ["APOS", "RPOS", "EPOS", "FPOS", "F2POS", "ROFFS", "EOFFS", "E2OFFS", "E_AOFFS"]
    ints = ["AST", "MST", "FAULT", "MFLAGS"]
    out = {v: driver.array(v, True) for v in reals}
    out.update({v: driver.array(v, False) for v in ints})
    out.update({v: driver.array(v, True) for v in ["XVEL", "XACC"]})
    return out


def moving(state: dict[str, list[float]], axis: int) -> bool:
    return bool(int(state["MST"][axis]) & (1 << 5))


def wait_done(driver: Driver, axis: int, timeout: float = 20.0) -> dict[str, list[float]]:
    end = time.monotonic() + timeout
    state = poll(driver)
    while moving(state, axis):
        assert time.monotonic() < end, "the axis did not stop"
        state = poll(driver)
    # One poll is not one instant: APOS was read before MST saw the end, so poll once more (as the
    # driver's poller does).
    return poll(driver)


@pytest.fixture
def driver(server):
    d = Driver(server.address)
    yield d
    d.close()


@pytest.fixture
def paced_driver(realtime_server):
    """The driver against a twin paced to the wall clock, as a controller is: a stop sent half-way
    through a move lands half-way (an unpaced twin finishes a 0.5 s move in milliseconds)."""
    d = Driver(realtime_server.address)
    yield d, realtime_server
    d.close()


def test_connect_reads_the_setup(driver):
    setup = connect(driver)
    assert setup["STEPF"] == setup["EFAC"]           # resolution = STEPF for a non-brushless motor
    assert all(t in (0, 1) for t in setup["E_TYPE"]) and setup["E2_TYPE"] == [0] * AXES
    state = poll(driver)
    assert not any(moving(state, a) for a in range(AXES))
    assert state["AST"] == state["MST"]


def test_move_stop_and_jog_as_the_driver_sends_them(paced_driver):
    driver, server = paced_driver
    connect(driver)
    for axis in range(AXES):                          # setClosedLoop(true) of each axis
        driver.ack(f"ENABLE {axis}")
    state = poll(driver)
    assert all(int(state["MST"][a]) & 1 for a in (0, 1, 2, 4, 5, 6))
    x0 = state["APOS"][0]
    # move(): ACC, DEC, VEL, then PTP, all in controller units (the driver's steps × STEPF; here mm)
    driver.ack(f"ACC(0)={400.0:g}")
    driver.ack(f"DEC(0)={400.0:g}")
    driver.ack(f"VEL(0)={20.0:g}")
    driver.ack(f"PTP/r 0, {5.0:g}")
    state = poll(driver)
    assert moving(state, 0)
    state = wait_done(driver, 0)
    assert state["APOS"][0] == pytest.approx(x0 + 5.0, abs=1e-3)
    # a long move stopped half-way: stop() sends HALT
    driver.ack(f"PTP 0, {x0 + 15.0:g}")
    while poll(driver)["APOS"][0] < x0 + 8.0:
        pass
    driver.ack("HALT 0")
    state = wait_done(driver, 0)
    assert x0 + 8.0 < state["APOS"][0] < x0 + 15.0 - 1e-3
    # moveVelocity(): ACC, DEC, then JOG/v with |speed| and the direction
    here = state["APOS"][0]
    driver.ack(f"ACC(0)={400.0:g}")
    driver.ack(f"DEC(0)={400.0:g}")
    driver.ack(f"JOG/v 0, {10.0:g}, -")
    assert moving(poll(driver), 0)
    while poll(driver)["APOS"][0] > here - 1.0:
        pass
    driver.ack("HALT 0")
    state = wait_done(driver, 0)
    assert state["APOS"][0] < here - 1.0
    assert all(int(f) == 0 for f in state["FAULT"])
    with server.twin.locked():
        assert server.controller.faults == []


def test_profile_move_as_the_driver_sends_it(driver):
    """runProfile with two axes and three points: PTP/m to the start, DC, GO, PATH/tw, POINTs with
    times, ENDS, GO, GSFREE polls, PTP/m to the end."""
    connect(driver)
    for axis in range(AXES):
        driver.ack(f"ENABLE {axis}")
    x0, y0 = poll(driver)["APOS"][:2]
    driver.ack(f"PTP/m (0,1), {x0 + 1:g},{y0:g}")
    wait_done(driver, 0)
    driver.ack("FILL(0,DC_DATA_1)")
    driver.ack("DC/sw 0,DC_DATA_1,2000,1,FPOS(0),PE(0),TIME")
    driver.ack("GO (0,1)")
    driver.ack("PATH/tw (0,1)")
    for k, (dx, dy) in enumerate([(1.5, 0.2), (2.0, 0.4), (2.5, 0.4)]):
        driver.ack(f"POINT (0,1), {x0 + dx:g},{y0 + dy:g}, 100")
    driver.ack("ENDS (0,1)")
    driver.ack("GO (0,1)")
    free = driver.number("?GSFREE(0)")
    assert 0 <= free <= 50
    deadline = time.monotonic() + 20
    while driver.number("?GSFREE(0)") < 50:
        assert time.monotonic() < deadline
    state = wait_done(driver, 0)
    assert state["APOS"][0] == pytest.approx(x0 + 2.5, abs=1e-3)
    assert state["APOS"][1] == pytest.approx(y0 + 0.4, abs=1e-3)
    for i in range(1, 2):
        driver.ack(f"STOPDC/s {i - 1}")
    rows = driver.text("?DC_DATA_1(0)(0)")
    assert not rows.startswith("?")


def test_unknown_variable_gets_the_error_frame(driver):
    with pytest.raises(AssertionError, match=f"binary error {codes.UNDEFINED_VARIABLE}"):
        driver.array("NO_SUCH", True)
    assert driver.text("?VR") == codes.FIRMWARE_VERSION


def _profile(x0: float, c0: float, n: int) -> list[tuple[float, float]]:
    """n points of a smooth profile of X (mm) and C (deg) from (x0, c0), 10 ms apart."""
    return [(x0 + 2.0 * (1 - math.cos(math.pi * k / n)), c0 + 1.0 * math.sin(math.pi * k / n)) for k in range(1, n + 1)]


def test_profile_points_stream_as_the_controller_consumes_them(paced_driver):
    """runProfile with more points than the controller's 50 places: 50 POINTs, GO (motion starts),
    then ?GSFREE every 0.1 s and as many POINTs as it reports free, ENDS, and the wait for the last
    points. One deviation from the driver: it sends GSFREE points even past the profile's end (from
    its zeroed array); the replay stops at the profile's end."""
    driver, server = paced_driver
    connect(driver)
    for axis in range(AXES):
        driver.ack(f"ENABLE {axis}")
    x0, c0 = poll(driver)["APOS"][0], poll(driver)["APOS"][6]
    points = _profile(x0, c0, 160)
    for i, axis in enumerate((0, 6)):                 # one data collection per profile axis
        driver.ack(f"FILL(0,DC_DATA_{i + 1})")
        driver.ack(f"DC/sw {axis},DC_DATA_{i + 1},2000,1,FPOS({axis}),PE({axis}),TIME")
    driver.ack("GO (0,6)")
    driver.ack("PATH/tw (0,6)")
    for k in range(50):
        driver.ack(f"POINT (0,6), {points[k][0]:g},{points[k][1]:g}, 10")
        assert driver.number("?GSFREE(0)") == 49 - k     # each POINT takes a place
    assert driver.text(f"POINT (0,6), {points[50][0]:g},{points[50][1]:g}, 10") == f"?{codes.BAD_ARGUMENT}"
    assert not moving(poll(driver), 0)                # held by /w until GO
    driver.ack("GO (0,6)")
    assert moving(poll(driver), 0)                    # the motion starts at GO
    loaded, seen_free = 50, []
    while loaded < len(points):
        time.sleep(0.1)
        free = int(driver.number("?GSFREE(0)"))
        seen_free.append(free)
        for k in range(loaded, min(loaded + free, len(points))):
            driver.ack(f"POINT (0,6), {points[k][0]:g},{points[k][1]:g}, 10")
        loaded = min(loaded + free, len(points))
    driver.ack("ENDS (0,6)")
    assert any(0 < f < 50 for f in seen_free)         # places free up as the points run, not all at once
    deadline = time.monotonic() + 10
    while driver.number("?GSFREE(0)") < 50:
        assert time.monotonic() < deadline
        time.sleep(0.1)
    state = wait_done(driver, 0)
    assert state["APOS"][0] == pytest.approx(points[-1][0], abs=1e-3)
    assert state["APOS"][6] == pytest.approx(points[-1][1], abs=1e-3)
    for axis in (0, 6):
        driver.ack(f"STOPDC/s {axis}")
    # readbackProfile: both collections ran side by side, each into its own array.
    data = [driver.global_array(f"DC_DATA_{i + 1}", 3, 2000) for i in (0, 1)]
    for i, (fpos, pe, times) in enumerate(data):
        n = sum(1 for t in times if t > 0)
        assert n > 1000, f"DC_DATA_{i + 1} holds {n} samples"
        assert all(b - a == pytest.approx(1.0) for a, b in zip(times[:n - 1], times[1:n]))   # 1 ms apart
        # each its own axis: the last sample is that axis's motor feedback now (settling: 1 µm)
        assert fpos[n - 1] == pytest.approx(state["FPOS"][(0, 6)[i]], abs=1e-3)
    assert data[0][2][:100] == data[1][2][:100]       # started together, at the GO
    # The twist about z winds bands 1 and 6 differently: not one array copied.
    spread = max(abs((a - data[0][0][0]) - (b - data[1][0][0])) for a, b in zip(data[0][0][:1500], data[1][0][:1500]))
    assert spread > 0.5, f"FPOS(0) and FPOS(6) change alike within {spread:.3g} mm"


def test_a_refused_move_leaves_its_code_in_merr(driver):
    connect(driver)
    for axis in range(AXES):
        driver.ack(f"DISABLE {axis}")
    assert driver.text("PTP/r 0, 1") == f"?{codes.MOTOR_DISABLED}"
    state = poll(driver)
    merr = driver.array("MERR", False)
    assert merr[0] == codes.MOTOR_DISABLED and merr[1] == 0
    assert state["FAULT"][0] == 0                     # a refusal is not a fault
    for axis in range(AXES):
        driver.ack(f"ENABLE {axis}")
    driver.ack("PTP/r 0, 1")                          # the next accepted move clears it
    assert driver.array("MERR", False)[0] == 0
