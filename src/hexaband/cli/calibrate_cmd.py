"""`hexaband calibrate` (geometry and transmission from measured pairs) and `hexaband accel-range`
(the safe acceleration and jerk per axis, optimised and checked on the twin)."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..errors import InputError
from .common import (COMMAND, POSE_HELP, JsonOption, PlantOption, RobotOption, console, err_console, number,
                     output_dir, output_file, plant_from_option, pose_option, print_json, readable_file,
                     robot_from_option)
from .sweep_options import SchedulerOption, WorkersOption, executor_from_options

PlotsOption = Annotated[Path | None, typer.Option("--plots", help="Directory for PNG plots.", show_default=False)]


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(calibrate)
    app.command("accel-range", **COMMAND)(accel_range)


def band_name(name: str) -> str:
    """A parameter's field path with the band numbered from 1, as everywhere at the command line:
    ``bands[2].base_joint[x]`` → ``band 3 base_joint[x]``."""
    return re.sub(r"bands\[(\d+)\]\.", lambda m: f"band {int(m[1]) + 1} ", name)


# ----- calibrate --------------------------------------------------------------------------------
def _groups(text: str) -> tuple[str, ...]:
    from ..analysis.calibration.params import GROUPS

    groups = tuple(g.strip() for g in text.split(",") if g.strip())
    unknown = [g for g in groups if g not in GROUPS]
    if unknown or not groups:
        raise InputError(f"--groups {text!r}: give comma-separated names from {', '.join(GROUPS)}")
    return groups


def _calibration_data(result, data, groups) -> dict[str, Any]:
    import numpy as np

    idf = result.identifiability

    def pose_error(d: dict[str, float]) -> dict[str, float]:
        return {"position_rms_mm": d["position_rms_m"] * 1e3, "position_max_mm": d["position_max_m"] * 1e3,
                "orientation_max_deg": float(np.degrees(d["orientation_max_rad"])), "unsolved": d["unsolved"]}

    return {
        "poses": len(data.counts), "parameters": idf.n_parameters, "groups": list(groups),
        "sigma_position_mm": data.sigma_position * 1e3, "sigma_angle_deg": float(np.degrees(data.sigma_angle)),
        "datum": "poses measured in the base frame, of the platform frame; total band lengths, hinge axes, "
                 "swivel references, drum centres and nominal radii (count scale) kept from the robot file",
        "rank": idf.rank, "condition_number": idf.condition_number,
        "singular_value_min": float(idf.singular_values[-1]), "rank_tolerance": idf.tolerance,
        "unidentifiable": [{**combo, "combination": {band_name(n): w for n, w in combo["combination"].items()}}
                           for combo in idf.unidentifiable],
        "converged": result.converged, "evaluations": result.evaluations, "chi2_per_dof": result.chi2_per_dof,
        "residual_rms_before_um": result.residual_rms_before * 1e6,
        "residual_rms_after_um": result.residual_rms_after * 1e6,
        "residual_max_after_um": result.residual_max_after * 1e6,
        "pose_error_before": pose_error(result.pose_error_before),
        "pose_error_after": pose_error(result.pose_error_after),
        "elastic": result.elastic, "level": result.level, "solver": result.message, "warnings": result.warnings,
        "estimates": [{"name": band_name(n), "nominal_mm": a * 1e3, "estimate_mm": b * 1e3, "std_um": s * 1e6}
                      for n, a, b, s in zip(result.names, result.nominal, result.estimate, result.std)
                      if not n.endswith("youngs_modulus")],
        "stiffness": [{"name": band_name(n), "nominal_gpa": a / 1e9, "estimate_gpa": b / 1e9, "std_gpa": s / 1e9}
                      for n, a, b, s in zip(result.names, result.nominal, result.estimate, result.std)
                      if n.endswith("youngs_modulus")],
    }


def calibrate(
        measurements: Annotated[Path | None, typer.Argument(
            help="Measurement CSV: counts_1..counts_6, x_mm, y_mm, z_mm, a_deg, b_deg, c_deg (one row per pose).",
            dir_okay=False)] = None,
        synthetic: Annotated[bool, typer.Option("--synthetic", help="Perturb the robot (seeded), measure it with "
                                                "noise and recover the perturbation.")] = False,
        twin: Annotated[bool, typer.Option("--twin", help="Measure --poses sampled poses on the digital twin "
                                           "(counts and its displacement sensors after settling); with --plant "
                                           "on a twin built as that file, and report the accuracy map before "
                                           "and after.")] = False,
        runs: Annotated[int, typer.Option(help="--synthetic: Monte-Carlo of this many seeded perturbed robots "
                                          "(seeds SEED, SEED+10, ...), each measured and recovered.")] = 1,
        on_twin: Annotated[bool, typer.Option("--on-twin", help="--synthetic: measure each perturbed robot on "
                                              "its twin instead of the model.")] = False,
        out: Annotated[Path | None, typer.Option("--out", help="Write the corrected robot file (TOML) here.",
                                                 dir_okay=False)] = None,
        poses: Annotated[int, typer.Option(help="--synthetic: measured poses.")] = 40,
        seed: Annotated[int, typer.Option(help="--synthetic: seed of the perturbation, poses and noise.")] = 0,
        sigma_position: Annotated[float | None, typer.Option(
            help="Pose measurement noise per position coordinate, mm; default: the CSV's note, else 0.01.",
            show_default=False)] = None,
        sigma_angle: Annotated[float | None, typer.Option(
            help="Pose measurement noise per angle, deg; default: the CSV's note, else 0.00115.",
            show_default=False)] = None,
        level: Annotated[str, typer.Option(help="Compensation level the corrected file will run at, whose band "
                                           "model the fit uses: full, elastic or thermal (elastic at each "
                                           "pose's temperature).")] = "elastic",
        folds: Annotated[int, typer.Option(help="Cross-validation folds for the held-out accuracy (0: none).")] = 5,
        plant_file: PlantOption = None,
        groups: Annotated[str, typer.Option(help="Parameter groups, comma-separated: base_joint, platform_joint, "
                                            "zero_offset, core_radius, thickness, total_length, youngs_modulus "
                                            "(band stiffness, with the elastic model).")] =
        "base_joint,platform_joint,zero_offset,core_radius,thickness",
        bound_sigmas: Annotated[float, typer.Option(help="--synthetic: bound = this many standard deviations.")] = 4.0,
        save_measurements: Annotated[Path | None, typer.Option(
            help="--synthetic, --twin: also write the measurements as a CSV.", dir_okay=False)] = None,
        plots: PlotsOption = None, workers: WorkersOption = None, scheduler: SchedulerOption = None,
        robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Identify joint points, zero offsets, drum core radii, band thickness and band stiffness from (counts,
    pose) pairs.

    Weighted least squares on the motor-length residuals (the pose noise propagated through the band
    model, the counts' quantisation); reports rank, condition number and unidentifiable combinations
    of the scaled Jacobian, residuals and pose errors before and after. With --synthetic, exit code 1
    if any parameter misses its noise bound.
    """
    import numpy as np

    from ..analysis.calibration import Measurements, calibrate as run_calibration, recovery, synthetic_case
    from ..analysis.calibration import write_measurements, write_robot_file
    from ..robot import load_robot

    from ..analysis.calibration.files import read_campaign
    from ..analysis.calibration.fit import FIT_LEVELS, cross_validate

    if (measurements is not None) + synthetic + twin != 1:
        raise InputError("calibrate: give one of a MEASUREMENTS.csv file, --synthetic or --twin")
    if level not in FIT_LEVELS:
        raise InputError(f"--level {level!r}: allowed {', '.join(FIT_LEVELS)}")
    if plant_file is not None and not twin:
        raise InputError("--plant: only with --twin (a measurement file already comes from its machine)")
    number("--folds", folds, "", 0, 100)
    notes: dict[str, float] = {}
    if measurements is not None:
        readable_file("MEASUREMENTS", measurements)
        try:
            counts, measured, temperatures, notes = read_campaign(measurements)
        except UnicodeDecodeError as exc:
            raise InputError(f"MEASUREMENTS {measurements}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at "
                             f"offset {exc.start}); give the measurement CSV") from None
    sigma_position = notes.get("sigma_position_mm", 0.01) if sigma_position is None else sigma_position
    sigma_angle = notes.get("sigma_angle_deg", 0.00115) if sigma_angle is None else sigma_angle
    number("--poses", poses, "", 1, 100_000)
    number("--sigma-position", sigma_position, "mm", 0.0, 100.0, low_open=True)
    number("--sigma-angle", sigma_angle, "deg", 0.0, 10.0, low_open=True)
    number("--bound-sigmas", bound_sigmas, "", 0.0, 100.0, low_open=True)
    for name, path in (("--out", out), ("--save-measurements", save_measurements)):
        if path is not None:
            output_file(name, path)
    if plots is not None:
        output_dir("--plots", plots)
    robot = robot_from_option(robot_file)
    chosen = _groups(groups)
    if synthetic and (runs > 1 or on_twin):
        _monte_carlo(robot, runs, seed, poses, sigma_position, sigma_angle, chosen, bound_sigmas, on_twin, workers,
                     scheduler, json)
        return
    truth = None
    if synthetic:
        case = synthetic_case(robot, n_poses=poses, seed=seed, sigma_position=sigma_position / 1e3,
                              sigma_angle=float(np.radians(sigma_angle)), groups=chosen, elastic=level != "full")
        data, truth = case.measurements, case.truth
    elif twin:
        from ..analysis.accuracy.map import twin_can_rest
        from ..analysis.calibration.twin import twin_measurements
        from ..robot import sample_poses

        box = sample_poses(robot, 4 * poses, seed=seed, position_range=0.06, angle_range=float(np.radians(8.0)))
        chosen_poses = box[twin_can_rest(robot, box)][:poses]
        with executor_from_options(workers, scheduler) as executor:
            data = twin_measurements(robot, chosen_poses, sigma_position / 1e3, float(np.radians(sigma_angle)),
                                     executor=executor, plant=plant_from_option(plant_file))
    else:
        data = Measurements(counts, measured, sigma_position / 1e3, float(np.radians(sigma_angle)), temperatures)
    if save_measurements is not None and measurements is None:
        write_measurements(save_measurements, data.counts, data.poses)
    result = run_calibration(robot, data, chosen, level=level)
    summary = _calibration_data(result, data, chosen)
    if folds >= 2:
        validated = cross_validate(result.robot, data, chosen, level, folds)
        summary["cross_validation"] = {
            "folds": validated["folds"], "heldout_position_rms_um": validated["heldout_position_rms_m"] * 1e6,
            "predicted_position_rms_um": validated["predicted_position_rms_m"] * 1e6,
            "heldout_angle_rms_urad": validated["heldout_angle_rms_rad"] * 1e6,
            "predicted_angle_rms_urad": validated["predicted_angle_rms_rad"] * 1e6}
    if twin and plant_file is not None:
        summary["accuracy"] = _accuracy_on_plant(robot, result.robot, plant_from_option(plant_file), level)
    failed = not result.converged
    if truth is not None:
        rec = recovery(result, truth, bound_sigmas)
        rec["worst_parameter"] = band_name(rec["worst_parameter"])
        summary.update(rec)
        summary["units"] = {"parameter_error_max": "m", "noise_bound": "m"}
        failed = failed or not rec["within_bound"]
    if out is not None:
        source = "synthetic data" if synthetic else "the digital twin" if twin else str(measurements)
        header = (f"{result.robot.config.name}: calibrated by hexaband from {len(data.counts)} measured poses "
                  f"({source}) for the {level} level.\nResidual rms {result.residual_rms_after * 1e6:.3g} µm of "
                  f"motor length; datum: {summary['datum']}.")
        # The file records the level it was fitted for: the twin, demo and acspl take it as the default.
        raw = {**result.raw, "controller": {**result.raw["controller"], "compensation": level}}
        write_robot_file(out, raw, header)
        load_robot(out)   # the written file must load and validate
        summary["corrected_file"] = str(out)
    if plots is not None:
        from ..analysis.calibration.plots import plot_calibration

        summary["plots"] = [str(plot_calibration(result, plots / "calibration.png", truth, bound_sigmas))]
    if json:
        print_json(summary)
    else:
        _print_calibration(summary)
    if failed:
        raise typer.Exit(1)


