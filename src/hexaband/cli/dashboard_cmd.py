"""`hexaband dashboard`: the operator console in the browser (default: the twin, paced in real time)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import HexabandError, InputError

from .common import (COMMAND, PlantOption, RobotOption, TemperatureOption, console, err_console, number, output_dir,
                     plant_from_option, robot_from_option, temperature_from_option)

ControllerOption = Annotated[str, typer.Option("--controller", "-c",
                                               help="Controller URL: 'sim' (the twin, real time) or "
                                                    "'acs://host[:port]'.")]
PortOption = Annotated[int, typer.Option("--port", help="TCP port of the console; 0 picks a free port.")]
HostOption = Annotated[str, typer.Option("--host", help="Address to listen on. Anything but loopback is "
                                                      "reachable from other machines.")]
TokenOption = Annotated[str | None, typer.Option("--token", envvar="HEXABAND_CONSOLE_TOKEN",
                                                 help="Token every request must bring (≥ 16 characters; "
                                                      "generated when not given): ?token= in the URL or "
                                                      "'Authorization: token ...'.")]
NoTokenOption = Annotated[bool, typer.Option("--no-token", help="Require no token (loopback only: any user of "
                                                               "this machine can then drive the console).")]
RateOption = Annotated[float, typer.Option("--rate", help="State frames per second to each page.")]
RecordOption = Annotated[Path, typer.Option("--record-dir", help="Folder for scope recordings (HDF5).",
                                            file_okay=False)]


def register(app: typer.Typer) -> None:
    app.command("dashboard", **COMMAND)(dashboard)


def dashboard(controller: ControllerOption = "sim", port: PortOption = 8765, host: HostOption = "127.0.0.1",
              token: TokenOption = None, rate: RateOption = 30.0, record_dir: RecordOption = Path("out/console"),
              robot_file: RobotOption = None, plant_file: PlantOption = None,
              temperature: TemperatureOption = None, no_token: NoTokenOption = False) -> None:
    """Serve the operator console: 3D view, status lamps, jog, move-to with a reachability preview,
    E-stop, scope with HDF5 recording and the program runner. Open the printed URL; Ctrl-C stops it.
    """
    output_dir("--record-dir", record_dir)
    if controller != "sim" and (plant_file is not None or temperature is not None):
        raise InputError("--plant and --temperature: the twin's settings; give them with --controller sim")
    twin = {"plant": plant_from_option(plant_file), "temperature": temperature_from_option(temperature)}
    number("--port", port, "", 0, 65535)
    number("--rate", rate, "frames/s", 0.0, 240.0, low_open=True)
    try:
        from ..console import ConsoleServer
        from ..console.security import is_loopback
    except ImportError as exc:     # fastapi / uvicorn missing
        raise HexabandError(f"the console needs fastapi and uvicorn ({exc}); install them with "
                            "pip install 'fastapi>=0.110,<1' 'uvicorn[standard]>=0.29,<1'") from None

    server = ConsoleServer(robot_from_option(robot_file), controller=controller, host=host, port=port,
                           token=token, rate_hz=rate, record_dir=record_dir, twin=twin if controller == "sim" else None,
                           no_token=no_token)
    if not is_loopback(host):
        err_console.print(f"[bold yellow]warning: the console listens on {host}, reachable from other machines; "
                          "it requires the token in the URL below.[/]", highlight=False)
    console.print(f"hexaband console for {controller} on {server.url} — Ctrl-C stops it.", highlight=False,
                  soft_wrap=True)
    server.serve_forever()
