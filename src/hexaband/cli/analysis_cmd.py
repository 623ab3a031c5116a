"""`hexaband workspace` and `modes`: workspace maps and natural modes (`modal` is in modal_cmd).

Lengths in mm and angles in degrees on the command line; plots go to --out; --json prints numbers
with their units in the key names.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from ..errors import InputError
from .common import (COMMAND, POSE_HELP, JsonOption, RobotOption, console, number, numbers, output_dir,
                     pose_from_user, pose_option, print_json, progress_bar, robot_from_option)
from .sweep_options import SchedulerOption, WorkersOption, executor_from_options

if TYPE_CHECKING:
    import numpy as np

OutOption = Annotated[Path, typer.Option("--out", help="Directory for the PNG plots.")]
PlotsOption = Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")]
CentreOption = Annotated[str | None, typer.Option(
    "--centre", help=f"Grid centre {POSE_HELP}, as an offset from home (default: home).", show_default=False)]
DriveOption = Annotated[str, typer.Option("--drive", help="servo: drums held by the servo loops (in series "
                                          "with the bands); brake: drums locked.")]


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(workspace)
    app.command(**COMMAND)(modes)


def _accelerations(specs: list[str] | None, each_axis: float | None) -> "np.ndarray | None":
    """--accel rows (m/s², deg/s²) and --accel-each G (±G m/s² along x, y, z) as SI (k, 6)."""
    import numpy as np

    rows = [numbers("--accel", s, 6) for s in specs or []]
    for row in rows:
        for k, v in enumerate(row):
            number(f"--accel {'AX AY AZ ALX ALY ALZ'.split()[k]}", v, "m/s²" if k < 3 else "deg/s²", -1e4, 1e4)
    if each_axis is not None:
        number("--accel-each", each_axis, "m/s²", 0.0, 1e4, low_open=True)
        for k in range(3):
            for sign in (1.0, -1.0):
                row = [0.0] * 6
                row[k] = sign * each_axis
                rows.append(row)
    if not rows:
        return None
    acc = np.array(rows, dtype=float)
    acc[:, 3:] = np.radians(acc[:, 3:])
    return acc


# ----- workspace ---------------------------------------------------------------------------------
def _twin_check(robot, ws, acc, count: int, workers: int | None, scheduler: str | None) -> dict:
    """--twin-check: the model's dynamic verdict at the most critical feasible poses, confirmed on the twin."""
    from ..analysis.workspace.twin import confirm_on_twin, critical_poses

    if acc is None:
        raise InputError("--twin-check needs --accel or --accel-each")
    poses = critical_poses(robot, ws, count)
    if len(poses) == 0:
        return {"runs": 0, "note": "no dynamically feasible pose to confirm"}
    with executor_from_options(workers, scheduler) as executor:
        return confirm_on_twin(robot, poses, acc, executor=executor).as_dict()


