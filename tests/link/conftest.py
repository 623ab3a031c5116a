"""Shared fixtures for the link tests: a twin server on a free loopback port, raw terminals and clients."""

from __future__ import annotations

import socket
import time

import pytest

import hexaband
from hexaband.link import LinkController, TwinServer


@pytest.fixture(scope="session")
def robot() -> hexaband.Robot:
    """The packaged default robot."""
    return hexaband.load_robot()


@pytest.fixture
def server(robot):
    """A fast (unpaced) twin server on a free loopback port."""
    with TwinServer(robot, port=0, realtime=False) as srv:
        yield srv


@pytest.fixture
def realtime_server(robot):
    """A twin server paced to the wall clock, on a free loopback port."""
    with TwinServer(robot, port=0, realtime=True) as srv:
        yield srv


class Terminal:
    """A raw protocol client: send lines (or bytes), read replies ending in CR + ':'."""

    def __init__(self, address: tuple[str, int], timeout: float = 10.0):
        self.sock = socket.create_connection(address, timeout=timeout)
        self.pending = b""

    def send(self, data: bytes | str) -> None:
        self.sock.sendall(data.encode() if isinstance(data, str) else data)

    def reply(self) -> str:
        """The next reply's text (without CR + ':')."""
        while b"\r:" not in self.pending:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError(f"server closed the connection; pending {self.pending!r}")
            self.pending += chunk
        text, self.pending = self.pending.split(b"\r:", 1)
        return text.decode()

    def ask(self, line: str) -> str:
        """Send one line ended by CR and return its reply."""
        self.send(line + "\r")
        return self.reply()

    def nothing_pending(self, wait: float = 0.05) -> bool:
        """True when no further bytes arrive within ``wait`` s."""
        self.sock.settimeout(wait)
        try:
            data = self.sock.recv(65536)
        except TimeoutError:
            return not self.pending
        finally:
            self.sock.settimeout(10.0)
        self.pending += data
        return False

    def close(self) -> None:
        self.sock.close()


@pytest.fixture
def terminal_at():
    """``terminal_at((host, port))``: a new raw connection (closed after the test)."""
    opened: list[Terminal] = []

    def make(address: tuple[str, int]) -> Terminal:
        t = Terminal(address)
        opened.append(t)
        return t

    yield make
    for t in opened:
        t.close()


@pytest.fixture
def terminal(server, terminal_at):
    """``terminal()``: a new raw connection to the fast server."""
    return lambda: terminal_at(server.address)


@pytest.fixture
def link(server, robot) -> LinkController:
    """A LinkController on the fast server."""
    ctl = hexaband.connect(server.url, robot=robot)
    yield ctl
    ctl.close()


@pytest.fixture(scope="session")
def until():
    """``until(predicate, timeout=10)``: poll until the predicate holds; False if ``timeout`` s pass first."""

    def poll(predicate, timeout: float = 10.0, period: float = 0.005) -> bool:
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                return False
            time.sleep(period)
        return True

    return poll
