"""`hexaband accuracy`: the accuracy map — the twin's true pose against the command, per compensation level."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from .common import (COMMAND, JsonOption, PlantOption, RobotOption, TemperatureOption, console, plant_from_option,
                     print_json, robot_from_option, temperature_from_option)
from .sweep_options import SchedulerOption, WorkersOption, executor_from_options


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(accuracy)


def accuracy(
        position_range: Annotated[float, typer.Option(help="Half-width of the position grid around home, mm.")] = 60.0,
        angle_range: Annotated[float, typer.Option(help="Rotation of the grid's turned poses, deg.")] = 8.0,
        points: Annotated[int, typer.Option(help="Grid points per position axis (≥ 2).")] = 3,
        levels: Annotated[str | None, typer.Option(help="Compensation levels, comma-separated (default: every "
                                                   "level the twin accepts).")] = None,
        settle: Annotated[float, typer.Option(help="Rest after each move before the pose is read, s.")] = 1.0,
        hysteresis: Annotated[bool, typer.Option("--hysteresis/--no-hysteresis", help="Also approach every pose "
                                                 "from beyond it (what drum friction leaves).")] = True,
        plots: Annotated[Path | None, typer.Option("--plots", help="Directory for PNG plots (one per level).",
                                                   file_okay=False)] = None,
        workers: WorkersOption = None, scheduler: SchedulerOption = None, plant_file: PlantOption = None,
        temperature: TemperatureOption = None, robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Move the twin through a grid of the workspace, let it settle, and compare its true pose (displacement
    sensors) with the command for each compensation level: max and rms position and angle error.

    With --plant the twin's machine is built as that file while its controller knows only --robot: the
    error an as-built robot really has with that robot file (before or after calibrating it)."""
    import numpy as np

    from ..analysis.accuracy import accuracy_map, accuracy_poses

    robot = robot_from_option(robot_file)
    plant = plant_from_option(plant_file)
    poses = accuracy_poses(robot, position_range / 1e3, float(np.radians(angle_range)), points)
    chosen = None if levels is None else tuple(v.strip() for v in levels.split(",") if v.strip())
    with executor_from_options(workers, scheduler) as executor:
        result = accuracy_map(robot, poses, chosen, settle, hysteresis, executor, plant=plant,
                              temperature=temperature_from_option(temperature))
    data = result.as_dict()
    data["plant"] = plant.source if plant is not None else robot.source
    data["robot"] = robot.source
    if plots is not None:
        from ..analysis.accuracy.plots import plot_accuracy_map

        data["plots"] = [str(p) for p in plot_accuracy_map(result, plots)]
    if json:
        print_json(data)
        return
    console.print(f"{len(result.poses)} reachable poses within ±{position_range:g} mm (turned ±{angle_range:g}°); "
                  f"true pose read {settle:g} s after each move")
    table = Table("level", "position max mm", "position rms mm", "angle max deg", "angle rms deg", "faults",
                  "skipped")
    rows = dict(data["levels"])
    if "hysteresis" in data:
        rows[f"hysteresis ({data['hysteresis']['level']})"] = data["hysteresis"]
    for name, row in rows.items():
        table.add_row(name, f"{row['max_position_mm']:.5f}", f"{row['rms_position_mm']:.5f}",
                      f"{row['max_angle_deg']:.5f}", f"{row['rms_angle_deg']:.5f}", str(len(row["faults"])),
                      str(len(row["skipped"])))
    console.print(table)
    for p in data.get("plots", []):
        console.print(f"plot: {p}")
