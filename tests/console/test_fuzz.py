"""Property-based fuzz of console messages: every message gets a reply that says ok or gives a
reason; none raises, none is an internal error, and the console goes on answering."""

from __future__ import annotations

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from hexaband.console.commands import parse_command  # noqa: E402

# Commands that move the robot or run long are fuzzed for their arguments through parse_command only.
SAFE = ["jog_hold", "jog_stop", "preview", "terminal", "buffer_list", "teach_list", "scope", "scope_trigger",
        "scope_disarm", "set_frames", "override", "teach_export", "events", "buffer_stop", "teach_delete"]
ALL = SAFE + ["enable", "disable", "home", "halt", "jog", "move_to", "program_run", "program_check",
              "buffer_load", "buffer_start", "teach_store", "teach_goto", "reference", "estop", "frobnicate"]

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True),
                    st.text(max_size=30))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8),
                                                                                             inner, max_size=4),
                      max_leaves=12)
keys = st.sampled_from(["axis", "step", "speed", "direction", "mode", "frame", "pose_mm_deg", "line", "buffer",
                        "text", "percent", "name", "names", "channels", "channel", "level", "edge", "pre_s",
                        "post_s", "pivot_mm", "work_mm_deg", "id", "label", "program"])


def _message(cmds: list[str]):
    return st.builds(lambda cmd, args: {"cmd": cmd, **args}, st.sampled_from(cmds),
                     st.dictionaries(keys, values, max_size=5))


@settings(max_examples=400, deadline=None)
@given(message=st.one_of(_message(ALL), values))
def test_parse_command_accepts_or_refuses_with_a_reason(message):
    from hexaband.console.commands import CommandRefusedError

    try:
        parse_command(message)
    except CommandRefusedError as exc:
        assert exc.reason


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(message=st.one_of(_message(SAFE), values))
def test_console_answers_every_message_without_an_internal_error(server, message):
    reply = server.console.handle(message, "fuzz")
    assert reply["type"] == "reply" and isinstance(reply["ok"], bool)
    if not reply["ok"]:
        assert isinstance(reply["reason"], str) and reply["reason"]
        assert "internal error" not in reply["reason"], (message, reply["reason"])
