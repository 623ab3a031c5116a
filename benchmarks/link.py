"""Link benchmark: query round trips per second over loopback to ``hexaband sim-server``.

Run ``python benchmarks/link.py``; it prints one JSON object. The twin server runs in this process
(fast mode, its own threads), the client is ``hexaband.link.connection.Connection``. Cases, each
``N`` requests, ``REPEATS`` repeats:

``query``        ``?FPOS(0)``: parse, compile and evaluate on the twin, one reply.
``command``      ``VEL(0)=100``: an immediate assignment.
``baseline``     the same request/reply pattern against a bare TCP echo server on loopback (a thread
                 that answers every CR-ended line with ``0`` CR ``:``): the cost of the socket round trip
                 and Python's threads alone, without the controller.
"""

from __future__ import annotations

import json
import socket
import socketserver
import threading
import time
from typing import Any

import hexaband
from hexaband.link import TwinServer
from hexaband.link.connection import Connection
from common import json_ready, machine_info, stats

N = 2000
REPEATS = 5


class _Echo(socketserver.StreamRequestHandler):
    def handle(self) -> None:
        buffer = b""
        while True:
            data = self.request.recv(4096)
            if not data:
                return
            buffer += data
            while b"\r" in buffer:
                _, buffer = buffer.split(b"\r", 1)
                self.request.sendall(b"0\r:")


def rate(connection: Connection, line: str) -> float:
    """Requests per second of ``line`` over ``connection``."""
    t0 = time.perf_counter()
    for _ in range(N):
        connection.request(line)
    return N / (time.perf_counter() - t0)


def main() -> None:
    t_start = time.perf_counter()
    robot = hexaband.load_robot()
    echo = socketserver.ThreadingTCPServer(("127.0.0.1", 0), _Echo)
    echo.daemon_threads = True
    threading.Thread(target=echo.serve_forever, daemon=True).start()
    rates: dict[str, list[float]] = {"query": [], "command": [], "baseline": []}
    with TwinServer(robot, port=0, realtime=False) as server:
        twin_link = Connection(*server.address)
        echo_link = Connection(*echo.server_address)
        rate(twin_link, "?FPOS(0)")                  # warm-up
        for _ in range(REPEATS):
            rates["query"].append(rate(twin_link, "?FPOS(0)"))
            rates["command"].append(rate(twin_link, "VEL(0)=100"))
            rates["baseline"].append(rate(echo_link, "?FPOS(0)"))
        twin_link.close()
        echo_link.close()
    echo.shutdown()
    out: dict[str, Any] = {
        "benchmark": "hexaband link: request round trips over loopback",
        "requests_per_s": {name: stats(values, higher_is_better=True) for name, values in rates.items()},
        "round_trip_us_median": {name: 1e6 / sorted(values)[len(values) // 2] for name, values in rates.items()},
        "machine": machine_info(None),
        "settings": {"requests_per_repeat": N, "repeats": REPEATS, "server": "TwinServer fast mode, in process",
                     "socket": socket.SOCK_STREAM.name, "total_runtime_s": time.perf_counter() - t_start},
    }
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
