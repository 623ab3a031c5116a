"""The server's limits and modes: binary writes and slices, the connection limit, --protect, --log."""

from __future__ import annotations

import struct
import time

import numpy as np
import pytest

from hexaband.control import codes
from hexaband.errors import InputError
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


# ----- connections that cannot starve others -------------------------------------------------------
def _closed(t, wait: float) -> bool:
    """True once the server has closed ``t``'s connection (within ``wait`` s)."""
    t.sock.settimeout(wait)
    try:
        while True:
            data = t.sock.recv(4096)
            if not data:
                return True
    except TimeoutError:          # (an OSError too: first)
        return False
    except OSError:
        return True


@pytest.mark.parametrize("partial", [b"?FPO", bytes([0xD3, 0xF0, 0xFF, 0x7F]) + b"junk"],
                         ids=["line", "lying-frame-length"])
def test_a_partial_line_or_frame_closes_its_connection(robot, terminal_at, partial):
    with TwinServer(robot, port=0, realtime=False, partial_timeout=0.6) as server:
        slow, other = terminal_at(server.address), terminal_at(server.address)
        slow.send(partial)
        assert other.ask("?1+1") == "2"                     # the others are served meanwhile
        assert _closed(slow, 5.0)
        assert other.ask("?2+2") == "4"
        quiet = terminal_at(server.address)
        assert not _closed(quiet, 1.2)                      # a complete idle link stays open
        assert quiet.ask("?VR").startswith("hexaband")


def test_a_slow_drip_does_not_keep_a_line_open(robot, terminal_at):
    with TwinServer(robot, port=0, realtime=False, partial_timeout=0.8) as server:
        t = terminal_at(server.address)
        t0 = time.monotonic()
        with pytest.raises((ConnectionError, OSError)):
            for ch in b"?FPOS(0)" * 10:                       # a byte every 0.2 s, never a line end
                t.send(bytes([ch]))
                time.sleep(0.2)
                if _closed(t, 0.01):
                    raise ConnectionError
        assert time.monotonic() - t0 < 4.0


def test_one_peer_cannot_take_every_slot(robot, terminal_at):
    with TwinServer(robot, port=0, realtime=False, max_connections=4, max_per_peer=2) as server:
        a, b = terminal_at(server.address), terminal_at(server.address)
        assert a.ask("?1") == "1" and b.ask("?2") == "2"
        assert terminal_at(server.address).reply() == f"?{codes.TOO_MANY_CONNECTIONS}"
    with pytest.raises(InputError):
        TwinServer(robot, port=0, realtime=False, max_connections=4, max_per_peer=5)
    assert TwinServer(robot, port=0, realtime=False, max_connections=32).max_per_peer == 28


def test_the_idle_timeout_closes_a_silent_connection(robot, terminal_at):
    with pytest.raises(InputError):
        TwinServer(robot, port=0, realtime=False, idle_timeout=0)
    with TwinServer(robot, port=0, realtime=False, idle_timeout=0.8) as server:
        busy, silent = terminal_at(server.address), terminal_at(server.address)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.6:
            assert busy.ask("?1") == "1"
            time.sleep(0.2)
        assert _closed(silent, 3.0)
        assert busy.ask("?1") == "1"


def test_explanations_fit_the_drivers_reply_buffer(terminal):
    t = terminal()
    assert t.ask("?" + "Q" * 2000).startswith("?")
    for line in ("??1064", "??"):
        t.send(line + "\r")
        raw = b""
        while not raw.endswith(b"\r:"):
            raw += t.sock.recv(65536)
        assert len(raw) <= 255 and raw.decode().endswith("...\r:"), raw
    assert t.ask("??1001") == codes.code_text(1001)


