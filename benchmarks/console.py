"""Console benchmark: state frames per second to a websocket client, and E-stop latency.

Run ``python benchmarks/console.py``; it prints one JSON object. A ``ConsoleServer`` on the twin,
paced in real time as ``hexaband dashboard`` runs it, serves a websocket client in this process.

``frames_per_s``    frames the client receives per second at the console's default rate (30 Hz) and at
                    its highest (200 Hz), ``SECONDS`` s per repeat; baseline: ``console.frame()``
                    plus JSON encoding called back to back in process (no websocket, no pacing): the
                    most frames the frame builder could give.
``estop_latency``   from the client sending ``estop`` (mid-jog) to the twin's E-stop input being raised
                    (``console.estop_at``, same clock), to the reply, and to the first frame that shows
                    the latched ES fault; baseline: ``console.handle({"cmd": "estop"})`` called in
                    process from a thread while the twin runs (no websocket).
``round_trip_ms``   one client's ``teach_list`` round trip while another client floods the console
                    with ``FLOOD`` commands it never reads the replies of; baseline: the same round
                    trip with no other client (quiet).
"""

from __future__ import annotations

import json
import threading
import time
from contextlib import ExitStack
from pathlib import Path
from tempfile import TemporaryDirectory
from typing import Any

from common import json_ready, machine_info, stats

import hexaband
from hexaband.console import ConsoleServer
from websockets.sync.client import connect

SECONDS = 2.0
REPEATS = 3
ESTOPS = 8
RATES_HZ = (30.0, 200.0)
FLOOD = 1000
ROUND_TRIPS = 30


class _Client:
    def __init__(self, server: ConsoleServer):
        self._stack = ExitStack()
        self.ws = self._stack.enter_context(connect(server.ws_url(), additional_headers={"Origin": server.origin}))
        self.ws.recv(timeout=5)     # the model
        self.last: dict[str, Any] = {}

    def recv(self, timeout: float = 5.0) -> dict[str, Any]:
        message = json.loads(self.ws.recv(timeout=timeout))
        if message["type"] == "frame":
            self.last = message
        return message

    def command(self, cmd: str, **args: Any) -> dict[str, Any]:
        self.ws.send(json.dumps({"id": cmd, "cmd": cmd, **args}))
        while (m := self.recv())["type"] != "reply":
            pass
        return m

    def close(self) -> None:
        self._stack.close()


def frames_per_second(server: ConsoleServer) -> float:
    client = _Client(server)
    try:
        client.recv()
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < SECONDS:
            if client.recv()["type"] == "frame":
                n += 1
        return n / (time.perf_counter() - t0)
    finally:
        client.close()


def frame_builder_rate(server: ConsoleServer) -> float:
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < SECONDS:
        json.dumps(server.console.frame())
        n += 1
    return n / (time.perf_counter() - t0)


def _arm(client: _Client) -> None:
    """Clear, enable and start a long jog so the E-stop lands on a moving robot."""
    while client.recv().get("moving", True):
        pass
    client.command("clear_faults")
    client.command("enable")
    x = client.last.get("pose_command_mm_deg", [0.0])[0]
    reply = client.command("jog", axis="x", step=20.0, direction=1 if x < 0 else -1, speed=20.0)
    if not reply["ok"]:
        raise RuntimeError(f"jog refused: {reply['reason']}")
    deadline = time.monotonic() + 5.0
    while not client.recv().get("moving", False):
        if time.monotonic() > deadline:
            raise RuntimeError("the jog did not start")


def estop_latencies(server: ConsoleServer) -> dict[str, list[float]]:
    client = _Client(server)
    out: dict[str, list[float]] = {"to_twin_estop": [], "to_reply": [], "to_fault_frame": [],
                                   "baseline_in_process": []}
    try:
        for k in range(2 * ESTOPS):
            _arm(client)
            time.sleep(0.1)
            if k % 2:       # baseline: the same command without the websocket
                t0 = time.perf_counter()
                worker = threading.Thread(target=server.console.handle, args=({"cmd": "estop"},))
                worker.start()
                worker.join()
                out["baseline_in_process"].append(server.console.estop_at - t0)
                continue
            t0 = time.perf_counter()
            client.ws.send(json.dumps({"id": "estop", "cmd": "estop"}))
            replied = None
            while True:
                m = client.recv()
                if m["type"] == "reply" and replied is None:
                    replied = time.perf_counter()
                if m["type"] == "frame" and m["estop"] and replied is not None:
                    break
            out["to_fault_frame"].append(time.perf_counter() - t0)
            out["to_reply"].append(replied - t0)
            out["to_twin_estop"].append(server.console.estop_at - t0)
        return out
    finally:
        client.close()


def round_trips(server: ConsoleServer, flood: bool) -> list[float]:
    """s of ``teach_list`` round trips of one client, with or without another flooding the console."""
    client = _Client(server)
    flooder = _Client(server) if flood else None
    try:
        if flooder is not None:
            message = json.dumps({"cmd": "preview", "pose_mm_deg": [1, 0, 0, 0, 0, 0]})
            for _ in range(FLOOD):
                flooder.ws.send(message)
        out = []
        for _ in range(ROUND_TRIPS):
            t0 = time.perf_counter()
            client.command("teach_list")
            out.append(time.perf_counter() - t0)
        return out
    finally:
        client.close()
        if flooder is not None:
            flooder.close()


def main() -> None:
    t_start = time.perf_counter()
    robot = hexaband.load_robot()
    fps: dict[str, list[float]] = {f"websocket_{r:g}_hz": [] for r in RATES_HZ}
    fps["baseline_frame_builder"] = []
    with TemporaryDirectory() as tmp:
        for rate in RATES_HZ:
            with ConsoleServer(robot, port=0, rate_hz=rate, record_dir=Path(tmp)) as server:
                for _ in range(REPEATS):
                    fps[f"websocket_{rate:g}_hz"].append(frames_per_second(server))
                if rate == RATES_HZ[0]:
                    for _ in range(REPEATS):
                        fps["baseline_frame_builder"].append(frame_builder_rate(server))
        with ConsoleServer(robot, port=0, record_dir=Path(tmp)) as server:
            latency = estop_latencies(server)
            trips = {"baseline_quiet": round_trips(server, flood=False),
                     "while_another_client_floods": round_trips(server, flood=True)}
    out: dict[str, Any] = {
        "benchmark": "hexaband console: state frames to a websocket client, E-stop latency",
        "frames_per_s": {name: stats(values, higher_is_better=True) for name, values in fps.items()},
        "estop_latency_ms": {name: {k: v * 1e3 for k, v in stats(values, higher_is_better=False).items()}
                             for name, values in latency.items()},
        "round_trip_ms": {name: {k: v * 1e3 for k, v in stats(values, higher_is_better=False).items()}
                          for name, values in trips.items()},
        "machine": machine_info(None),
        "settings": {"seconds_per_repeat": SECONDS, "repeats": REPEATS, "estops": ESTOPS, "rates_hz": RATES_HZ,
                     "flood_commands": FLOOD, "round_trips": ROUND_TRIPS,
                     "server": "ConsoleServer on the twin in real time, in process; client: websockets sync",
                     "total_runtime_s": time.perf_counter() - t_start},
    }
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