def _accuracy_on_plant(nominal, calibrated, plant, level: str) -> dict[str, Any]:
    """How close the plant goes to its command at ``level`` with the nominal and the calibrated file
    (the accuracy map's grid, no hysteresis run): what a calibration is for, not parameter recovery."""
    from ..analysis.accuracy import accuracy_map, accuracy_poses

    poses = accuracy_poses(nominal)
    runs = {name: accuracy_map(robot, poses, (level,), hysteresis=False, plant=plant).levels[level].figures()
            for name, robot in (("before", nominal), ("after", calibrated))}
    keys = ("rms_position_um", "max_position_um", "rms_angle_urad", "max_angle_urad")
    return {"level": level, "poses": len(poses), **{name: {k: f[k] for k in keys} for name, f in runs.items()}}


def _monte_carlo(robot, runs: int, seed: int, poses: int, sigma_position: float, sigma_angle: float,
                 groups: tuple[str, ...], bound_sigmas: float, on_twin: bool, workers: int | None,
                 scheduler: str | None, json: bool) -> None:
    """calibrate --synthetic --runs N [--on-twin]: statistics of N seeded recoveries; exit 1 if one misses."""
    from ..analysis.calibration.montecarlo import MonteCarloSettings, monte_carlo

    settings = MonteCarloSettings(n_poses=poses, sigma_position=sigma_position / 1e3,
                                  sigma_angle=math.radians(sigma_angle), groups=groups,
                                  bound_sigmas=bound_sigmas, on_twin=on_twin)
    with executor_from_options(workers, scheduler) as executor:
        data = monte_carlo(robot, runs, seed, settings, executor).as_dict()
    if json:
        print_json(data)
    else:
        console.print(f"{data['runs']} runs ({'measured on the twin' if on_twin else 'model measurements'}): "
                      f"{data['fraction_within_bound']:.0%} recover every parameter within {bound_sigmas:g}σ; "
                      f"worst error/bound {data['error_ratio_max']:.3g} (median {data['error_ratio_median']:.3g}); "
                      f"mean χ²/dof {data['chi2_per_dof_mean']:.3g}")
    if data["fraction_within_bound"] < 1.0:
        raise typer.Exit(1)


