"""Issue-12 console hardening: hold-to-run per client, positive steps with the button's sign, strict
types, malformed messages answered, E-stop refusals that say so, the token on every path, bounded
queues and a throttled flooder."""

from __future__ import annotations

import asyncio
import json
import threading
import time
import urllib.error
import urllib.request

import pytest

from hexaband.console.app import COMMAND_BURST, COMMAND_RATE, QUEUE_LIMIT, TOKEN_COOKIE, _Client


def _reply(client, timeout: float = 5.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        message = json.loads(client.ws.recv(timeout=max(deadline - time.monotonic(), 0.01)))
        if message["type"] == "reply":
            return message


def _command_x(server) -> float:
    """mm: the twin's pose command x now (not a frame that may have waited in the socket)."""
    with server.host.locked():
        return float(server.host.controller.state().pose_command[0]) * 1e3


def _moving(server) -> bool:
    with server.host.locked():
        return bool(server.host.controller.moving)


class _Holder:
    """Sends ``jog_hold`` every 0.1 s from its own thread, as a page does while the button is held."""

    def __init__(self, client):
        self.client, self.stop = client, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.wait(0.1):
            self.client.ws.send(json.dumps({"cmd": "jog_hold"}))

    def release(self) -> None:
        self.stop.set()
        self.thread.join()


def test_a_jog_stops_when_its_client_goes_even_while_another_client_holds_its_own(server, open_client):
    a, b = open_client(server), open_client(server)
    assert a.command("enable")["ok"]
    assert a.command("jog", axis="x", mode="continuous", speed=5.0)["ok"]
    hold_a = _Holder(a)
    assert b.command("jog", axis="y", mode="continuous", speed=5.0)["ok"]
    hold_b = _Holder(b)
    deadline = time.monotonic() + 5.0
    while _command_x(server) < 0.5:              # both hold until the jog is well under way
        assert time.monotonic() < deadline, "the jog did not start"
        time.sleep(0.05)
    assert _moving(server)
    x_before = _command_x(server)
    hold_a.release()
    a.close()                                    # A's socket closes; B keeps holding
    time.sleep(1.5)
    assert not _moving(server), "A's jog survived A's disconnect"
    assert _command_x(server) < x_before + 3.0      # it stopped within the stop ramp
    hold_b.release()
    frame = b.wait_for(lambda f: not f["moving"], timeout=3)
    assert frame["jog_clients"] == []


def test_another_clients_holds_do_not_keep_a_lapsed_jog_alive(server, open_client):
    a, b = open_client(server), open_client(server)
    assert a.command("enable")["ok"]
    assert a.command("jog", axis="x", mode="continuous", speed=5.0)["ok"]
    start = time.monotonic()
    while time.monotonic() - start < 1.5:       # only B sends holds; A's dead-man lapses after 0.5 s
        b.command("jog_hold")
        time.sleep(0.05)
    b.wait_for(lambda f: not f["moving"], timeout=2)
    assert not _moving(server) and _command_x(server) < 5.0 * 1.0 + 1.0   # 0.5 s + the stop at 5 mm/s


@pytest.mark.parametrize("args, words", [
    ({"axis": "x", "step": -1.0}, ["step", "greater than 0"]),
    ({"axis": "x", "step": "1"}, ["step", "valid number", "'1'"]),
    ({"axis": "x", "step": 1.0, "speed": "10"}, ["speed", "valid number"]),
    ({"axis": "x", "step": 1.0, "direction": True}, ["direction", "-1 or 1"]),
    ({"axis": "x", "step": 1.0, "direction": 2}, ["direction"]),
    ({"axis": "x", "step": 1.0, "mode": "continuous", "speed": -5.0}, ["speed", "greater than 0"]),
])
def test_jog_steps_and_speeds_are_positive_strict_numbers(client, args, words):
    client.command("enable")
    reply = client.command("jog", **args)
    assert not reply["ok"]
    for word in words:
        assert word in reply["reason"], reply["reason"]


def test_the_sign_of_a_jog_comes_from_the_button(client):
    assert client.command("enable")["ok"]
    assert client.command("jog", axis="x", step=2.0, direction=-1, speed=20.0)["ok"]
    frame = client.wait_for(lambda f: not f["moving"] and f["pose_command_mm_deg"][0] < -1.9, timeout=5)
    assert frame["pose_command_mm_deg"][0] == pytest.approx(-2.0, abs=1e-4)


@pytest.mark.parametrize("text, words", [
    ("[" * 100_000 + "]" * 100_000, ["nested too deeply"]),
    ('{"cmd": "jog", "axis": "x", "step": ' + "[" * 500 + "]" * 500 + "}", ["step"]),
    ("{not json", ["not a JSON command"]),
    ('{"cmd": "jog", "axis": "x", "step": Infinity}', ["Infinity is not JSON"]),
    ('"just a string"', ["JSON object with a 'cmd' key"]),
    ('{"cmd": ["enable"]}', ["'cmd' key"]),
    ('{"id": {"deep": [1, 2]}, "cmd": "enable", "extra": 1}', ["extra"]),
])
def test_a_malformed_message_gets_an_error_reply_and_the_connection_survives(client, text, words):
    client.ws.send(text)
    reply = _reply(client)
    assert not reply["ok"]
    for word in words:
        assert word in reply["reason"], reply["reason"]
    assert client.command("teach_list")["ok"]          # the same connection goes on


def test_commands_refused_while_the_estop_is_latched_say_so(client):
    assert client.command("enable")["ok"]
    assert client.command("estop")["ok"]
    client.wait_for(lambda f: f["estop"])
    program = 'name = "p"\n[[steps]]\ntype = "move"\npose_mm_deg = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n'
    for cmd, args in [("program_run", {"text": program}), ("enable", {}), ("home", {}),
                      ("move_to", {"pose_mm_deg": [1, 0, 0, 0, 0, 0]}), ("buffer_start", {"buffer": 0}),
                      ("jog", {"axis": "x", "step": 1.0})]:
        reply = client.command(cmd, **args)
        assert not reply["ok"] and "emergency stop latched" in reply["reason"], (cmd, reply)
    preview = client.command("preview", pose_mm_deg=[1, 0, 0, 0, 0, 0])["result"]
    assert not preview["ok"] and "emergency stop latched" in preview["reasons"][0]
    assert client.command("clear_faults")["ok"] and client.command("enable")["ok"]
    assert client.command("preview", pose_mm_deg=[1, 0, 0, 0, 0, 0])["result"]["ok"]


def _status(url: str, cookie: str | None = None) -> int:
    request = urllib.request.Request(url, headers={"Cookie": f"{TOKEN_COOKIE}={cookie}"} if cookie else {})
    try:
        with urllib.request.urlopen(request, timeout=5) as response:
            return response.status
    except urllib.error.HTTPError as exc:
        return exc.code


def test_static_files_and_downloads_follow_the_pages_token_rule(make_server):
    token = "s3cret-token-of-24-chars"
    server = make_server(host="0.0.0.0", token=token)
    base = f"http://127.0.0.1:{server.port}"
    for path in ("/static/app.js", "/static/vendor/uPlot.iife.min.js", "/events.jsonl"):
        assert _status(base + path) == 403, path
        assert _status(base + path + "?token=wrong-token-wrong-token") == 403, path
        assert _status(base + path + f"?token={token}") == 200, path
        assert _status(base + path, cookie=token) == 200, path
    with urllib.request.urlopen(base + f"/?token={token}", timeout=5) as page:
        assert f"{TOKEN_COOKIE}={token}" in page.headers["set-cookie"]
        assert "httponly" in page.headers["set-cookie"].lower()


def test_a_flooding_client_is_throttled_and_never_delays_the_others(server, open_client):
    flooder, other = open_client(server), open_client(server)
    preview = json.dumps({"cmd": "preview", "pose_mm_deg": [1, 0, 0, 0, 0, 0]})
    hold = json.dumps({"cmd": "jog_hold"})
    for k in range(5 * COMMAND_BURST):
        flooder.ws.send(preview if k % 10 == 0 else hold)      # and never reads its replies
    times = []
    for _ in range(20):
        start = time.perf_counter()
        assert other.command("teach_list")["ok"]
        times.append(time.perf_counter() - start)
    times.sort()
    assert times[len(times) // 2] < 0.25, times    # the median round trip stays short
    assert all(c.queue.qsize() <= QUEUE_LIMIT for c in server.app.state.clients.values())


def test_the_token_bucket_holds_a_client_to_its_rate():
    async def flood() -> tuple[float, _Client]:
        client = _Client("flooder", None)
        start = time.monotonic()
        for _ in range(COMMAND_BURST + 50):
            await client.throttle()
        return time.monotonic() - start, client

    elapsed, client = asyncio.run(flood())
    assert elapsed >= 50 / COMMAND_RATE * 0.9          # the burst at once, then COMMAND_RATE a second
    assert 0 < client.throttled_s <= 50 / COMMAND_RATE * 1.1           # it waited, for its own tokens only
