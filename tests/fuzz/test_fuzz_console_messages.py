"""Console messages over the websocket: any text a client sends gets a reply (ok, or refused with a
reason; never an internal error), the connection and the console survive, and no move a message
starts latches a fault."""

from __future__ import annotations

import json
import time

import hypothesis.strategies as st
import pytest
from hypothesis import HealthCheck, Phase, given, settings

pytest.importorskip("fastapi", reason="the console needs fastapi and uvicorn")
pytest.importorskip("uvicorn", reason="the console needs fastapi and uvicorn")

import hexaband  # noqa: E402
from hexaband.console import ConsoleServer  # noqa: E402
from websockets.sync.client import connect as ws_connect  # noqa: E402

MESSAGES = settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck),
                    phases=[Phase.explicit, Phase.generate])
REPLY_S = 5.0            # s: longest wait for a reply
COMMANDS = ["enable", "disable", "home", "halt", "clear_faults", "jog_hold", "jog_stop", "jog", "move_to",
            "preview", "scope", "program_check", "program_run", "program_stop", "record_stop", "frobnicate", ""]

JSON = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                              st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=8)),
                    lambda inner: st.one_of(st.lists(inner, max_size=4),
                                            st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                    max_leaves=10)
ARGUMENTS = {
    "axis": st.sampled_from(["x", "y", "z", "a", "b", "c", "q", 1, None]),
    "mode": st.sampled_from(["step", "continuous", "other"]),
    "step": st.one_of(st.floats(min_value=-20, max_value=20), st.just("1"), st.just(1e999)),
    "speed": st.one_of(st.floats(min_value=-30, max_value=30), st.just("5")),
    "direction": st.sampled_from([1, -1, 0, 2, "+"]),
    "pose_mm_deg": st.lists(st.one_of(st.floats(min_value=-30, max_value=30), st.just("2")), max_size=7),
    "frame": st.sampled_from(["home", "absolute", "relative", "up"]),
    "channels": st.lists(st.sampled_from(["time", "pose(x)", "band_force(1)", "NOPE(", ""]), max_size=3),
    "text": st.sampled_from(["", "name = 1", "steps = []", "[[steps]]\ntype = \"dwell\"\nseconds = 0.05",
                             "[[steps]]\ntype = \"move\"\npose_mm_deg = [5, 0, 0, 0, 0, 0]", "\x00{"]),
}
MESSAGE = st.fixed_dictionaries(
    {"id": st.integers(0, 10**6), "cmd": st.sampled_from(COMMANDS)},
    optional={key: value for key, value in ARGUMENTS.items()} | {"extra": JSON},
)
TEXT = st.one_of(MESSAGE.map(json.dumps), JSON.map(json.dumps), st.text(max_size=40),
                 st.integers(1, 3000).map(lambda depth: "[" * depth + "]" * depth),
                 st.integers(1, 3000).map(lambda depth: '{"cmd": ' * depth + "1" + "}" * depth))


@pytest.fixture(scope="module")
def console(tmp_path_factory):
    server = ConsoleServer(hexaband.load_robot(), port=0, record_dir=tmp_path_factory.mktemp("rec"),
                           realtime=False).start()
    try:
        yield server
    finally:
        server.close()


@pytest.fixture(scope="module")
def socket(console):
    with ws_connect(console.ws_url(), additional_headers={"Origin": console.origin}, open_timeout=5) as ws:
        ws.recv(timeout=5)            # the model message
        yield ws


def _reply(ws, ident=None) -> dict:
    """The next reply (frames skipped); with ``ident`` the reply to that message."""
    deadline = time.monotonic() + REPLY_S
    while True:
        message = json.loads(ws.recv(timeout=max(deadline - time.monotonic(), 0.01)))
        if message["type"] == "reply" and (ident is None or message.get("id") == ident):
            return message


@MESSAGES
@given(text=TEXT)
def test_any_message_gets_a_reply_and_no_move_faults(console, socket, text):
    socket.send(text)
    reply = _reply(socket)
    assert reply["ok"] or (reply["reason"] and not reply["reason"].startswith("internal error")), reply
    # The console answers the next message too, and whatever moved comes to rest without a fault.
    socket.send(json.dumps({"id": -1, "cmd": "halt"}))
    assert _reply(socket, -1)["ok"]
    with console.host.locked():
        ctl = console.host.controller
        faults = [f for f in ctl.faults if f.names != ["ES"]]
        assert faults == [], f"{text[:200]!r} latched {faults}"
