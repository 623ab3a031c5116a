"""The twin server over loopback, spoken to with raw protocol lines."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time

import pytest

from hexaband.link import TwinServer
from hexaband.link.protocol import LINE_TOO_LONG, MAX_LINE, NOT_TEXT

MOVE_X = "PTP (0,1,2,4,5,6), 30, 0, -600, 0, 0, 0"


def test_query_reply_is_text_cr_prompt(terminal):
    t = terminal()
    t.send("?1+1\r")
    assert t.reply() == "2"
    assert t.ask("?APOS(0)") == "0"
    assert float(t.ask("?FPOS(0)")) > 0
    assert t.ask("VEL(0)=50") == ""
    assert t.ask("?VEL(0)") == "50"


def test_lf_and_crlf_end_lines_too(terminal):
    t = terminal()
    t.send("?1\n?2\r\n?3\r")
    assert [t.reply(), t.reply(), t.reply()] == ["1", "2", "3"]
    assert t.nothing_pending()


def test_error_reply_and_its_text(terminal):
    t = terminal()
    assert t.ask("?FOO") == "?1064"
    assert t.ask("??1064") == "line 1, column 1: variable FOO is not declared"
    assert t.ask("??") == "line 1, column 1: variable FOO is not declared"
    assert t.ask("??3065") == "motion in progress"     # no stored message for that code: the generic text
    assert t.ask("??1098").startswith("line longer than")
    assert t.ask("??4242") == "unknown error code 4242"


def test_each_connection_keeps_its_own_last_error(terminal):
    a, b = terminal(), terminal()
    assert a.ask("?FOO") == "?1064"
    assert b.ask("?MST(9)") == "?2034"
    assert "FOO" in a.ask("??")
    assert "axis 9" in b.ask("??")


def test_controller_refusals_carry_their_codes(terminal):
    t = terminal()
    assert t.ask(MOVE_X) == "?3254"                    # motors disabled
    assert "motor must be enabled" in t.ask("??3254")
    assert t.ask("ENABLE (0,1,2,4,5,6)") == ""
    assert t.ask("PTP 0, 1e6") == "?3100"              # unreachable
    assert "not reachable" in t.ask("??")
    assert ";" in t.ask("??")                          # a multi-line message, kept on one line


def test_array_query_gives_rows_separated_by_cr(terminal):
    t = terminal()
    assert t.ask("GLOBAL REAL TABLE(2)(3)") == ""
    assert t.ask("TABLE(1)(2)=7.5") == ""
    assert t.ask("?TABLE") == "0 0 0\r0 0 7.5"


def test_buffer_write_list_start_status_stop(terminal, until):
    t = terminal()
    t.send("#2W\rGLOBAL INT COUNT\rWHILE 1\r  COUNT = COUNT + 1\rEND\r")
    assert t.nothing_pending()                          # no replies while the buffer is written
    assert t.ask("#") == ""                            # one reply: compiled
    assert t.ask("#2L") == "GLOBAL INT COUNT\rWHILE 1\r  COUNT = COUNT + 1\rEND"
    assert t.ask("#2S") == "0 0 0"
    assert t.ask("START 2") == ""
    assert until(lambda: int(t.ask("?COUNT")) > 10)
    running, line, code = t.ask("#2S").split()
    assert (running, code) == ("1", "0") and 2 <= int(line) <= 4
    assert t.ask("STOP 2") == ""
    assert t.ask("#2S").startswith("0 ")
    count = t.ask("?COUNT")
    assert t.ask("?COUNT") == count


def test_buffer_compile_error_reports_line_and_column(terminal):
    t = terminal()
    t.send("#1W\rGLOBAL REAL R\rR = 1 +\r")
    assert t.ask("#") == "?2033"
    assert t.ask("??") == "buffer 1, line 2, column 8: expected a value, found end of line"


def test_buffer_runtime_error_shows_in_status(terminal, until):
    t = terminal()
    t.send("#3W\rGLOBAL REAL Q\rQ = 1 / 0\r")
    assert t.ask("#") == ""
    assert t.ask("START 3") == ""
    assert until(lambda: t.ask("#3S") != "1 0 0" and t.ask("#3S").startswith("0 "))
    running, line, code = t.ask("#3S").split()
    assert (running, line, code) == ("0", "2", "3042")
    assert t.ask("??").startswith("buffer 3, line 2")


@pytest.mark.parametrize("line", ["#", "#99W", "#x", "#3Q"])
def test_bad_buffer_commands_are_errors(terminal, line):
    t = terminal()
    t.send(line + "\r")
    if line == "#99W":                 # the write goes on until '#', then fails: buffer 99 does not exist
        assert t.nothing_pending()
        t.send("STOP\r")
        assert t.ask("#") == "?2034"
    else:
        assert re.fullmatch(r"\?\d{4}", t.reply())
    assert t.ask("?1") == "1"


@pytest.mark.parametrize("data, code", [
    (b"x" * (MAX_LINE + 1) + b"\r", LINE_TOO_LONG),
    (b"?\xff\xfe\x80\r", NOT_TEXT),
    (b"\x00\x01\x02\r", 1001),
    (b"?" + b"(" * 4000 + b"\r", 1026),
    (b"))))))\r", 1001),
    (b"?1/0\r", 3042),
    (b"?1e999\r", None),
    (b"WAIT 100\r", 3100),
])
def test_bad_lines_get_error_replies_and_the_server_goes_on(terminal, data, code):
    t = terminal()
    t.send(data)
    reply = t.reply()
    assert re.fullmatch(r"\?\d{4}", reply), reply
    if code is not None:
        assert reply == f"?{code}"
    assert t.ask("?2*3") == "6"


def test_overlong_line_inside_a_buffer_write_fails_the_write(terminal):
    t = terminal()
    t.send(b"#4W\rGLOBAL INT A4\r" + b"!" * (MAX_LINE + 10) + b"\r")
    assert t.ask("#") == f"?{LINE_TOO_LONG}"
    assert t.ask("??").startswith("buffer 4, line 2")
    assert t.ask("#4L") == ""


def test_several_clients_at_once(server, terminal):
    errors = []

    def client(k: int) -> None:
        t = terminal()
        try:
            for i in range(40):
                assert t.ask(f"?{k}*1000+{i}") == str(k * 1000 + i)
        except Exception as exc:        # collected: an assert in a thread would go unseen
            errors.append(exc)

    threads = [threading.Thread(target=client, args=(k,)) for k in range(6)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=30)
    assert errors == []


def test_ptp_e_replies_when_the_motion_has_ended(terminal):
    t = terminal()
    assert t.ask("ENABLE (0,1,2,4,5,6)") == ""
    assert t.ask(MOVE_X.replace("PTP", "PTP/e")) == ""
    assert t.ask("?MST(0).#MOVE") == "0"
    assert float(t.ask("?APOS(0)")) == 30.0


def test_disconnect_mid_move_leaves_the_server_working(server, terminal, until):
    a = terminal()
    assert a.ask("ENABLE (0,1,2,4,5,6)") == ""
    a.send(MOVE_X.replace("PTP", "PTP/e") + "\r")       # the reply would come at the end of the move
    b = terminal()
    assert until(lambda: b.ask("?MST(0).#MOVE") == "1", timeout=5)
    a.close()
    assert until(lambda: b.ask("?MST(0).#MOVE") == "0", timeout=20)
    assert float(b.ask("?APOS(0)")) == 30.0
    assert b.ask("PTP/e 0, 0") == ""
    assert abs(float(b.ask("?APOS(0)"))) < 1e-9


def test_disconnect_mid_buffer_write_discards_it(terminal):
    a = terminal()
    a.send("#5W\rGLOBAL INT HALF\r")
    a.close()
    b = terminal()
    assert b.ask("#5L") == ""
    assert b.ask("?1") == "1"                          # b is not in write mode


def test_default_bind_is_loopback(robot):
    with TwinServer(robot, port=0, realtime=False) as server:
        assert server.address[0] == "127.0.0.1"
        assert server.warning is None
        assert server.url.startswith("acs://127.0.0.1:")


def test_cli_sim_server_prints_its_address_and_serves(terminal_at):
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "200"}
    proc = subprocess.Popen([sys.executable, "-c", "from hexaband.cli import main; main()", "sim-server",
                             "--port", "0", "--no-realtime"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        first = proc.stdout.readline()
        m = re.search(r"on 127\.0\.0\.1:(\d+)", first)
        assert m, (first, proc.stderr.read() if proc.poll() is not None else "")
        t = terminal_at(("127.0.0.1", int(m.group(1))))
        assert t.ask("?1+2") == "3"
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=20)
    assert proc.returncode == 0
    assert "warning" not in proc.stderr.read()


def test_realtime_server_runs_on_the_wall_clock(realtime_server, terminal_at):
    t = terminal_at(realtime_server.address)
    sim0, wall0 = float(t.ask("?TIME")), time.monotonic()
    time.sleep(0.5)
    sim1, wall1 = float(t.ask("?TIME")), time.monotonic()
    assert (sim1 - sim0) / 1000.0 == pytest.approx(wall1 - wall0, abs=0.05)
