"""Run the pose IOC: the controller's host, the warm-up, and caproto's Channel Access server.

Network settings are the standard EPICS variables: ``EPICS_CAS_INTF_ADDR_LIST`` (interfaces to
listen on; hexaband's default is 127.0.0.1, so the IOC is reachable from this machine only),
``EPICS_CAS_SERVER_PORT`` (else ``EPICS_CA_SERVER_PORT``, else 5064), ``EPICS_CAS_BEACON_PORT``,
``EPICS_CAS_BEACON_ADDR_LIST`` and ``EPICS_CAS_AUTO_BEACON_ADDR_LIST`` (beacons go to 127.0.0.1 only
when the IOC listens on loopback alone and no beacon list is given).
"""

from __future__ import annotations

import asyncio
import ipaddress
import logging
import os
from typing import Callable

import numpy as np

from ..console.host import ControllerHost, open_host
from ..robot import Robot
from .platform import Platform
from .pvs import PoseIOC

__all__ = ["serve", "interfaces_from_environment", "warm_up"]

LOOPBACK = "127.0.0.1"


def interfaces_from_environment() -> list[str]:
    """Interfaces to listen on (``EPICS_CAS_INTF_ADDR_LIST``, default loopback); sets the beacon
    list to loopback when the IOC listens there alone and none is given."""
    given = os.environ.get("EPICS_CAS_INTF_ADDR_LIST", "").split()
    interfaces = [a.partition(":")[0] for a in given] or [LOOPBACK]
    if all(ipaddress.ip_address(a).is_loopback for a in interfaces) and not os.environ.get("EPICS_CAS_BEACON_ADDR_LIST"):
        os.environ["EPICS_CAS_BEACON_ADDR_LIST"] = LOOPBACK
        os.environ["EPICS_CAS_AUTO_BEACON_ADDR_LIST"] = "NO"
    return interfaces


class _OneLine(logging.Formatter):
    """caproto's log records as one line each: a refused put or an unanswered beacon is expected
    here, and its traceback would bury the IOC's own output."""

    def format(self, record: logging.LogRecord) -> str:
        text = f"{record.name}: {record.getMessage()}"
        if record.exc_info and record.exc_info[1] is not None:
            exc = record.exc_info[1]
            text += f" ({type(exc).__name__}: {' '.join(str(exc).split())})"
        return text


def quiet_caproto_logs() -> None:
    """caproto's warnings and errors to stderr, one line each."""
    handler = logging.StreamHandler()
    handler.setFormatter(_OneLine())
    log = logging.getLogger("caproto")
    log.handlers[:] = [handler]
    log.setLevel(logging.WARNING)
    log.propagate = False


def server_port() -> int:
    """The CA server port: ``EPICS_CAS_SERVER_PORT``, else ``EPICS_CA_SERVER_PORT``, else 5064."""
    for key in ("EPICS_CAS_SERVER_PORT", "EPICS_CA_SERVER_PORT"):
        if os.environ.get(key):
            return int(os.environ[key])
    return 5064


def warm_up(host: ControllerHost, enable: bool) -> None:
    """Enable the motors (``enable``) and plan a null move, so the first client's move does not wait
    for the planner's kernels to compile."""
    with host.locked():
        ctl = host.controller
        if enable and not np.all(ctl.enabled) and not ctl.faults:
            ctl.enable()
        pose = np.asarray(ctl.state().pose_command, dtype=np.float64)
        ctl.robot.check(pose)
        if np.all(ctl.enabled) and not ctl.moving:
            ctl.move_to(pose)


def serve(url: str, prefix: str, robot: Robot, realtime: bool = True, enable: bool = True,
          ready: Callable[[str, int, list[str]], None] | None = None) -> None:
    """Serve the pose IOC for the controller at ``url`` until interrupted.

    Parameters
    ----------
    url : str
        ``"sim"`` or ``"acs://host[:port]"``.
    prefix : str
        PV name prefix (``HB:`` gives ``HB:X``, ``HB:MSG`` …).
    robot : Robot
    realtime : bool
        For the twin: pace it to the wall clock.
    enable : bool
        Enable the motors at start.
    ready : callable, optional
        Called with the prefix, the TCP port and the interfaces once clients can connect.
    """
    from caproto.asyncio.server import Context

    interfaces = interfaces_from_environment()
    quiet_caproto_logs()
    host = open_host(url, robot, realtime=realtime)
    try:
        warm_up(host, enable)
        host.start()
        ioc = PoseIOC(Platform(host, robot), prefix=prefix)

        async def main() -> None:
            ctx = Context(ioc.pvdb, interfaces)
            ctx.ca_server_port = server_port()

            async def started(async_lib: object) -> None:
                if ready is not None:
                    ready(prefix, int(ctx.port), interfaces)
                await ioc.start()

            await ctx.run(startup_hook=started)

        asyncio.run(main())
    finally:
        host.stop()
