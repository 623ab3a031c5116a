"""The typer application: registers every command group and turns hexaband errors into messages."""

from __future__ import annotations

import sys

import typer

from ..errors import HexabandError
from . import (accuracy_cmd, acspl_cmd, analysis_cmd, calibrate_cmd, compensation_cmd, dashboard_cmd, demo_cmd,
               kinematics_cmd, robot_cmd, run_cmd, server_cmd, tour_cmd)
from .common import err_console

app = typer.Typer(
    name="hexaband",
    help="Motion control, digital twin and analysis for six-band parallel robots. "
         "Lengths in mm, angles in degrees; --json for machine-readable output.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.add_typer(robot_cmd.app, name="robot")
kinematics_cmd.register(app)
compensation_cmd.register(app)
accuracy_cmd.register(app)
tour_cmd.register(app)
demo_cmd.register(app)
server_cmd.register(app)
acspl_cmd.register(app)
analysis_cmd.register(app)
run_cmd.register(app)
calibrate_cmd.register(app)
dashboard_cmd.register(app)


def main() -> None:
    """Console entry point: run the app, print hexaband errors without a traceback (exit code 2)."""
    try:
        app()
    except HexabandError as exc:
        err_console.print(f"[bold red]error:[/] {exc}", highlight=False, markup=True)
        sys.exit(2)
