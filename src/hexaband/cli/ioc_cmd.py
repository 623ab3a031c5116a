"""`hexaband ioc`: the controller behind an EPICS Channel Access server with pose positioners."""

from __future__ import annotations

import contextlib

from typing import Annotated

import typer

from ..errors import HexabandError, InputError
from .common import COMMAND, RobotOption, console, robot_from_option

ControllerOption = Annotated[str, typer.Option("--controller", help="'sim' (the twin) or acs://HOST[:PORT].")]
PrefixOption = Annotated[str, typer.Option("--prefix", help="PV name prefix: HB: serves HB:X … HB:C, HB:MSG, …")]
RealtimeOption = Annotated[bool, typer.Option("--realtime/--no-realtime",
                                              help="Twin only: pace it to the wall clock, or run it as fast "
                                                   "as possible.")]
EnableOption = Annotated[bool, typer.Option("--enable/--no-enable", help="Enable the six motors at start.")]


def register(app: typer.Typer) -> None:
    app.command("ioc", **COMMAND)(ioc)


def ioc(controller: ControllerOption = "sim", prefix: PrefixOption = "HB:", robot_file: RobotOption = None,
        realtime: RealtimeOption = True, enable: EnableOption = True) -> None:
    """Serve the controller over EPICS Channel Access: motor records X Y Z (mm) and A B C (deg) whose
    readback is the measured pose, a coordinated move (POSE + GO), frames, bands, faults, enable,
    E-stop and feed override. Listens on 127.0.0.1 unless EPICS_CAS_INTF_ADDR_LIST says otherwise;
    ports from EPICS_CAS_SERVER_PORT / EPICS_CA_SERVER_PORT. Stop with Ctrl-C.
    """
    try:
        from ..ioc import serve
    except ImportError as exc:     # caproto missing
        raise HexabandError(f"the IOC needs caproto ({exc}); install it with pip install 'caproto>=1.1,<2' "
                            "(or the ioc extra: pip install -e '.[ioc]')") from None

    if not prefix or any(c.isspace() for c in prefix):
        raise InputError(f"--prefix {prefix!r}: give a PV name prefix without spaces, e.g. HB:")
    if controller != "sim" and not controller.startswith("acs://"):
        raise InputError(f"--controller {controller!r}: give 'sim' or acs://HOST[:PORT]")
    robot = robot_from_option(robot_file)

    def ready(name: str, port: int, interfaces: list[str]) -> None:
        console.print(f"hexaband ioc: {name}X … {name}C, {name}POSE, {name}MSG on {', '.join(interfaces)} "
                      f"port {port}, controller {controller}; robot: {robot.config.name}. Ctrl-C stops it.",
                      highlight=False, soft_wrap=True)

    with contextlib.suppress(KeyboardInterrupt):        # Ctrl-C is the normal way to stop the IOC
        serve(controller, prefix, robot, realtime=realtime, enable=enable, ready=ready)