def _print_calibration(s: dict[str, Any]) -> None:
    console.print(f"{s['poses']} poses, {s['parameters']} parameters ({', '.join(s['groups'])}); "
                  f"rank {s['rank']}, condition {s['condition_number']:.3g}; χ²/dof {s['chi2_per_dof']:.3g}")
    console.print(f"fitted for the {s['level']} level; solver: {escape(s['solver'])}")
    console.print(f"motor-length residual rms {s['residual_rms_before_um']:.4g} µm → "
                  f"{s['residual_rms_after_um']:.4g} µm (max {s['residual_max_after_um']:.4g} µm); pose error rms "
                  f"{s['pose_error_before']['position_rms_mm']:.4g} mm → {s['pose_error_after']['position_rms_mm']:.4g} mm")
    for combo in s["unidentifiable"]:
        console.print(escape("unidentifiable: " + " ".join(f"{w:+.3g}·{n}" for n, w in combo["combination"].items())))
    table = Table("parameter", "nominal mm", "estimate mm", "std µm")
    worst = sorted(s["estimates"], key=lambda e: -abs(e["estimate_mm"] - e["nominal_mm"]))[:12]
    for e in worst:
        table.add_row(escape(e["name"]), f"{e['nominal_mm']:.4f}", f"{e['estimate_mm']:.4f}", f"{e['std_um']:.3g}")
    console.print("largest corrections:")
    console.print(table)
    if s["stiffness"]:
        stiff = Table("band stiffness", "nominal E GPa", "estimate E GPa", "std GPa")
        for e in s["stiffness"]:
            stiff.add_row(escape(e["name"]), f"{e['nominal_gpa']:.2f}", f"{e['estimate_gpa']:.2f}",
                          f"{e['std_gpa']:.3g}")
        console.print(stiff)
    if "parameter_error_max" in s:
        console.print(f"synthetic recovery: largest error {s['parameter_error_max'] * 1e6:.3g} µm, its bound "
                      f"{s['noise_bound'] * 1e6:.3g} µm; worst error/bound {s['error_ratio_max']:.3g} "
                      f"({escape(s['worst_parameter'])}): {'within' if s['within_bound'] else 'OUTSIDE'} the "
                      f"{s['bound_sigmas']:g}σ bounds")
    if "accuracy" in s:
        acc = s["accuracy"]
        console.print(f"on the plant, {acc['poses']} poses at {acc['level']}: position error rms "
                      f"{acc['before']['rms_position_um']:.4g} µm → {acc['after']['rms_position_um']:.4g} µm (max "
                      f"{acc['after']['max_position_um']:.4g} µm), angle rms {acc['before']['rms_angle_urad']:.4g} → "
                      f"{acc['after']['rms_angle_urad']:.4g} µrad")
    if "cross_validation" in s:
        cv = s["cross_validation"]
        console.print(f"held out ({cv['folds']}-fold): pose error rms {cv['heldout_position_rms_um']:.3g} µm, "
                      f"{cv['heldout_angle_rms_urad']:.3g} µrad against the noisy poses; predicted accuracy "
                      f"{cv['predicted_position_rms_um']:.3g} µm, {cv['predicted_angle_rms_urad']:.3g} µrad rms")
    for note in s["warnings"]:
        err_console.print(f"warning: {escape(band_name(note))}")
    if "corrected_file" in s:
        console.print(f"corrected robot file: {s['corrected_file']}")


