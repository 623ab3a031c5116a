"""The contract suite's back ends: every test runs on the in-process twin (``sim``) and on the link
client against a twin server in a thread of the test process (``acs``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import pytest

import hexaband
from hexaband.link import TwinServer


@dataclass
class Backend:
    """A controller behind the contract, and a way to look at the twin behind it."""

    ctl: Any
    twin: Callable[[], Any]          # the SimController behind ``ctl`` (itself for sim)
    locked: Callable[[], Any]        # context manager to hold while touching ``twin()``


class _NoLock:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


@pytest.fixture(scope="session")
def robot() -> hexaband.Robot:
    return hexaband.load_robot()


@pytest.fixture(params=["sim", "acs"])
def backend(request, robot):
    if request.param == "sim":
        ctl = hexaband.connect("sim", robot=robot)
        yield Backend(ctl, lambda: ctl, _NoLock)
        ctl.close()
        return
    with TwinServer(robot, port=0, realtime=False) as server:
        ctl = hexaband.connect(server.url, robot=robot, poll=0.002)
        yield Backend(ctl, lambda: server.controller, server.twin.locked)
        if not ctl.link.closed:
            ctl.close()


@pytest.fixture
def ctl(backend):
    return backend.ctl


@pytest.fixture
def enabled(ctl):
    ctl.enable()
    return ctl
