"""A server that listens before its twin exists (``sim-server`` on a cold kernel cache): every request
gets ``?3106`` at once and ``?VR`` its answer while the twin is made elsewhere; then the twin serves,
on the connections already open. A twin that cannot be made stops the server with the reason."""

from __future__ import annotations

import struct
import threading
import time

import hexaband
from hexaband.control import codes
from hexaband.errors import ConfigError
from hexaband.link import TwinServer
from hexaband.link.binary import read_request


def test_clients_are_answered_at_once_while_the_twin_is_made_then_served_by_it(robot, terminal_at):
    release = threading.Event()

    def factory():
        release.wait(60)                 # stands in for the kernels compiling in another process
        return hexaband.connect("sim", robot=robot)

    with TwinServer(port=0, realtime=False, factory=factory) as server:
        t = terminal_at(server.address)
        started = time.perf_counter()
        assert t.ask("?VR") == codes.FIRMWARE_VERSION
        assert t.ask("?APOS(0)") == f"?{codes.STARTING}"
        assert t.ask("ENABLE (0,1,2,4,5,6)") == f"?{codes.STARTING}"
        assert "starting" in t.ask(f"??{codes.STARTING}")
        assert t.ask("#0W") == f"?{codes.STARTING}"
        t.send(read_request("FPOS", 0, 7))
        while len(t.pending) < 11:
            t.pending += t.sock.recv(65536)
        assert t.pending[:2] == b"\xe3\xf0" and t.pending[4:9] == f"?{codes.STARTING}".encode()
        t.pending = t.pending[11:]
        assert time.perf_counter() - started < 2.0 and not server.twin.ready
        release.set()
        deadline = time.monotonic() + 30
        while t.ask("?APOS(0)") == f"?{codes.STARTING}":
            assert time.monotonic() < deadline, "the twin never took over"
            time.sleep(0.01)
        assert float(t.ask("?APOS(0)")) == 0.0 and server.twin.ready
        assert t.ask("ENABLE (0,1,2,4,5,6)") == ""
        t.send(read_request("FPOS", 0, 7))
        while len(t.pending) < 4 + 64:
            t.pending += t.sock.recv(65536)
        assert len(struct.unpack("<8d", t.pending[4:68])) == 8


def test_a_twin_that_cannot_be_made_stops_the_server_with_its_reason():
    def factory():
        raise ConfigError([("bands[2].thickness", "-1 mm; give a positive thickness")], "broken.toml")

    server = TwinServer(port=0, realtime=False, factory=factory).start()
    try:
        deadline = time.monotonic() + 10
        while not server.twin.stopped:
            assert time.monotonic() < deadline
            time.sleep(0.01)
        assert "bands[2].thickness" in server.twin.error
    finally:
        server.close()
