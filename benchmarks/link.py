"""Link benchmark: round trips per second over loopback to ``hexaband sim-server``, against a bare
TCP echo measured in the same run.

Run ``python benchmarks/link.py``; it prints one JSON object. The twin server runs in a separate
process (``hexaband sim-server``, real time, as a user starts it), so the client and the server do
not share one interpreter lock. Cases, each ``N`` requests one at a time, ``REPEATS`` repeats:

``client_query``   ``ctl.read("FPOS(0)")`` through :class:`~hexaband.link.client.LinkController`: the
                   request, the twin's (cached) compiled query, the reply parsed to a float.
``client_command`` ``ctl.write("VEL(0)", 100)``: an immediate assignment.
``binary_read``    one binary array read of ``FPOS(0..7)`` (64-bit reals) through the client's connection.
``state``          ``ctl.state()``: TIME and four binary array reads of all axes, forward kinematics.
``echo``           ``?FPOS(0)`` CR sent to a bare TCP echo server in this process that answers every
                   line with ``651.38`` CR ``:`` (the socket round trip and Python alone).

``ratio_client_query_to_echo`` (the median over the repeats of the client's query rate over the echo's
rate in the same repeat) is the figure the link aims at (≥ 0.3).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

import hexaband
from common import json_ready, machine_info, stats

N = 2000
REPEATS = 3
SRC = Path(__file__).resolve().parents[1] / "src"


def _echo_server() -> socket.socket:
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)

    def serve() -> None:
        conn, _ = srv.accept()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        while conn.recv(4096):
            conn.sendall(b"651.38\r:")

    threading.Thread(target=serve, daemon=True).start()
    return srv


def _rate(action: Callable[[], Any], n: int = N) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        action()
    return n / (time.perf_counter() - t0)


def _start_server() -> tuple[subprocess.Popen, int]:
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-c", "from hexaband.cli import main; main()", "sim-server",
                             "--port", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return proc, port


def _connect(port: int, robot: hexaband.Robot):
    for _ in range(300):
        try:
            return hexaband.connect(f"acs://127.0.0.1:{port}", robot=robot)
        except hexaband.HexabandError:
            time.sleep(0.1)
    raise RuntimeError("the twin server did not start")


def main() -> None:
    t_start = time.perf_counter()
    robot = hexaband.load_robot()
    proc, port = _start_server()
    try:
        ctl = _connect(port, robot)
        srv = _echo_server()
        echo = socket.create_connection(srv.getsockname())
        echo.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

        def echo_query() -> None:
            echo.sendall(b"?FPOS(0)\r")
            buf = b""
            while not buf.endswith(b":"):
                buf += echo.recv(4096)

        cases: dict[str, Callable[[], Any]] = {
            "client_query": lambda: ctl.read("FPOS(0)"),
            "client_command": lambda: ctl.write("VEL(0)", 100.0),
            "binary_read": lambda: ctl.link.read_array("FPOS", 0, 7),
            "echo": echo_query,
        }
        for action in cases.values():
            _rate(action, 200)                            # warm-up
        rates: dict[str, list[float]] = {name: [] for name in [*cases, "state"]}
        ratios: list[float] = []
        for _ in range(REPEATS):
            for name, action in cases.items():
                rates[name].append(_rate(action))
            rates["state"].append(_rate(ctl.state, 200))
            ratios.append(rates["client_query"][-1] / rates["echo"][-1])
        ctl.close()
        echo.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    out: dict[str, Any] = {
        "benchmark": "hexaband link: round trips over loopback against a bare TCP echo, same run",
        "requests_per_s": {name: stats(values, higher_is_better=True) for name, values in rates.items()},
        "ratio_client_query_to_echo": sorted(ratios)[len(ratios) // 2],
        "ratio_client_query_to_echo_all": ratios,
        "machine": machine_info(None),
        "settings": {"requests_per_repeat": N, "repeats": REPEATS,
                     "server": "hexaband sim-server (real time) in its own process",
                     "total_runtime_s": time.perf_counter() - t_start},
    }
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