def workspace(kind: Annotated[str, typer.Option("--kind", help="position: x, y, z at a fixed orientation; "
                                                "orientation: a, b, c at a fixed position.")] = "position",
              points: Annotated[int, typer.Option("--points", help="Grid points per axis.")] = 25,
              position_range: Annotated[float, typer.Option(help="Half-width of the position grid, mm.")] = 300.0,
              angle_range: Annotated[float, typer.Option(help="Half-width of the angle grid, deg.")] = 60.0,
              centre: CentreOption = None,
              accel: Annotated[list[str] | None, typer.Option(
                  "--accel", help="Platform acceleration 'AX,AY,AZ,ALX,ALY,ALZ' (m/s², deg/s²) that the band "
                  "forces must allow from rest (repeat for several).")] = None,
              accel_each: Annotated[float | None, typer.Option(
                  "--accel-each", help="Require ±this acceleration (m/s²) along x, y and z.")] = None,
              twin_check: Annotated[int, typer.Option(
                  "--twin-check", help="Confirm the accelerations on the twin at this many feasible poses with "
                  "the smallest force margin.")] = 0,
              out: OutOption = Path("out/workspace"), plots: PlotsOption = True,
              workers: WorkersOption = None, scheduler: SchedulerOption = None,
              robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Workspace on a grid with every constraint of `check` (and dynamic force feasibility).

    Reports the volume, the violations per constraint and the conditioning, and plots slices
    through the centre.
    """
    import numpy as np

    from ..analysis.workspace import centred_axis, constant_orientation_workspace, orientation_workspace, summary

    if kind not in ("position", "orientation"):
        raise InputError(f"--kind {kind!r} is not known; allowed: position, orientation")
    number("--points", points, "", 1, 201)
    number("--position-range", position_range, "mm", 0.0, 5000.0)
    number("--angle-range", angle_range, "deg", 0.0, 180.0)
    if plots:
        output_dir("--out", out)
    robot = robot_from_option(robot_file)
    c = pose_option("--centre", centre, robot, True) if centre else robot.home_pose.copy()
    acc = _accelerations(accel, accel_each)
    with progress_bar(f"{kind} workspace", not json) as progress:
        if kind == "position":
            axes = [centred_axis(c[k], position_range / 1e3, points) for k in range(3)]
            ws = constant_orientation_workspace(robot, *axes, orientation=c[3:], accelerations=acc, progress=progress)
        else:
            axes = [centred_axis(c[3 + k], np.radians(angle_range), points) for k in range(3)]
            ws = orientation_workspace(robot, c[:3], *axes, accelerations=acc, progress=progress)
    written: list[str] = []
    if plots:
        from ..analysis.analysis_plots import plot_workspace_slice

        names = list(ws.axes)
        for k, name in enumerate(names):
            written.append(str(plot_workspace_slice(ws, name, c[k] if kind == "position" else c[3 + k],
                                                    out / f"workspace_{kind}_{name}_slice.png")))
    data = summary(ws)
    data.update({"centre": {"position_mm": (c[:3] * 1e3).tolist(), "angles_deg": np.degrees(c[3:]).tolist()},
                 "accelerations_m_s2_deg_s2": None if acc is None else
                 np.hstack([acc[:, :3], np.degrees(acc[:, 3:])]).tolist(), "plots": written})
    if kind == "position":
        data["volume_litres"] = data["volume_m3"] * 1e3
    else:
        data["volume_deg3"] = data["volume_rad3"] * np.degrees(1.0) ** 3
    if twin_check > 0:
        data["twin_check"] = _twin_check(robot, ws, acc, twin_check, workers, scheduler)
    if json:
        print_json(data)
        return
    unit = "litres" if kind == "position" else "deg³"
    value = data["volume_litres"] if kind == "position" else data["volume_deg3"]
    console.print(f"{kind} workspace: {data['reachable']} of {data['poses']} grid poses reachable "
                  f"({data['fraction']:.1%}), volume {value:.4g} {unit}")
    table = Table("constraint", "grid poses breaking it")
    for name, count in data["violations"].items():
        table.add_row(name, str(count))
    console.print(table)
    if data["condition_number_reachable_max"] is not None:
        console.print(f"condition number where reachable: median {data['condition_number_reachable_median']:.3g}, "
                      f"max {data['condition_number_reachable_max']:.3g}")
    if data.get("twin_check", {}).get("runs"):
        t = data["twin_check"]
        console.print(f"twin check: {t['runs']} runs at {len(t['poses_mm_deg'])} critical poses; the model passes and "
                      f"the twin fails {t['model_ok_twin_not']}, the reverse {t['twin_ok_model_not']}")
    for path in written:
        console.print(f"wrote {path}")


# ----- modes -------------------------------------------------------------------------------------
def modes(pose: Annotated[list[str] | None, typer.Argument(
              help="X Y Z in mm and A B C in degrees (default: the home pose).", metavar="[X Y Z A B C]",
              show_default=False)] = None,
          relative: Annotated[bool, typer.Option("--relative", help="The pose is an offset from home.")] = False,
          drive: DriveOption = "servo",
          geometric: Annotated[bool, typer.Option("--geometric/--no-geometric",
                                                  help="Include the tension (geometric) stiffness.")] = True,
          map_points: Annotated[int, typer.Option("--map-points", help="Grid points per axis of the x–z map of "
                                                  "the first frequency (0: no map).")] = 0,
          position_range: Annotated[float, typer.Option(help="Half-width of the map, mm.")] = 200.0,
          out: OutOption = Path("out/modes"), plots: PlotsOption = True,
          robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Natural frequencies and mode shapes at a pose, and the closed-loop modes of the twin's model.

    Stiffness K = Jᵀ·diag(k)·J (band in series with servo stiffness, plus the tension stiffness);
    mass M = platform plus reflected drums.
    """
    import numpy as np

    from ..analysis.stiffness import damped_modes, linear_model
    from ..analysis.stiffness import band_stiffness, linearise_bands, modes_at, servo_stiffness
    from ..robot.drive import drive_parameters

    if drive not in ("servo", "brake"):
        raise InputError(f"--drive {drive!r} is not known; allowed: servo, brake")
    number("--map-points", map_points, "", 0, 101)
    number("--position-range", position_range, "mm", 0.0, 5000.0, low_open=True)
    if plots:
        output_dir("--out", out)
    robot = robot_from_option(robot_file)
    p = pose_from_user(pose, robot, relative) if pose else robot.home_pose.copy()
    verdict = robot.check(p)
    params = drive_parameters(robot)
    result = modes_at(robot, p, drive, geometric, params)
    bands = linearise_bands(robot, p)
    loop = damped_modes(linear_model(robot, p, drive, params))
    data = {"pose": {"position_mm": (p[:3] * 1e3).tolist(), "angles_deg": np.degrees(p[3:]).tolist()},
            "reachable": verdict.ok, "drive": drive, "geometric_stiffness": geometric,
            "frequencies_hz": result.frequencies_hz.tolist(),
            "characteristic_length_mm": robot.characteristic_length * 1e3,
            "mode_shapes_normalised": _normalised_shapes(result.shapes, robot.characteristic_length),
            "band_stiffness_n_per_um": (band_stiffness(robot, bands.free_length) * 1e-6).tolist(),
            "servo_stiffness_n_per_um": (servo_stiffness(robot, params, bands.slope) * 1e-6).tolist(),
            "closed_loop_modes": [{"natural_hz": float(f), "damping_ratio": float(z)}
                                  for f, z in zip(loop.natural_hz[:8], loop.damping_ratio[:8])]}
    written: list[str] = []
    if plots:
        from ..analysis.analysis_plots import plot_frequency_map, plot_mode_shapes

        written.append(str(plot_mode_shapes(result.frequencies_hz, result.shapes, robot.characteristic_length,
                                            out / "mode_shapes.png")))
        if map_points > 0:
            from ..analysis.workspace import centred_axis, position_grid

            x = centred_axis(p[0], position_range / 1e3, map_points)
            z = centred_axis(p[2], position_range / 1e3, map_points)
            grid = position_grid(x, [p[1]], z, p[3:])[:, 0]
            with progress_bar("mode map", not json):
                first = modes_at(robot, grid, drive, geometric, params).frequencies_hz[..., 0]
                ok = robot.check(grid).ok
            written.append(str(plot_frequency_map("x", x, "z", z, first, ok, out / "first_frequency_map.png",
                                                  f"first natural frequency ({drive})")))
            data["map_first_frequency_hz_range"] = [float(np.nanmin(np.where(ok, first, np.nan))),
                                                    float(np.nanmax(np.where(ok, first, np.nan)))] if ok.any() else None
    data["plots"] = written
    if json:
        print_json(data)
        return
    console.print(f"pose {data['pose']['position_mm']} mm, {data['pose']['angles_deg']} deg; drive {drive}"
                  + ("" if verdict.ok else " [red](not reachable)[/]"))
    table = Table("mode", "frequency Hz", "largest part")
    labels = ["x", "y", "z", "a", "b", "c"]
    for j, f in enumerate(result.frequencies_hz):
        shape = np.abs(result.shapes[:, j]) * np.r_[1, 1, 1, [robot.characteristic_length] * 3]
        table.add_row(str(j + 1), f"{f:.2f}", labels[int(np.argmax(shape))])
    console.print(table)
    console.print("closed-loop model (servo, observer, drums, band damping): "
                  + ", ".join(f"{m['natural_hz']:.1f} Hz (ζ {m['damping_ratio']:.2f})"
                              for m in data["closed_loop_modes"][:6]))
    for path in written:
        console.print(f"wrote {path}")


def _normalised_shapes(shapes: "np.ndarray", length: float) -> list[list[float]]:
    """Mode shapes as [x, y, z, a·L, b·L, c·L] (rotations times the characteristic length), largest entry 1."""
    import numpy as np

    scaled = shapes * np.r_[1.0, 1.0, 1.0, length, length, length][:, None]
    scaled = scaled / scaled[np.argmax(np.abs(scaled), axis=0), np.arange(scaled.shape[1])]
    return scaled.T.tolist()
