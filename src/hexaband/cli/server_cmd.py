"""`hexaband sim-server`: the digital twin as a TCP server speaking the controller's text protocol."""

from __future__ import annotations

import contextlib
import ctypes
import signal
import subprocess
import sys
from pathlib import Path
from typing import Annotated

import typer

from ..errors import HexabandError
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
    from .warm_cmd import kernel_cache_cold

    if robot_file is not None:
        readable_file("--robot", robot_file)
    for path in program or []:
        readable_file("--program", path)

    def make_twin():
        """The twin to serve: the robot, the plant, the envelope and the programs asked for."""
        from ..sim.controller import SimController

        robot = robot_from_option(robot_file)
        twin = SimController(robot, realtime=False, plant=plant_from_option(plant_file),
                             temperature=temperature_from_option(temperature))
        if envelope:
            from ..motion.envelope import install_envelope
            install_envelope(twin, robot)          # before serving: the server's own programs
        for path in program or []:
            buffers = twin.load_program_file(path.read_text(encoding="utf-8", errors="replace"))
            console.print(f"{path}: loaded into buffers {', '.join(map(str, buffers))}", highlight=False)
        return twin

    options = dict(host=host, port=port, realtime=realtime, max_connections=max_connections, protect=protect,
                   log=str(log) if log is not None else None, max_per_peer=max_per_peer, idle_timeout=idle_timeout)
    if kernel_cache_cold():
        # The first start after installing: listen now and answer ?3106 while another process
        # compiles the kernels into the cache, then make the twin from it (seconds).
        server = TwinServer(factory=lambda: (_warm_in_child(robot_file), make_twin())[1], **options)
        state = "starting: the kernels compile in another process first (?3106 until the twin is ready)"
    else:
        server = TwinServer(controller=make_twin(), **options)
        state = f"robot: {server.controller.robot.config.name}"
    if server.warning:
        err_console.print(f"[bold yellow]{server.warning}[/]", highlight=False)
    server.start()
    bound_host, bound_port = server.address
    mode = "real time" if realtime else "fast (not paced to the wall clock)"
    console.print(f"hexaband twin server on {bound_host}:{bound_port} ({server.url}), {mode}; {state}. "
                  "Ctrl-C stops it.", highlight=False, soft_wrap=True)
    server.serve_forever()
    if server.twin.error:
        raise HexabandError(f"sim-server: the twin could not be made: {server.twin.error}")


def _warm_in_child(robot_file: Path | None) -> None:
    """Run ``hexaband warm`` in a child process that ends with this one (Linux: the parent-death signal)."""
    def die_with_parent() -> None:
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)    # PR_SET_PDEATHSIG

    command = [sys.executable, "-c", "from hexaband.cli import main; main()", "warm", "--quiet"]
    if robot_file is not None:
        command += ["--robot", str(robot_file)]
    subprocess.run(command, check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   preexec_fn=die_with_parent if sys.platform.startswith("linux") else None)
