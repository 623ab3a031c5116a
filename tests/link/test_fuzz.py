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

# A D3 byte where a line starts opens a binary frame (test_random_frames_never_break_the_text_after_them),
# so the text lines here hold none.
lines = st.one_of(
    st.lists(st.sampled_from(WORDS), max_size=12).map(" ".join).map(str.encode),
    st.lists(st.sampled_from(WORDS), max_size=12).map("".join).map(str.encode),
    st.text(max_size=60).map(lambda s: s.encode("utf-8", "surrogatepass")),
    st.binary(max_size=60),
).map(lambda b: b.replace(b"\xd3", b"?"))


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


frames = st.builds(lambda command, body, end: bytes([0xD3, command, len(body) & 0xFF, len(body) >> 8]) + body + end,
                   st.sampled_from([0xF0, 0xF1, 0xF2, 0xF3, 0x41, 0x42, 0x44, 0x45, 0x37, 0x00, 0xFF]),
                   st.one_of(st.binary(max_size=40),
                             st.sampled_from([b"%??\x08APOS(0,7)(0,0)", b"%??\x04MST(0,7)(0,0)", b"%??\x08NOPE(0,1)(0,0)",
                                              b"%1%??\x08APOS(0,7)(0,0)", b"%>>\x08VEL(0,0)(0,0)/%" + bytes(8)])),
                   st.sampled_from([b"\xd6", b"x"]))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(frames, min_size=1, max_size=4))
def test_random_frames_never_break_the_text_after_them(terminal_at, server, sent):
    """Any sequence of binary requests gets binary replies, and the text line after them is answered
    as if they had not been there."""
    t = terminal_at(server.address)
    t.send(b"".join(sent) + MARKER.encode() + b"\r")
    while not t.pending.endswith(b"424242\r:"):
        chunk = t.sock.recv(65536)
        assert chunk, t.pending
        t.pending += chunk
    replies, t.pending = t.pending[:-len(b"424242\r:")], b""
    assert replies[:1] in (b"\xe3", b"\xe9"), replies[:8]
    assert t.ask("?1+1") == "2"
    t.close()