# ----- accel-range ------------------------------------------------------------------------------
def _axes(text: str) -> tuple[str, ...]:
    from ..analysis.accel import AXES

    axes = tuple(a.strip() for a in text.split(",") if a.strip())
    if not axes or any(a not in AXES for a in axes):
        raise InputError(f"--axes {text!r}: give comma-separated axes from {', '.join(AXES)}")
    return axes


# Fields of an axis row in the pose axis's unit (mm or deg) per s^k at the command line.
_AXIS_FIELDS = {"force_limit_positive": 2, "force_limit_negative": 2, "acceleration": 2, "jerk": 3}


def _axis_row(row) -> dict[str, Any]:
    """One axis of the result in mm or degrees, with its units."""
    from dataclasses import asdict

    from ..analysis.accel.plots import user_unit

    unit, k = user_unit(row.axis)
    d = asdict(row)
    d.update({name: d[name] * k for name in _AXIS_FIELDS})
    d.update(unit=unit, acceleration_unit=f"{unit}/s^2", jerk_unit=f"{unit}/s^3", residual_unit="m/s^2",
             force_limit_unit=f"{unit}/s^2", twin_force_unit="N")
    return d


def _settings_row(settings) -> dict[str, Any]:
    """The reference move and limits in the command line's units (keys carry them)."""
    import numpy as np

    return {"distance_mm": settings.distance * 1e3, "velocity_mm_s": settings.velocity * 1e3,
            "rotation_distance_deg": float(np.degrees(settings.rotation_distance)),
            "rotation_velocity_deg_s": float(np.degrees(settings.rotation_velocity)),
            "threshold_m_s2": settings.threshold, "force_margin_n": settings.force_margin,
            "frequency_uncertainty": settings.frequency_uncertainty, "damping": settings.damping,
            "shapers": list(settings.shapers), "jerk_span": settings.jerk_span,
            "acceleration_floor": settings.acceleration_floor}


