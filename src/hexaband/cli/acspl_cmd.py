"""`hexaband acspl`: write the CONNECT inverse-kinematics ACSPL+ program for a robot file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..acspl.generator import generate_connect_program
from ..errors import InputError
from ..robot import LEVELS
from .common import LevelOption, RobotOption, err_console, robot_from_option

OutOption = Annotated[Path | None, typer.Option("--out", "-o", help="File to write; default: standard output.",
                                                dir_okay=False)]


def register(app: typer.Typer) -> None:
    app.command()(acspl)


def acspl(robot_file: RobotOption = None, level: LevelOption = "full", out: OutOption = None) -> None:
    """ACSPL+ program: CONNECT each motor to its band's motor length (mm) from the pose axes (mm, deg)."""
    if level not in LEVELS:
        raise InputError(f"--level {level!r} not known; allowed: {', '.join(LEVELS)}")
    text = generate_connect_program(robot_from_option(robot_file), level)
    if out is None:
        typer.echo(text, nl=False)
        return
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: directory {out.parent} does not exist")
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write: {exc.strerror}") from None
    err_console.print(f"wrote {out} ({len(text.splitlines())} lines, level {level})", highlight=False)
