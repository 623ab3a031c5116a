"""The server's limits and modes: binary writes and slices, the connection limit, --protect, --log."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from hexaband.control import codes
from hexaband.link import TwinServer
from hexaband.link.binary import read_request, write_request


def frame_reply(t) -> tuple[bytes, bytes]:
    while len(t.pending) < 4:
        t.pending += t.sock.recv(65536)
    n = t.pending[2] | (t.pending[3] & 0x7F) << 8
    while len(t.pending) < n + 5:
        t.pending += t.sock.recv(65536)
    head, data, t.pending = t.pending[:4], t.pending[4:4 + n], t.pending[n + 5:]
    return head, data


def test_binary_reads_equal_the_text_queries(terminal):
    t = terminal()
    t.send(read_request("FPOS", 0, 7))
    head, data = frame_reply(t)
    assert head[:2] == b"\xe3\xf0" and len(data) == 64
    values = struct.unpack("<8d", data)
    assert values == pytest.approx([float(t.ask(f"?FPOS({a})")) for a in range(8)], rel=1e-14)
    t.send(read_request("FAULT", 0, 7, real=False))
    head, data = frame_reply(t)
    assert head[:2] == b"\xe3\xf1" and struct.unpack("<8i", data) == (0,) * 8


def test_a_large_array_comes_in_slices(terminal):
    t = terminal()
    assert t.ask("GLOBAL REAL BIG(300)") == ""
    assert t.ask("BIG(299) = 7.5") == ""
    t.send(read_request("BIG", 0, 299))
    head, first = frame_reply(t)
    assert head[1] == 0x41 and head[3] & 0x80 and len(first) == 1400
    t.send(read_request("BIG", 0, 299, slice_no=1))
    head, second = frame_reply(t)
    assert head[1] == 0x42 and not head[3] & 0x80 and len(second) == 2400 - 1400
    values = np.frombuffer(first + second, dtype="<f8")
    assert values[299] == 7.5 and np.count_nonzero(values) == 1


def test_binary_write_is_acknowledged(terminal):
    t = terminal()
    t.send(write_request("VEL", 0, np.array([11.0, 12.0])))
    while len(t.pending) < 2:
        t.pending += t.sock.recv(64)
    assert t.pending[:2] == b"\xe9\xf2"
    t.pending = t.pending[2:]
    assert t.ask("?VEL(1)") == "12"


def test_error_frame_is_eleven_bytes(terminal):
    t = terminal()
    t.send(read_request("NO_SUCH_THING", 0, 7))
    head, data = frame_reply(t)
    assert head == b"\xe3\xf0\x06\x00" and data == f"?{codes.UNDEFINED_VARIABLE}\r".encode()
    assert t.ask("?1+1") == "2"


def test_one_connection_too_many_is_refused(robot, terminal_at):
    with TwinServer(robot, port=0, realtime=False, max_connections=2) as server:
        a, b = terminal_at(server.address), terminal_at(server.address)
        assert a.ask("?1") == "1" and b.ask("?2") == "2"
        c = terminal_at(server.address)
        assert c.reply() == f"?{codes.TOO_MANY_CONNECTIONS}"
        with pytest.raises((ConnectionError, OSError)):
            c.ask("?3")
        a.close()
        for _ in range(100):                     # the server notices the closed socket
            d = terminal_at(server.address)
            try:
                if d.ask("?4") == "4":
                    break
            except (ConnectionError, OSError):
                pass
        else:
            pytest.fail("a freed slot was not given to a new client")


@pytest.mark.parametrize("line", ["FMASK(0)=0", "FMASK(0).#CPE=0", "X_SRLIMIT=1", "FDEF(2)=0", "SLLIMIT(1) = -5"])
def test_protect_refuses_writes_to_safety_and_configuration(robot, terminal_at, line):
    with TwinServer(robot, port=0, realtime=False, protect=True) as server:
        t = terminal_at(server.address)
        before = t.ask("?FMASK(0)")
        assert t.ask(line) == f"?{codes.PROTECTED}"
        assert "protect" in t.ask(f"??{codes.PROTECTED}")
        assert t.ask("?FMASK(0)") == before
        assert t.ask("VEL(0)=50") == "" and t.ask("?FMASK(0)") == before      # other writes go on


def test_protect_refuses_programs_and_binary_writes_too(robot, terminal_at):
    with TwinServer(robot, port=0, realtime=False, protect=True) as server:
        t = terminal_at(server.address)
        t.send("#1W\rFMASK(0) = 0\rSTOP\r#\r")
        assert t.reply() == ""                       # loaded; its write is refused where it runs
        assert t.ask("START 1") == ""
        for _ in range(200):
            if t.ask("#1S").startswith("0 "):
                break
        assert t.ask("#1S").split()[2] == str(codes.PROTECTED)
        t.send(write_request("FMASK", 0, np.array([0]), real=False))
        head, data = frame_reply(t)
        assert data == f"?{codes.PROTECTED}\r".encode()
        assert float(t.ask("?FMASK(0)")) != 0


def test_log_has_a_line_per_connection_and_command(robot, terminal_at, tmp_path):
    log = tmp_path / "server.log"
    with TwinServer(robot, port=0, realtime=False, log=str(log)) as server:
        t = terminal_at(server.address)
        t.ask("?FPOS(0)")
        t.ask("?NO_SUCH(0)")
        t.send(read_request("APOS", 0, 7))
        frame_reply(t)
        t.close()
        for _ in range(200):
            if "disconnect" in log.read_text():
                break
            import time
            time.sleep(0.01)
    rows = [line.split("\t") for line in log.read_text().splitlines()]
    events = [(r[2], r[3]) for r in rows]
    assert events[0] == ("connect", "0")
    assert ("?FPOS(0)", "0") in events and ("?NO_SUCH(0)", str(codes.UNDEFINED_VARIABLE)) in events
    assert any(text.startswith("<frame 0xF0 APOS(0,7)") for text, _ in events)
    assert events[-1] == ("disconnect", "0")
    assert all(r[1].startswith("127.0.0.1:") and r[0].endswith("+00:00") for r in rows)
