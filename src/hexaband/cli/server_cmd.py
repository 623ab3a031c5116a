"""`hexaband sim-server`: the digital twin as a TCP server speaking the controller's text protocol."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import (PlantOption, RobotOption, TemperatureOption, console, err_console, plant_from_option,
                     readable_file, robot_from_option, temperature_from_option)

HostOption = Annotated[str, typer.Option("--host", help="Address to listen on; anything but loopback is "
                                                      "reachable from other machines.")]
PortOption = Annotated[int, typer.Option("--port", help="TCP port (the controller's is 701, which needs "
                                                      "privileges); 0 picks a free port.")]
RealtimeOption = Annotated[bool, typer.Option("--realtime/--no-realtime",
                                              help="Pace the twin to the wall clock, or run it as fast as "
                                                   "possible (for tests).")]


MaxConnectionsOption = Annotated[int, typer.Option("--max-connections", help="Clients served at once; one more is "
                                                  "refused with ?3104 and disconnected.")]
ProtectOption = Annotated[bool, typer.Option("--protect", help="Refuse network writes to safety masks and "
                                            "configuration (FMASK, FDEF, limits) with ?3103.")]
MaxPerPeerOption = Annotated[int | None, typer.Option("--max-per-peer", help="Connections one peer address may "
                                                    "hold at once (default: 7/8 of --max-connections); one "
                                                    "more is refused with ?3104.")]
IdleTimeoutOption = Annotated[float | None, typer.Option("--idle-timeout", help="Close a connection that has sent "
                                                        "nothing for this many s (default: never; EPICS keeps "
                                                        "an idle link open). A line begun and not ended "
                                                        "within 10 s always closes its connection.")]
EnvelopeOption = Annotated[bool, typer.Option("--envelope", help="Run the generated safety envelope and its "
                                              "supervisor in buffers 8 and 9, loaded by the server itself "
                                              "(with --protect no client can change them).")]
LogOption = Annotated[Path | None, typer.Option("--log", help="Append one line per connection and per command "
                                               "(time, peer, line, reply code) to this file.")]
ProgramOption = Annotated[list[Path] | None, typer.Option("--program", help="An exported ACSPL+ program file "
                                                      "(#/ header, #N buffer separators) to load into the buffers "
                                                      "it names before serving; each AUTOEXEC label starts. "
                                                      "Repeatable.")]


def register(app: typer.Typer) -> None:
    app.command("sim-server")(sim_server)


def sim_server(host: HostOption = "127.0.0.1", port: PortOption = 701, robot_file: RobotOption = None,
               realtime: RealtimeOption = True, max_connections: MaxConnectionsOption = 32,
               protect: ProtectOption = False, log: LogOption = None, max_per_peer: MaxPerPeerOption = None,
               idle_timeout: IdleTimeoutOption = None, program: ProgramOption = None,
               plant_file: PlantOption = None, temperature: TemperatureOption = None,
               envelope: EnvelopeOption = False) -> None:
    """Serve the digital twin over TCP: ACSPL+ lines ended by CR, replies ended by CR and ':'.

    Connect with hexaband.connect("acs://HOST:PORT") or any terminal (e.g. `nc HOST PORT`, then
    ?FPOS(0)). Stop with Ctrl-C.
    """
    from ..link.server import TwinServer
    from ..sim.controller import SimController

    robot = robot_from_option(robot_file)
    twin = SimController(robot, realtime=False, plant=plant_from_option(plant_file),
                         temperature=temperature_from_option(temperature))
    if envelope:
        from ..motion.envelope import install_envelope
        install_envelope(twin, robot)          # before serving: the server's own programs
    server = TwinServer(robot, host=host, port=port, realtime=realtime, max_connections=max_connections,
                        protect=protect, log=str(log) if log is not None else None, controller=twin,
                        max_per_peer=max_per_peer, idle_timeout=idle_timeout)
    if server.warning:
        err_console.print(f"[bold yellow]{server.warning}[/]", highlight=False)
    for path in program or []:
        with server.twin.locked():
            buffers = server.controller.load_program_file(readable_file("--program", path).read_text(encoding="utf-8", errors="replace"))
        console.print(f"{path}: loaded into buffers {', '.join(map(str, buffers))}", highlight=False)
    bound_host, bound_port = server.address
    mode = "real time" if realtime else "fast (not paced to the wall clock)"
    console.print(f"hexaband twin server on {bound_host}:{bound_port} ({server.url}), {mode}; robot: "
                  f"{robot.config.name}. Ctrl-C stops it.", highlight=False, soft_wrap=True)
    server.serve_forever()