def accel_range(
        pose: Annotated[str | None, typer.Option(
            "--pose", help=f"Pose {POSE_HELP} (default: home).", show_default=False)] = None,
        relative: Annotated[bool, typer.Option("--relative", help="--pose is an offset from home.")] = False,
        region: Annotated[int, typer.Option(help="Also sample this many reachable poses around the pose "
                                            "(seeded): the range holds over all of them.")] = 0,
        region_size: Annotated[float, typer.Option(help="Half-width of the region's positions, mm.")] = 30.0,
        region_angle: Annotated[float, typer.Option(help="Half-width of the region's angles, deg.")] = 5.0,
        axes: Annotated[str, typer.Option(help="Axes, comma-separated, from x,y,z,a,b,c.")] = "x,y,z,a,b,c",
        threshold: Annotated[float, typer.Option(help="Largest residual vibration after the move, m/s².")] = 0.1,
        distance: Annotated[float, typer.Option(help="Reference translation move, mm.")] = 30.0,
        velocity: Annotated[float, typer.Option(help="Its velocity limit, mm/s.")] = 300.0,
        rotation_distance: Annotated[float, typer.Option(help="Reference rotation move, deg.")] = 5.73,
        rotation_velocity: Annotated[float, typer.Option(help="Its velocity limit, deg/s.")] = 57.3,
        force_margin: Annotated[float, typer.Option(help="N kept from each band's force limits.")] = 1.0,
        shapers: Annotated[str, typer.Option(help="Shapers the optimiser may pick: none,zv,zvd,ei.")] =
        "none,zv,zvd,ei",
        twin: Annotated[bool, typer.Option("--twin/--model-only", help="Check (and correct) each optimum on "
                                           "the digital twin.")] = True,
        seed: Annotated[int, typer.Option(help="Seed of differential evolution and the region.")] = 0,
        maxiter: Annotated[int, typer.Option(help="Generations of differential evolution.")] = 40,
        plots: PlotsOption = None, workers: WorkersOption = None, scheduler: SchedulerOption = None,
        robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Largest acceleration per axis within the band-force limits, and the fastest (acceleration, jerk,
    shaper) whose residual vibration stays under the threshold, by differential evolution (seeded).

    With --twin (default) every optimum runs on the digital twin; where the twin shows more vibration
    than the model, or a band leaves its force limits, the search repeats with tighter limits.
    """
    import numpy as np

    from ..analysis.accel import AccelSettings, safe_acceleration_range, verified_acceleration_range
    from ..robot import sample_poses

    number("--region", region, "", 0, 10_000)
    number("--region-size", region_size, "mm", 0.0, 1000.0)
    number("--region-angle", region_angle, "deg", 0.0, 90.0)
    number("--threshold", threshold, "m/s²", 0.0, 1e3, low_open=True)
    number("--distance", distance, "mm", 0.0, 1e4, low_open=True)
    number("--velocity", velocity, "mm/s", 0.0, 1e5, low_open=True)
    number("--rotation-distance", rotation_distance, "deg", 0.0, 360.0, low_open=True)
    number("--rotation-velocity", rotation_velocity, "deg/s", 0.0, 1e5, low_open=True)
    number("--force-margin", force_margin, "N", 0.0, 1e5)
    number("--maxiter", maxiter, "", 1, 10_000)
    if plots is not None:
        output_dir("--plots", plots)
    robot = robot_from_option(robot_file)
    centre = robot.home_pose.copy() if pose is None else pose_option("--pose", pose, robot, relative)
    chosen = _axes(axes)
    settings = AccelSettings(distance=distance / 1e3, velocity=velocity / 1e3,
                             rotation_distance=float(np.radians(rotation_distance)),
                             rotation_velocity=float(np.radians(rotation_velocity)), threshold=threshold,
                             force_margin=force_margin,
                             shapers=tuple(s.strip() for s in shapers.split(",") if s.strip()))
    poses = centre[None, :]
    if region > 0:
        box = sample_poses(robot, 50 * region, seed=seed, position_range=region_size / 1e3,
                           angle_range=float(np.radians(region_angle)), reachable=False) - robot.home_pose + centre
        box = box[np.asarray(robot.check(box).ok)][:region]
        if len(box) < region:
            raise InputError(f"--region {region}: only {len(box)} reachable poses found around the pose")
        poses = np.vstack([poses, box])
    with Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(), console=err_console,
                  transient=True, disable=json) as bar:
        task = bar.add_task("accel-range", total=None)

        def progress(axis: str, generation: int) -> None:
            bar.update(task, description=f"axis {axis}: generation {generation}")

        if twin:
            with executor_from_options(workers, scheduler) as executor:
                result = verified_acceleration_range(robot, poses, chosen, settings, seed=seed, maxiter=maxiter,
                                                     progress=progress, executor=executor)
        else:
            result = safe_acceleration_range(robot, poses, chosen, settings, seed=seed, maxiter=maxiter,
                                             progress=progress)
    data = result.as_dict()
    data["axes"] = [_axis_row(r) for r in result.axes]
    data["settings"] = _settings_row(result.settings)
    data["poses_mm_deg"] = [np.concatenate([p[:3] * 1e3, np.degrees(p[3:])]).tolist() for p in result.poses]
    del data["poses"]
    data["twin_checked"] = twin
    if plots is not None:
        from ..analysis.accel.plots import plot_accel_report

        data["plots"] = [str(p) for p in plot_accel_report(robot, result, plots)]
    if json:
        print_json(data)
        return
    console.print(f"{len(result.poses)} pose(s); first modes {', '.join(f'{f:.1f}' for f in result.frequencies_hz)} Hz; "
                  f"residual limit {threshold:g} m/s²; reference move {distance:g} mm at {velocity:g} mm/s, "
                  f"{rotation_distance:g}° at {rotation_velocity:g}°/s")
    table = Table("axis", "unit", "F-limit +", "F-limit −", "accel", "jerk", "shaper", "move s", "model",
                  "twin", "ok")
    for r in data["axes"]:
        twin_figure = f"{r['twin_residual']:.2g}" if twin and np.isfinite(r["twin_residual"]) else \
            ("refused" if twin else "-")
        table.add_row(r["axis"], r["unit"], f"{r['force_limit_positive']:.4g}", f"{r['force_limit_negative']:.4g}",
                      f"{r['acceleration']:.4g}", f"{r['jerk']:.4g}",
                      r["shaper"] if r["shaper"] == "none" else f"{r['shaper']} {r['shaper_frequency_hz']:.0f}Hz",
                      f"{r['move_time_s']:.3f}", f"{r['residual']:.2g}", twin_figure,
                      "yes" if r["feasible"] else "NO")
    console.print("per axis: force-limited accelerations (unit/s², unit mm or deg), the optimum's acceleration "
                  "(unit/s²), jerk (unit/s³), shaper, move time; residual vibration (m/s²) on the model"
                  + (" and on the twin" if twin else " (twin not run: --model-only)"))
    console.print(table)
    for p in data.get("plots", []):
        console.print(f"plot: {p}")
