"""The pose IOC in a subprocess on free ports, and Channel Access clients isolated to it.

The EPICS variables are set before pyepics loads libca: the clients search 127.0.0.1 only, on the
IOC's port, so tests never see (or disturb) another IOC on the network.
"""

from __future__ import annotations

import os
import random
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import pytest

pytest.importorskip("caproto", reason="the IOC needs caproto (pip install -e '.[ioc]')")


def _free_port() -> int:
    """A port free for both TCP and UDP on loopback (the CA server binds both)."""
    for _ in range(100):
        port = random.randint(20000, 60000)
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as tcp, \
                socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as udp:
            try:
                tcp.bind(("127.0.0.1", port))
                udp.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError("no free port for the IOC")


SERVER_PORT, LINK_SERVER_PORT, REPEATER_PORT = _free_port(), _free_port(), _free_port()
ENVIRONMENT = {
    "EPICS_CA_SERVER_PORT": str(SERVER_PORT), "EPICS_CAS_SERVER_PORT": str(SERVER_PORT),
    "EPICS_CA_REPEATER_PORT": str(REPEATER_PORT), "EPICS_CAS_BEACON_PORT": str(REPEATER_PORT),
    # Each IOC has its own port (two servers cannot share one UDP search port); clients search both.
    "EPICS_CA_ADDR_LIST": f"127.0.0.1 127.0.0.1:{LINK_SERVER_PORT}", "EPICS_CA_AUTO_ADDR_LIST": "NO",
    "EPICS_CAS_INTF_ADDR_LIST": "127.0.0.1",
}
os.environ.update(ENVIRONMENT)

epics = pytest.importorskip("epics", reason="the IOC tests need pyepics")

SRC = Path(__file__).resolve().parents[2] / "src"
PREFIX = f"HBT{random.randint(0, 99999)}:"
START_TIMEOUT_S = 300.0    # a fresh checkout compiles the planner's kernels before the IOC serves


def _hexaband(*args: str) -> list[str]:
    return [sys.executable, "-c", "from hexaband.cli import main; main()", *args]


@contextmanager
def _serving(log_dir: Path, prefix: str, *args: str, port: int = SERVER_PORT) -> Iterator[str]:
    """`hexaband ioc --prefix PREFIX ARGS…` on CA ``port`` until the block ends; yields the prefix once
    it serves."""
    env = {**os.environ, **ENVIRONMENT, "EPICS_CAS_SERVER_PORT": str(port), "EPICS_CA_SERVER_PORT": str(port),
           "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    log = (log_dir / "ioc.log").open("w+")
    proc = subprocess.Popen(_hexaband("ioc", "--prefix", prefix, *args), env=env, stdout=log,
                            stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        readback = epics.PV(prefix + "X.RBV")
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                log.seek(0)
                pytest.fail(f"hexaband ioc exited: {log.read()}")
            if readback.wait_for_connection(timeout=1.0):
                break
        else:
            pytest.fail("hexaband ioc did not serve X.RBV")
        yield prefix
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


@pytest.fixture(scope="session")
def ioc(tmp_path_factory) -> Iterator[str]:
    """`hexaband ioc` on the twin (real time); yields the PV prefix."""
    with _serving(tmp_path_factory.mktemp("ioc"), PREFIX) as prefix:
        yield prefix


@pytest.fixture(scope="module")
def sim_server() -> Iterator[subprocess.Popen]:
    """`hexaband sim-server` on a free port (``.port``)."""
    port = _free_port()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    server = subprocess.Popen(_hexaband("sim-server", "--port", str(port)), env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    server.port = port
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        yield server
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.fixture(scope="module")
def link_ioc(tmp_path_factory, sim_server) -> Iterator[str]:
    """`hexaband ioc --controller acs://…` in front of `hexaband sim-server`; yields the PV prefix."""
    with _serving(tmp_path_factory.mktemp("link-ioc"), "L" + PREFIX, "--controller",
                  f"acs://127.0.0.1:{sim_server.port}", port=LINK_SERVER_PORT) as prefix:
        yield prefix


def caget(name: str, **kwargs):
    value = epics.caget(name, timeout=5.0, **kwargs)
    assert value is not None, f"no answer from {name}"
    return value


def message(prefix: str) -> str:
    """The IOC's last refusal text."""
    return str(caget(prefix + "MSG", as_string=True, use_monitor=False))


def wait_done(prefix: str, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if caget(prefix + "DMOV", use_monitor=False) == 1:
            return
        time.sleep(0.05)
    raise AssertionError(f"{prefix}DMOV stayed 0 for {timeout} s")
