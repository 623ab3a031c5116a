"""Fixtures for the console tests: a console on a free port, and a small websocket client."""

from __future__ import annotations

import json
import time
from contextlib import ExitStack
from pathlib import Path
from typing import Any, Callable, Iterator

import pytest

pytest.importorskip("fastapi", reason="the console needs fastapi and uvicorn (pip install -e '.[console]')")
pytest.importorskip("uvicorn", reason="the console needs fastapi and uvicorn")

import hexaband  # noqa: E402
from hexaband.console import ConsoleServer  # noqa: E402
from websockets.sync.client import connect as ws_connect  # noqa: E402

ARTIFACTS = Path(__file__).resolve().parents[2] / "out" / "test-artifacts" / "console"


class Client:
    """A websocket client of the console: commands with replies, and the newest frame."""

    def __init__(self, server: ConsoleServer, origin: str | None = None, token: str | None = None):
        url = server.ws_url() if token is None else server.ws_url().split("?")[0] + f"?token={token}"
        headers = {"Origin": server.origin if origin is None else origin}
        self._stack = ExitStack()
        self.ws = self._stack.enter_context(ws_connect(url, additional_headers=headers, open_timeout=5, close_timeout=1))
        self.model = json.loads(self.ws.recv(timeout=5))
        self.frame: dict[str, Any] | None = None
        self._id = 0

    def _read(self, timeout: float) -> dict[str, Any]:
        message = json.loads(self.ws.recv(timeout=timeout))
        if message["type"] == "frame":
            self.frame = message
        return message

    def command(self, cmd: str, timeout: float = 10.0, **args: Any) -> dict[str, Any]:
        """Send one command and return its reply."""
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "cmd": cmd, **args}))
        deadline = time.monotonic() + timeout
        while True:
            message = self._read(max(deadline - time.monotonic(), 0.01))
            if message["type"] == "reply" and message["id"] == self._id:
                return message

    def next_frame(self, timeout: float = 5.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while True:
            if self._read(max(deadline - time.monotonic(), 0.01))["type"] == "frame":
                return self.frame

    def wait_for(self, predicate: Callable[[dict[str, Any]], bool], timeout: float = 10.0) -> dict[str, Any]:
        """The first frame for which ``predicate`` holds (AssertionError after ``timeout`` s)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            frame = self.next_frame(timeout=max(deadline - time.monotonic(), 0.01))
            if predicate(frame):
                return frame
        raise AssertionError(f"no frame met the condition in {timeout} s; last: {self.frame and self.frame['faults']}")

    def close(self) -> None:
        self._stack.close()


@pytest.fixture
def make_server(tmp_path: Path) -> Iterator[Callable[..., ConsoleServer]]:
    """Start consoles (real time by default) and close them after the test."""
    servers: list[ConsoleServer] = []

    def make(**options: Any) -> ConsoleServer:
        options.setdefault("port", 0)
        options.setdefault("record_dir", tmp_path / "recordings")
        server = ConsoleServer(hexaband.load_robot(), **options).start()
        servers.append(server)
        return server

    yield make
    for server in servers:
        server.close()


@pytest.fixture
def server(make_server: Callable[..., ConsoleServer]) -> ConsoleServer:
    """A console on the twin paced in real time, on loopback."""
    return make_server()


@pytest.fixture
def client(server: ConsoleServer) -> Iterator[Client]:
    c = Client(server)
    yield c
    c.close()


@pytest.fixture
def open_client() -> Iterator[Callable[..., Client]]:
    """Open more clients (``open_client(server, origin=..., token=...)``); closed after the test."""
    clients: list[Client] = []

    def make(server: ConsoleServer, **options: Any) -> Client:
        c = Client(server, **options)
        clients.append(c)
        return c

    yield make
    for c in clients:
        try:
            c.close()
        except Exception:  # noqa: BLE001 - already closed by the test
            pass
