"""`hexaband measure`: the twin as a laser-tracker session on a machine as built."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import (COMMAND, JsonOption, PlantOption, RobotOption, TemperatureOption, console, number, output_file,
                     plant_from_option, print_json, robot_from_option, temperature_from_option)
from .sweep_options import SchedulerOption, WorkersOption, executor_from_options


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(measure)


def measure(
        plant_file: PlantOption = None,
        poses: Annotated[int, typer.Option(help="Poses to measure.")] = 40,
        noise_position_um: Annotated[float, typer.Option(help="Tracker noise per position coordinate, µm.")] = 5.0,
        noise_angle_urad: Annotated[float, typer.Option(help="Tracker noise per angle, µrad.")] = 10.0,
        seed: Annotated[int, typer.Option(help="Seed of the candidate poses and of the noise.")] = 0,
        settle: Annotated[float, typer.Option(help="Rest at each pose before reading, s.")] = 1.0,
        out: Annotated[Path, typer.Option("--out", help="Measurement CSV to write (what calibrate reads).",
                                          dir_okay=False, show_default=False)] = ...,
        temperature: TemperatureOption = None, workers: WorkersOption = None, scheduler: SchedulerOption = None,
        robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Measure a calibration campaign on the twin: D-optimal poses, moved to and settled at on a plant built as
    --plant while the controller knows --robot; writes counts, the true pose with the tracker's noise and
    the temperature channel for each pose.

    The poses come from seeded random candidates the twin can rest at, chosen greedily to maximise the
    determinant of the calibration's information matrix. A real tracker's export in the same columns
    goes through `hexaband calibrate` the same way.
    """
    import numpy as np

    from ..analysis.calibration.campaign import campaign, campaign_poses
    from ..analysis.calibration.files import write_measurements

    number("--poses", poses, "", 9, 10_000)
    number("--noise-position-um", noise_position_um, "µm", 0.0, 1e4)
    number("--noise-angle-urad", noise_angle_urad, "µrad", 0.0, 1e5)
    number("--seed", seed, "", 0, 2 ** 63 - 1)
    number("--settle", settle, "s", 0.0, 60.0)
    output_file("--out", out)
    robot = robot_from_option(robot_file)
    plant = plant_from_option(plant_file) or robot
    chosen = campaign_poses(robot, poses, seed=seed)
    with executor_from_options(workers, scheduler) as executor:
        data = campaign(robot, plant, chosen, noise_position_um * 1e-6, noise_angle_urad * 1e-6, seed=seed,
                        settle=settle, temperature=temperature_from_option(temperature), executor=executor)
    notes = {"sigma_position_mm": noise_position_um * 1e-3, "sigma_angle_deg": float(np.degrees(noise_angle_urad * 1e-6))}
    header = (f"hexaband measure: {poses} poses on the twin, plant {plant.source}, controller {robot.source}, "
              f"seed {seed}")
    write_measurements(out, data.counts, data.poses, data.temperatures, notes, header)
    offsets = chosen - robot.home_pose
    summary = {"out": str(out), "poses": len(chosen), "plant": plant.source, "robot": robot.source, "seed": seed,
               "noise_position_um": noise_position_um, "noise_angle_urad": noise_angle_urad,
               "position_span_mm": float(np.abs(offsets[:, :3]).max() * 1e3),
               "angle_span_deg": float(np.degrees(np.abs(offsets[:, 3:]).max())),
               "temperature_c": float(np.mean(data.temperatures))}
    if json:
        print_json(summary)
        return
    console.print(f"{len(chosen)} poses measured (within ±{summary['position_span_mm']:.0f} mm, "
                  f"±{summary['angle_span_deg']:.1f}°; noise {noise_position_um:g} µm, {noise_angle_urad:g} µrad): {out}")
