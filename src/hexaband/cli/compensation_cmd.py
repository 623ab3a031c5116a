"""`hexaband compensation`: how far the simpler transmission models are from the full (or elastic) band model."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.table import Table

from ..errors import InputError
from .common import COMMAND, JsonOption, RobotOption, console, number, print_json, robot_from_option


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(compensation)


def compensation(samples: Annotated[int, typer.Option(help="Random reachable poses to compare at.")] = 2000,
                 seed: Annotated[int, typer.Option(help="Seed of the pose sampler.")] = 0,
                 position_range: Annotated[float, typer.Option(help="Half-width of the sampled box, mm.")] = 200.0,
                 angle_range: Annotated[float, typer.Option(help="Half-width of the sampled angles, deg.")] = 45.0,
                 reference: Annotated[str, typer.Option(
                     help="The model taken for the real robot: full (inextensible bands) or elastic (bands "
                     "stretched by each pose's static tensions; then the full level is compared too).")] = "full",
                 robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Compare the simpler transmission models with the full (or elastic) model across the workspace.

    Band error: motor length difference. Pose error: where the real robot (the reference model) goes
    when its motors follow the simpler model's lengths.
    """
    import numpy as np

    from ..analysis import compare_levels
    from ..robot import sample_poses

    if reference not in ("full", "elastic"):
        raise InputError(f"--reference {reference!r} is not known; allowed: full, elastic")
    number("--samples", samples, "", 1, 1_000_000)
    number("--position-range", position_range, "mm", 0.0, 5000.0, low_open=True)
    number("--angle-range", angle_range, "deg", 0.0, 180.0, low_open=True)
    robot = robot_from_option(robot_file)
    poses = sample_poses(robot, samples, seed=seed, position_range=position_range / 1e3,
                         angle_range=float(np.radians(angle_range)))
    levels = ("ideal", "winding") + (("full",) if reference == "elastic" else ())
    rows = compare_levels(robot, poses, levels, reference)
    data = {"samples": samples, "seed": seed, "reference": reference, "levels": [{
        "level": c.level, "band_error_max_mm": c.band_error_max * 1e3, "band_error_rms_mm": c.band_error_rms * 1e3,
        "position_error_max_mm": c.position_error_max * 1e3, "position_error_rms_mm": c.position_error_rms * 1e3,
        "orientation_error_max_deg": float(np.degrees(c.orientation_error_max)), "unsolved": c.unsolved}
        for c in rows]}
    if json:
        print_json(data)
        return
    table = Table(f"level vs {reference}", "band max mm", "band rms mm", "position max mm", "position rms mm",
                  "orientation max deg")
    for row in data["levels"]:
        table.add_row(row["level"], f"{row['band_error_max_mm']:.4f}", f"{row['band_error_rms_mm']:.4f}",
                      f"{row['position_error_max_mm']:.4f}", f"{row['position_error_rms_mm']:.4f}",
                      f"{row['orientation_error_max_deg']:.4f}")
    console.print(f"{samples} reachable poses within ±{position_range:g} mm, ±{angle_range:g} deg of home "
                  f"(seed {seed})")
    console.print(table)
