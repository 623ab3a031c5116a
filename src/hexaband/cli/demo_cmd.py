"""`hexaband demo`: a recorded session on the digital twin (moves, large rotations, a circle) with a summary."""

from __future__ import annotations

import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from .common import (COMMAND, JsonOption, PlantOption, RobotOption, TemperatureOption, console, err_console,
                     output_dir, plant_from_option, print_json, robot_from_option, temperature_from_option)
from .warm_cmd import kernel_cache_cold

if TYPE_CHECKING:
    from .demo_session import SessionResult

OutOption = Annotated[Path, typer.Option("--out", help="Directory for recording.h5 and the plots.",
                                         file_okay=False)]
PlotsOption = Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots of the recording.")]
CompensationOption = Annotated[str | None, typer.Option(
    "--compensation", help="The twin's built-in CONNECT level: ideal, winding, full, elastic or thermal; default: "
    "the level the robot file was calibrated for, else full.", show_default=False)]


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(demo)


def session_summary(result: "SessionResult", robot_name: str, motor_axes, force_limits,
                    plots: list[Path]) -> dict[str, Any]:
    """The demo's summary as a JSON-ready dict (units in the key names)."""
    from ..analysis import summarise_recording

    stats = summarise_recording(result.data, motor_axes)
    return {
        "robot": robot_name,
        "realtime_factor": result.simulated_s / result.wall_s,
        "simulated_s": result.simulated_s,
        "wall_s": result.wall_s,
        "max_tracking_error_mm": stats.position_error_max_mm,
        "max_tracking_error_deg": stats.angle_error_max_deg,
        "max_following_error_um": stats.following_error_max_um,
        "band_force_min_n": stats.band_force_min_n,
        "band_force_max_n": stats.band_force_max_n,
        "band_force_limits_n": [float(force_limits[:, 0].min()), float(force_limits[:, 1].max())],
        "faults": result.faults,
        "steps": result.steps,
        "skipped": result.skipped,
        "samples": stats.samples,
        "circle_samples": result.circle_samples,
        "recording": str(result.recording),
        "plots": [str(p) for p in plots],
    }


def demo(out: OutOption = Path("out/demo"), robot_file: RobotOption = None, plots: PlotsOption = True,
         json: JsonOption = False, compensation: CompensationOption = None, plant_file: PlantOption = None,
         temperature: TemperatureOption = None) -> None:
    """A recorded session on the digital twin, summarised. Exit code 1 if a fault latched.

    Enable, home, ±40 mm in x and y, z +60 mm, ±20° about each axis, a 35 mm circle with
    move_along, back home; every 1 ms cycle recorded into OUT/recording.h5, plotted into OUT/*.png.
    """
    from ..backends import connect
    from .demo_session import run_session

    output_dir("--out", out)
    if kernel_cache_cold():      # asked before the model is imported: importing it starts the compiling
        err_console.print("first run: compiling the twin's numba kernels (a minute or so; cached for the next "
                          "runs, which start at once and run faster than real time; `hexaband warm` does it "
                          "ahead)", highlight=False)
    robot = robot_from_option(robot_file)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ctl = connect("sim", robot=robot, compensation=compensation, plant=plant_from_option(plant_file),
                      temperature=temperature_from_option(temperature))
    for warning in caught:
        err_console.print(f"warning: {warning.message}", highlight=False)
    try:
        result = run_session(ctl, out / "recording.h5")
    finally:
        ctl.close()
    written: list[Path] = []
    plot_s = 0.0
    if plots:
        from ..io import plot_recording

        started = time.perf_counter()
        written = plot_recording(result.data, out, robot.axes, robot.force_limits)
        plot_s = time.perf_counter() - started
    summary = session_summary(result, robot.config.name, robot.axes, robot.force_limits, written)
    summary["plot_s"] = plot_s
    if json:
        print_json(summary)
    else:
        _print(summary)
    if summary["faults"]:
        raise typer.Exit(1)


def _print(s: dict[str, Any]) -> None:
    console.print(f"[bold]{s['robot']}[/] on the digital twin: {len(s['steps'])} steps, {s['samples']} samples")
    table = Table("quantity", "value", show_header=False)
    table.add_row("max tracking error (true − command)",
                  f"{s['max_tracking_error_mm']:.4f} mm, {s['max_tracking_error_deg']:.4f} deg")
    table.add_row("max following error |PE|", f"{s['max_following_error_um']:.2f} µm")
    lo, hi = s["band_force_limits_n"]
    table.add_row("band force range", f"{s['band_force_min_n']:.2f} … {s['band_force_max_n']:.2f} N "
                  f"(allowed {lo:g} … {hi:g} N)")
    table.add_row("faults", "[red]" + "; ".join(s["faults"]) + "[/]" if s["faults"] else "[green]none[/]")
    table.add_row("simulated time", f"{s['simulated_s']:.3f} s")
    table.add_row("wall time", f"{s['wall_s']:.3f} s")
    table.add_row("real-time factor", f"{s['realtime_factor']:.2f}× (simulated / wall)")
    table.add_row("recording", s["recording"])
    table.add_row("plots", "\n".join(s["plots"]) or "(none: --no-plots)")
    console.print(table, highlight=False)
    for skipped in s["skipped"]:
        console.print(f"[yellow]skipped[/] {skipped}", highlight=False)
