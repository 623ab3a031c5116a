"""Hostile-upload benchmark: another client's query latency while one client uploads a compile bomb,
against the same client's latency on the idle server in the same run.

Run ``python benchmarks/link_hostile.py``; it prints one JSON object. The twin server runs in its
own process (``hexaband sim-server``, real time). One client polls ``?1+1`` every 10 ms for
``IDLE_S`` s (the reference), then while a second client uploads a BLOCK of 120 lines of 700 sums
(432 kB, each line under 4096 characters) to buffer 2; the upload's reply is ``?1025`` (compile time
spent) or empty (compiled), and comes within the compile's wall bound (6 s) plus the upload.
``p99_ratio_bomb_to_idle`` is the poller's 99th-percentile latency during the upload over its idle one.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from typing import Any

import numpy as np

from common import json_ready, machine_info
from link import _start_server

IDLE_S = 3.0
BOMB = "BLOCK\r" + "".join("V0 = " + "+".join(["V0*2"] * 700) + "\r" for _ in range(120)) + "END\rSTOP\r"


def _connect(port: int) -> socket.socket:
    for _ in range(600):
        try:
            sock = socket.create_connection(("127.0.0.1", port), timeout=60)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            return sock
        except OSError:
            time.sleep(0.1)
    raise RuntimeError("the twin server did not start")


def _reply(sock: socket.socket) -> bytes:
    buf = b""
    while not buf.endswith(b"\r:"):
        chunk = sock.recv(65536)
        if not chunk:
            raise RuntimeError("the server closed the link")
        buf += chunk
    return buf


def _poll(sock: socket.socket, stop: threading.Event, out: list[float]) -> None:
    while not stop.is_set():
        t = time.perf_counter()
        sock.sendall(b"?1+1\r")
        _reply(sock)
        out.append(time.perf_counter() - t)
        time.sleep(0.01)


def _figures(latencies: list[float]) -> dict[str, float]:
    ms = np.array(latencies) * 1e3
    return {"n": len(ms), "p50_ms": float(np.percentile(ms, 50)), "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max())}


def main() -> None:
    t_start = time.perf_counter()
    proc, port = _start_server()
    try:
        bomber, poller = _connect(port), _connect(port)
        bomber.sendall(b"?VR\r")
        _reply(bomber)
        idle: list[float] = []
        stop = threading.Event()
        thread = threading.Thread(target=_poll, args=(poller, stop, idle))
        thread.start()
        time.sleep(IDLE_S)
        stop.set()
        thread.join()
        during: list[float] = []
        stop = threading.Event()
        thread = threading.Thread(target=_poll, args=(poller, stop, during))
        thread.start()
        t0 = time.perf_counter()
        bomber.sendall(b"#2W\r" + BOMB.encode() + b"#\r")
        reply = _reply(bomber).decode()
        upload_s = time.perf_counter() - t0
        stop.set()
        thread.join()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    idle_f, bomb_f = _figures(idle), _figures(during)
    out: dict[str, Any] = {
        "benchmark": "hexaband link: another client's latency while a compile bomb uploads, against idle, same run",
        "upload_reply": reply.strip("\r:"),
        "upload_reply_s": upload_s,
        "poller_idle": idle_f,
        "poller_during_upload": bomb_f,
        "p99_ratio_bomb_to_idle": bomb_f["p99_ms"] / idle_f["p99_ms"],
        "machine": machine_info(None),
        "settings": {"idle_s": IDLE_S, "bomb_chars": len(BOMB), "poll_interval_s": 0.01,
                     "server": "hexaband sim-server (real time) in its own process",
                     "total_runtime_s": time.perf_counter() - t_start},
    }
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
