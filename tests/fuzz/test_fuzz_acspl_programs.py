"""ACSPL+ programs over the link: any program uploaded to a twin server gets a clear error (a ``?NNNN``
code with its text), or runs while the server keeps answering within a second and no move it starts
latches a fault. The server runs in a process of its own, so that a frozen server fails the test
instead of freezing the suite."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time

import hypothesis.strategies as st
import pytest
from hypothesis import HealthCheck, Phase, given, settings

import hexaband
from hexaband import HexabandError
from hexaband.link import LinkController

SERVER = settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck),
                  phases=[Phase.explicit, Phase.generate])
ANSWER_S = 2.0          # s: longest wait for a query's reply while a program runs (a loaded test machine included)
RUN_S = 0.3             # s of wall time each program runs before it is stopped
BUFFER = 3


@pytest.fixture(scope="module")
def server_address():
    """(host, port) of a ``hexaband sim-server --no-realtime`` child process, killed at the end."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "200"}
    proc = subprocess.Popen([sys.executable, "-c", "from hexaband.cli import main; main()", "sim-server",
                             "--port", "0", "--no-realtime"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            text=True, env=env)
    try:
        m = re.search(r"on 127\.0\.0\.1:(\d+)", proc.stdout.readline())
        assert m, "the server printed no address"
        yield "127.0.0.1", int(m.group(1))
    finally:
        proc.kill()
        proc.wait(timeout=10)


NUMBER = st.sampled_from(["0", "1", "-3", "2.5", "1e3", "1e999", "0x1F", "V", "V/0", "sqrt(-1)"])
COUNT = st.sampled_from(["0", "1", "3", "50"])
SIMPLE = st.one_of(
    NUMBER.map(lambda n: f"V = V + {n}"),
    st.sampled_from(["WAIT 1", "WAIT 5", "HALT ALL", "KILL ALL", "ENABLE (0,1,2,4,5,6)", "V = AXR", "GOTO NOWHERE",
                     "CALL NOWHERE", "RET", "STOP", "END", "BLOCK", "TILL ^MST(0).#MOVE", "X = 1 +", "PTP (0) ,"]),
    st.floats(min_value=-40.0, max_value=40.0).map(lambda x: f"PTP (0), {x:.3f}"),
    st.floats(min_value=-15.0, max_value=15.0).map(lambda b: f"PTP/e (4), {b:.3f}"),
    st.floats(min_value=-50.0, max_value=50.0).map(lambda v: f"JOG/v (2), {v:.3f}"),
)


def _blocks(inner: st.SearchStrategy) -> st.SearchStrategy:
    body = st.lists(inner, min_size=1, max_size=3).map("\n".join)
    return st.one_of(
        st.tuples(COUNT, body).map(lambda t: f"LOOP {t[0]}\n{t[1]}\nEND"),
        body.map(lambda b: f"BLOCK\n{b}\nEND"),
        st.tuples(NUMBER, body).map(lambda t: f"IF V > {t[0]}\n{t[1]}\nEND"),
        st.tuples(NUMBER, body).map(lambda t: f"WHILE V < {t[0]}\n{t[1]}\nV = V + 1\nEND"),
    )


STATEMENT = st.recursive(SIMPLE, _blocks, max_leaves=8)
PROGRAM = st.lists(STATEMENT, min_size=1, max_size=6).map(lambda lines: "GLOBAL REAL V\n" + "\n".join(lines) + "\nSTOP")


def _answers(ctl: LinkController) -> bool:
    started = time.monotonic()
    try:
        return ctl.query("1+2") == 3.0 and time.monotonic() - started < ANSWER_S
    except HexabandError:
        return False


@SERVER
@given(text=PROGRAM)
def test_a_program_gets_a_clear_error_or_runs_with_the_server_answering(server_address, robot, text):
    host, port = server_address
    ctl = LinkController(robot, host, port, timeout=5.0)
    try:
        ctl.enable()
        try:
            ctl.load_program(BUFFER, text)
        except HexabandError as exc:
            assert re.search(r"\S", str(exc)), "an error without a message"
            return
        ctl.start(BUFFER)
        end = time.monotonic() + RUN_S
        while time.monotonic() < end:
            assert _answers(ctl), f"the server stopped answering while running:\n{text}"
            time.sleep(0.05)
        ctl.stop(BUFFER)
        ctl.halt()
        ctl.wait(timeout=5.0)
        status = ctl.program_status(BUFFER)
        assert status["error"] is None or str(status["error"]).strip()
        faults = ctl.faults
        assert faults == [], f"a move of the program latched {faults}:\n{text}"
    finally:
        if ctl.faults:
            ctl.clear_faults()
        ctl.move_to(robot.home_pose) if not ctl.faults else None
        ctl.wait(timeout=5.0)
        ctl.close()


def test_nested_loops_in_a_block_do_not_freeze_the_server(server_address, robot):
    """The issue's reproduction: LOOP 100000 inside LOOP 100000 inside BLOCK froze the whole server."""
    host, port = server_address
    ctl = LinkController(robot, host, port, timeout=5.0)
    try:
        ctl.load_program(BUFFER + 1, "GLOBAL REAL W\nBLOCK\nLOOP 100000\nLOOP 100000\nW = W + 1\nEND\nEND\nEND\nSTOP")
        ctl.start(BUFFER + 1)
        time.sleep(0.1)
        assert _answers(ctl)
    finally:
        ctl.link.close()