def test_a_compile_bomb_upload_leaves_the_other_clients_served(robot, terminal_at):
    import gc
    import threading

    from hexaband.acspl import limits

    with TwinServer(robot, port=0, realtime=True) as server:
        bomber, other = terminal_at(server.address), terminal_at(server.address)
        served, stop = [], threading.Event()

        def poll():
            while not stop.is_set():
                t = time.perf_counter()
                assert other.ask("?1+1") == "2"
                served.append(time.perf_counter() - t)
                time.sleep(0.01)

        poller = threading.Thread(target=poll)
        poller.start()
        bomb = "GLOBAL REAL V0\rBLOCK\r" + "".join("V0 = " + "+".join(["V0*2"] * 700) + "\r" for _ in range(120)) + "END\rSTOP\r"
        t0 = time.monotonic()
        bomber.send("#2W\r" + bomb + "#\r")
        bomber.sock.settimeout(60)
        reply = bomber.reply()
        elapsed = time.monotonic() - t0
        stop.set()
        poller.join()
        assert reply in ("", f"?{codes.COMPILE_TIME_LIMIT}") and elapsed < limits.COMPILE_WALL_SECONDS + 4
        # Served all along (no collector pause or long hold of the interpreter; the figure is the
        # benchmark's, this only sees that the other client was not stopped).
        assert len(served) > elapsed * 5 and max(served) < 1.0
        assert gc.isenabled()


def test_terminal_lines_compile_outside_the_twins_lock(robot, terminal_at, monkeypatch):
    from hexaband.sim.programs import buffers

    with TwinServer(robot, port=0, realtime=False) as server:
        held = []                                             # was the twin's lock held at each compile?
        for name in ("compile_program", "compile_expression"):
            def compiling(*args, _real=getattr(buffers, name), **kwargs):
                held.append(server.twin._lock.locked())
                return _real(*args, **kwargs)

            monkeypatch.setattr(buffers, name, compiling)
        t = terminal_at(server.address)
        long_sum = "+".join(["1"] * 900)
        assert t.ask("GLOBAL REAL W") == ""                 # a declaration compiles in its run, locked
        assert held == [True]
        assert t.ask(f"W = {long_sum}") == "" and t.ask("?W") == "900" and t.ask(f"?{long_sum}") == "900"
        assert t.ask(f"W = {long_sum} + NOPE") == f"?{codes.UNDEFINED_VARIABLE}"
        assert held == [True, False, False, False, False]    # each compiled once, before the lock was taken


def test_many_pollers_are_served_by_one_loop_and_the_twin_keeps_real_time(robot, terminal_at):
    import threading

    with TwinServer(robot, port=0, realtime=True) as server:
        terms = [terminal_at(server.address) for _ in range(16)]
        mover = terminal_at(server.address)
        assert mover.ask("ENABLE (0,1,2,4,5,6)") == ""
        mover.send("PTP/e X, 5\r")                           # its reply waits for the motion end
        counts, stop = [0] * len(terms), threading.Event()

        def poll(k: int) -> None:
            while not stop.is_set():
                assert terms[k].ask("?FPOS(0)") != "" and terms[k].ask("?1+1") == "2"
                counts[k] += 1

        t0, wall0 = float(terms[0].ask("?TIME")), time.perf_counter()
        pollers = [threading.Thread(target=poll, args=(k,)) for k in range(len(terms))]
        for p in pollers:
            p.start()
        time.sleep(1.5)
        clients = [t.name for t in threading.enumerate() if t.name == "hexaband-client"]
        stop.set()
        for p in pollers:
            p.join()
        rate = (float(terms[0].ask("?TIME")) - t0) / 1000.0 / (time.perf_counter() - wall0)
        assert min(counts) > 10 and rate > 0.9, (counts, rate)
        assert len(clients) <= 1                              # the mover's helper at most: no thread per poller
        assert mover.reply() == ""                            # the PTP/e ended meanwhile


def test_a_large_upload_that_fails_is_refused_by_the_trial_child_alone(robot, terminal_at):
    from hexaband.link.trial import TRIAL_CHARS

    with TwinServer(robot, port=0, realtime=False) as server:
        programs, compiled = server.controller.programs, []
        real = programs.compile
        programs.compile = lambda *args, **kwargs: compiled.append(args[0]) or real(*args, **kwargs)
        t = terminal_at(server.address)
        lines = ["GLOBAL REAL W"] + ["W = W + 1"] * (TRIAL_CHARS // 10)
        t.send("#3W\r" + "\r".join(lines + ["W = NOPE"]) + "\r#\r")
        t.sock.settimeout(60)
        assert t.reply() == f"?{codes.UNDEFINED_VARIABLE}" and t.ask("??").endswith("NOPE is not declared")
        assert compiled == []                                 # the server's interpreter never compiled it
        t.send("#3W\r" + "\r".join(lines) + "\r#\r")
        assert t.reply() == "" and compiled == [3]            # a good one: compiled by the server once
        assert t.ask("START 3") == ""
