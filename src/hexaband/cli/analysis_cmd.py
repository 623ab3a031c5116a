"""`hexaband workspace`, `modes` and `modal`: workspace maps, natural modes and modal identification.

Lengths in mm and angles in degrees on the command line; plots go to --out; --json prints numbers
with their units in the key names.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Callable, Iterator

import numpy as np
import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..errors import InputError
from .common import NUMBERS, JsonOption, RobotOption, console, err_console, pose_from_user, print_json, robot_from_option
from .sweep_options import SchedulerOption, WorkersOption, executor_from_options

OutOption = Annotated[Path, typer.Option("--out", help="Directory for the PNG plots.", file_okay=False)]
PlotsOption = Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")]
CentreOption = Annotated[str | None, typer.Option(
    "--centre", help="Grid centre 'X,Y,Z,A,B,C' as an offset from home, mm and degrees; default: home.")]
DriveOption = Annotated[str, typer.Option("--drive", help="servo: drums held by the servo loops (in series "
                                          "with the bands); brake: drums locked.")]


def register(app: typer.Typer) -> None:
    app.command()(workspace)
    app.command(context_settings=NUMBERS)(modes)
    app.command()(modal)


@contextmanager
def _progress(label: str, enabled: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A rich progress bar on stderr, fed by callback(done, total); None when disabled."""
    if not enabled:
        yield None
        return
    with Progress(TextColumn(label), BarColumn(), TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                  console=err_console, transient=True) as bar:
        task = bar.add_task(label, total=None)
        yield lambda done, total: bar.update(task, completed=done, total=total)


