"""`hexaband acspl`: write the CONNECT inverse-kinematics ACSPL+ program for a robot file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import InputError
from .common import COMMAND, RobotOption, err_console, level_option, output_file, robot_from_option

OutOption = Annotated[Path | None, typer.Option("--out", "-o", help="File to write; default: standard output.",
                                                dir_okay=False)]
SupervisorOption = Annotated[bool, typer.Option("--supervisor", help="Write the safety supervisor (its own buffer, "
                                                "AUTOEXEC) instead of the CONNECT program.")]


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(acspl)


def acspl(robot_file: RobotOption = None,
          level: Annotated[str | None, typer.Option(
              "--level", help="Transmission model: ideal, winding, full, elastic or thermal (elastic at the "
              "temperature in HXTEMP); default: the level the robot file was calibrated for, else full.",
              show_default=False)] = None,
          out: OutOption = None, supervisor: SupervisorOption = False) -> None:
    """ACSPL+ program: CONNECT each motor to its band's motor length (mm) from the pose axes (mm, deg),
    with the safety envelope the controller enforces (XVEL, XACC, software limits, CERRV, FMASK, FDEF)."""
    from ..acspl.generator import generate_connect_program, generate_supervisor_program
    from ..motion.envelope import safety_envelope

    robot = robot_from_option(robot_file)
    fitted = robot.config.controller.compensation
    level = level or fitted or "full"
    if level != "thermal":
        level_option(level)
    if fitted is not None and level != fitted:
        err_console.print(f"warning: robot file {robot.source} was calibrated for the {fitted} level; the program "
                          f"at {level} leaves the error its fit did not see", highlight=False)
    if out is not None:
        output_file("--out", out)
    envelope = safety_envelope(robot)
    text = (generate_supervisor_program(robot, envelope) if supervisor
            else generate_connect_program(robot, level, envelope))
    if out is None:
        typer.echo(text, nl=False)
        return
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write: {exc.strerror}") from None
    err_console.print(f"wrote {out} ({len(text.splitlines())} lines, level {level})", highlight=False)
