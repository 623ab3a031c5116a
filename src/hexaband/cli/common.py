"""Shared CLI pieces: the --robot option, pose arguments in mm and degrees, JSON and table output."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console

from ..errors import InputError
from ..robot import Robot, load_robot
from ..units import pose_from_user as _pose_from_user_units, user_from_pose

console = Console()
err_console = Console(stderr=True)

RobotOption = Annotated[
    Path | None, typer.Option("--robot", "-r", help="Robot file (TOML); default: the packaged robot.",
                              exists=False, dir_okay=False)]
JsonOption = Annotated[bool, typer.Option("--json", help="Print JSON (units in the key names).")]
LevelOption = Annotated[str, typer.Option("--level", help="Transmission model: ideal, winding or full.")]
# Commands with numeric arguments accept negative numbers without "--".
NUMBERS = {"ignore_unknown_options": True}


def robot_from_option(path: Path | None) -> Robot:
    """Load the robot named by --robot (or the packaged default)."""
    return load_robot(path)


def pose_from_user(values: list[float], robot: Robot, relative: bool) -> np.ndarray:
    """[x, y, z] mm and [a, b, c] deg from the command line to an SI pose (m, rad)."""
    if len(values) != 6:
        raise InputError(f"pose: {len(values)} numbers given {values}; give six: X Y Z in mm and A B C in degrees")
    pose = _pose_from_user_units(values)
    return robot.home_pose + pose if relative else pose


def pose_to_user(pose: np.ndarray) -> dict[str, list[float]]:
    """An SI pose as {"position_mm": [...], "angles_deg": [...]}."""
    user = user_from_pose(pose)
    return {"position_mm": user[:3].tolist(), "angles_deg": user[3:].tolist()}


def print_json(data: Any) -> None:
    """JSON to stdout, NaN and inf written as null."""
    def clean(obj: Any) -> Any:
        if isinstance(obj, float):
            return obj if np.isfinite(obj) else None
        if isinstance(obj, dict):
            return {k: clean(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [clean(v) for v in obj]
        if isinstance(obj, np.generic):
            return clean(obj.item())
        if isinstance(obj, np.ndarray):
            return clean(obj.tolist())
        return obj

    typer.echo(json.dumps(clean(data), indent=2))


def fmt(values: np.ndarray, digits: int = 4) -> str:
    """Numbers joined for a table cell."""
    return "  ".join(f"{v:.{digits}f}" for v in np.atleast_1d(values))