def _numbers(text: str, count: int, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        raise InputError(f"{name}: {text!r} is not {count} comma-separated numbers") from None
    if len(values) != count:
        raise InputError(f"{name}: {text!r} has {len(values)} numbers; give {count}")
    return values


def _accelerations(specs: list[str] | None, each_axis: float | None) -> np.ndarray | None:
    """--accel rows (m/s², deg/s²) and --accel-each G (±G m/s² along x, y, z) as SI (k, 6)."""
    rows = [_numbers(s, 6, "--accel") for s in specs or []]
    if each_axis is not None:
        if not np.isfinite(each_axis) or each_axis <= 0:
            raise InputError(f"--accel-each {each_axis}: give an acceleration > 0 in m/s²")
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
    poses = critical_poses(ws, count)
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
    """Workspace on a grid with every constraint of `check` (and dynamic force feasibility): volume,
    violations per constraint, conditioning; slices through the centre as plots."""
    from ..analysis.workspace import centred_axis, constant_orientation_workspace, orientation_workspace, summary

    if kind not in ("position", "orientation"):
        raise InputError(f"--kind {kind!r} not known; allowed: position, orientation")
    if points < 1 or points > 201:
        raise InputError(f"--points {points}: give 1..201")
    robot = robot_from_option(robot_file)
    c = pose_from_user(_numbers(centre, 6, "--centre"), robot, True) if centre else robot.home_pose.copy()
    acc = _accelerations(accel, accel_each)
    with _progress(f"{kind} workspace", not json) as progress:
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
def modes(pose: Annotated[list[float] | None, typer.Argument(
              help="X Y Z in mm and A B C in degrees (default: the home pose).")] = None,
          relative: Annotated[bool, typer.Option("--relative", help="The pose is an offset from home.")] = False,
          drive: DriveOption = "servo",
          geometric: Annotated[bool, typer.Option("--geometric/--no-geometric",
                                                  help="Include the tension (geometric) stiffness.")] = True,
          map_points: Annotated[int, typer.Option("--map-points", help="Grid points per axis of the x–z map of "
                                                  "the first frequency (0: no map).")] = 0,
          position_range: Annotated[float, typer.Option(help="Half-width of the map, mm.")] = 200.0,
          out: OutOption = Path("out/modes"), plots: PlotsOption = True,
          robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Natural frequencies and mode shapes at a pose: K = Jᵀ·diag(k)·J (band ⊕ servo stiffness, plus
    tension stiffness), M = platform + reflected drums; and the closed-loop modes of the twin's model."""
    from ..analysis.stiffness import damped_modes, linear_model
    from ..analysis.stiffness import band_stiffness, linearise_bands, modes_at, servo_stiffness
    from ..robot.drive import drive_parameters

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
            with _progress("mode map", not json):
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


def _normalised_shapes(shapes: np.ndarray, length: float) -> list[list[float]]:
    """Mode shapes as [x, y, z, a·L, b·L, c·L] (rotations times the characteristic length), largest entry 1."""
    scaled = shapes * np.r_[1.0, 1.0, 1.0, length, length, length][:, None]
    scaled = scaled / scaled[np.argmax(np.abs(scaled), axis=0), np.arange(scaled.shape[1])]
    return scaled.T.tolist()


# ----- modal -------------------------------------------------------------------------------------
def modal(recording: Annotated[Path | None, typer.Argument(help="HDF5 recording (hexaband.sim.read_recording).",
                                                           dir_okay=False)] = None,
          twin: Annotated[bool, typer.Option("--twin", help="Run the twin excitation experiment instead.")] = False,
          input_channel: Annotated[str | None, typer.Option("--input", help="Excitation channel of the recording, "
                                                            "e.g. RPOS(0); without it only output spectra.")] = None,
          outputs: Annotated[str, typer.Option("--outputs", help="Response channels, comma-separated.")]
          = "accel(x),accel(y),accel(z)",
          f_min: Annotated[float, typer.Option(help="Lowest frequency analysed, Hz.")] = 4.0,
          f_max: Annotated[float, typer.Option(help="Highest frequency analysed, Hz.")] = 200.0,
          order: Annotated[int, typer.Option(help="LSCF polynomial order.")] = 24,
          nperseg: Annotated[int, typer.Option(help="Welch segment, samples (resolution = rate / nperseg).")] = 1024,
          passes: Annotated[int, typer.Option(help="Twin experiment: excitation passes.")] = 40,
          seed: Annotated[int, typer.Option(help="Twin experiment: random seed.")] = 0,
          out: OutOption = Path("out/modal"), plots: PlotsOption = True,
          robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Natural frequencies and damping from a recording (PSD, H1 FRF, half-power peaks, LSCF), or with
    --twin from the twin's excitation experiment, compared with the closed-loop model."""
    if twin == (recording is not None):
        raise InputError("modal: give a RECORDING or --twin (one of them)")
    if twin:
        _modal_twin(passes, seed, order, out, plots, robot_file, json)
    else:
        _modal_recording(recording, input_channel, outputs, (f_min, f_max), order, nperseg, out, plots, json)


def _modal_twin(passes: int, seed: int, order: int, out: Path, plots: bool, robot_file, json: bool) -> None:
    from ..analysis.stiffness import OUTPUTS, run_twin_modal

    robot = robot_from_option(robot_file)
    with _progress("twin excitation passes", not json) as progress:
        r = run_twin_modal(robot, passes=passes, seed=seed, order=order, progress=progress)
    written: list[str] = []
    if plots:
        from ..analysis.analysis_plots import plot_frf

        written.append(str(plot_frf(r.frf, list(OUTPUTS), out / "twin_frf.png", [r.identified, r.peak],
                                    r.predicted.natural_hz, tuple(r.settings["f_range_hz"]))))
    data = {"predicted_hz": r.predicted.natural_hz.tolist(), "predicted_damping_ratio": r.predicted.damping_ratio.tolist(),
            "identified_hz": r.identified.natural_hz.tolist(), "identified_damping_ratio": r.identified.damping_ratio.tolist(),
            "peak_hz": r.peak.natural_hz.tolist(), "peak_damping_ratio": r.peak.damping_ratio.tolist(),
            "first_mode_error_percent": 100 * r.first_mode_error(), "band_force_range_n": list(r.force_range_n),
            "settings": r.settings, "plots": written}
    if json:
        print_json(data)
        return
    console.print("twin modal experiment (servo running, one motor's reference perturbed, slow z drift)")
    console.print(f"predicted (closed-loop model): {_modes_text(r.predicted.natural_hz, r.predicted.damping_ratio)}")
    console.print(f"identified (LSCF):            {_modes_text(r.identified.natural_hz, r.identified.damping_ratio)}")
    console.print(f"identified (peak, half power): {_modes_text(r.peak.natural_hz, r.peak.damping_ratio)}")
    console.print(f"first mode: {data['first_mode_error_percent']:+.2f} % (identified vs predicted); band forces "
                  f"{r.force_range_n[0]:.2f}..{r.force_range_n[1]:.2f} N")
    for path in written:
        console.print(f"wrote {path}")


def _modes_text(fn: np.ndarray, zeta: np.ndarray) -> str:
    return ", ".join(f"{f:.2f} Hz (ζ {z:.3f})" for f, z in zip(fn, zeta)) or "none"


UNIT_TO_SI = {"mm": 1e-3, "m": 1.0, "deg": np.pi / 180.0, "rad": 1.0, "N": 1.0, "m/s^2": 1.0}


def _modal_recording(path: Path, input_channel: str | None, outputs: str, f_range: tuple[float, float], order: int,
                     nperseg: int, out: Path, plots: bool, json: bool) -> None:
    from ..analysis.modal import analyse_recording
    from ..sim.recording import read_recording

    if not path.exists():
        raise InputError(f"recording {path}: no such file")
    try:
        data, units, period = read_recording(path)
    except (OSError, KeyError) as exc:
        raise InputError(f"recording {path}: cannot read it as a hexaband HDF5 recording ({exc})") from None
    names = [c.strip() for c in outputs.split(",") if c.strip()]
    scale = UNIT_TO_SI.get(units.get(input_channel, ""), 1.0) if input_channel else 1.0
    result = analyse_recording(data, period, names, input_channel, f_range, nperseg=nperseg, order=order,
                               input_scale=scale)
    written: list[str] = []
    if plots:
        from ..analysis.analysis_plots import plot_frf, plot_psd

        written.append(str(plot_psd(result.psd_freq_hz, result.psd, names, out / "psd.png", result.peak)))
        if result.frf is not None:
            written.append(str(plot_frf(result.frf, names, out / "frf.png",
                                        [e for e in (result.lscf, result.peak) if e is not None], None, f_range)))
    n = min(len(data[c]) for c in names)
    payload = {"recording": str(path), "samples": n, "duration_s": n * period, "rate_hz": result.rate_hz,
               "outputs": names, "input": input_channel, "f_range_hz": list(f_range),
               "peak_hz": result.peak.natural_hz.tolist(), "peak_damping_ratio": result.peak.damping_ratio.tolist(),
               "lscf_hz": None if result.lscf is None else result.lscf.natural_hz.tolist(),
               "lscf_damping_ratio": None if result.lscf is None else result.lscf.damping_ratio.tolist(),
               "plots": written}
    if json:
        print_json(payload)
        return
    console.print(f"{path}: {n} samples at {result.rate_hz:g} Hz ({n * period:.3g} s), outputs {', '.join(names)}"
                  + (f", input {input_channel}" if input_channel else " (no input: output spectra only)"))
    console.print(f"peaks (half power): {_modes_text(result.peak.natural_hz, result.peak.damping_ratio)}")
    if result.lscf is not None:
        console.print(f"LSCF:               {_modes_text(result.lscf.natural_hz, result.lscf.damping_ratio)}")
    for p in written:
        console.print(f"wrote {p}")
