"""Random lines never crash the server: every line gets a well-formed reply and the server goes on."""

from __future__ import annotations

import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

MARKER = "?424242"
# Pieces of ACSPL+ and of the protocol. Declarations, BLOCK/LOOP and JOG stay out: a terminal may
# declare arrays of any size and run an unbounded LOOP inside BLOCK (see the link report), and a
# JOG would make a following PTP/e wait for a minute.
WORDS = ["?", "??", "#", "#1W", "#2L", "#3S", "#1", "ENABLE", "DISABLE", "PTP", "PTP/e", "PTP/r", "KILL", "HALT",
         "START", "STOP", "ALL", "APOS", "FPOS", "RPOS", "MST", "VEL", "ACC", "FAULT", "MERR", "TIME", "SIN",
         "SQRT", "X", "Y", "Z", "A", "(", ")", ",", "=", "+", "-", "*", "/", ".#MOVE", ".#ENABLE", ";", ":",
         "^", "~", "&", "|", "<>", "!", "0", "1", "3", "7", "9", "0.5", "1e3", "-2", "1e999", "0x1F", " "]

lines = st.one_of(
    st.lists(st.sampled_from(WORDS), max_size=12).map(" ".join).map(str.encode),
    st.lists(st.sampled_from(WORDS), max_size=12).map("".join).map(str.encode),
    st.text(max_size=60).map(lambda s: s.encode("utf-8", "surrogatepass")),
    st.binary(max_size=60),
)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(lines, min_size=1, max_size=4))
def test_random_lines_never_crash_the_server(terminal_at, server, chunks):
    t = terminal_at(server.address)
    t.send(b"\r".join(chunks) + b"\r#\r" + MARKER.encode() + b"\r")   # '#' ends a buffer write if one began
    while True:
        reply = t.reply()
        if reply == "424242":
            break
        if reply.startswith("?"):
            assert re.fullmatch(r"\?\d{4}", reply), reply
    t.close()
    probe = terminal_at(server.address)
    assert probe.ask("?1+1") == "2"
    probe.close()
