"""`hexaband tour`: poses → band lengths → encoder counts → poses again on the model, with the errors."""

from __future__ import annotations

import time

from typing import TYPE_CHECKING

import typer
from rich.table import Table

from .common import COMMAND, JsonOption, RobotOption, console, print_json, robot_from_option

if TYPE_CHECKING:
    import numpy as np


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(tour)


def tour_poses(home: "np.ndarray") -> tuple[list[str], "np.ndarray"]:
    """A tour around home: offsets, large rotations and a 50 mm circle (m, rad)."""
    import numpy as np

    names = ["home", "x +80 mm", "y -80 mm", "z +150 mm", "a +20 deg", "b -25 deg", "c +25 deg",
             "combined"]
    offsets = [
        [0, 0, 0, 0, 0, 0], [0.08, 0, 0, 0, 0, 0], [0, -0.08, 0, 0, 0, 0], [0, 0, 0.15, 0, 0, 0],
        [0, 0, 0, np.radians(20), 0, 0], [0, 0, 0, 0, np.radians(-25), 0], [0, 0, 0, 0, 0, np.radians(25)],
        [0.04, 0.03, 0.05, np.radians(10), np.radians(-8), np.radians(12)],
    ]
    for k, phi in enumerate(np.linspace(0.0, 2 * np.pi, 8, endpoint=False)):
        names.append(f"circle {k * 45} deg")
        offsets.append([0.05 * np.cos(phi), 0.05 * np.sin(phi), 0, 0, 0, 0])
    return names, home + np.array(offsets)


def tour(robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Kinematics tour on the robot model: each pose to counts (full band model) and back by FK."""
    import numpy as np

    robot = robot_from_option(robot_file)
    names, poses = tour_poses(robot.home_pose)
    verdict = robot.check(poses)
    full, ideal = robot.transmission("full"), robot.transmission("ideal")
    started = time.perf_counter()
    counts = full.counts(poses)
    back = full.pose_from_counts(counts, guess=robot.home_pose)
    # What a controller using the paper's ideal model would do: the real robot reaches this pose.
    reached_ideal = full.forward(ideal.motor_lengths(poses), guess=poses)
    elapsed = time.perf_counter() - started
    pos_err = np.linalg.norm(back.pose[:, :3] - poses[:, :3], axis=-1)
    ang_err = np.max(np.abs(back.pose[:, 3:] - poses[:, 3:]), axis=-1)
    ideal_err = np.linalg.norm(reached_ideal.pose[:, :3] - poses[:, :3], axis=-1)
    rows = []
    for i, name in enumerate(names):
        rows.append({
            "name": name, "reachable": bool(verdict.ok[i]),
            "position_mm": (poses[i, :3] * 1e3).tolist(), "angles_deg": np.degrees(poses[i, 3:]).tolist(),
            "band_lengths_mm": (robot.inverse(poses[i]) * 1e3).tolist(), "counts": counts[i].tolist(),
            "fk_converged": bool(back.converged[i]), "fk_iterations": int(back.iterations[i]),
            "roundtrip_position_error_um": pos_err[i] * 1e6, "roundtrip_angle_error_mdeg": np.degrees(ang_err[i]) * 1e3,
            "ideal_model_position_error_mm": ideal_err[i] * 1e3,
        })
    summary = {
        "robot": robot.config.name, "poses": len(names), "all_reachable": bool(np.all(verdict.ok)),
        "max_roundtrip_position_error_um": float(pos_err.max() * 1e6),
        "max_roundtrip_angle_error_mdeg": float(np.degrees(ang_err.max()) * 1e3),
        "max_ideal_model_position_error_mm": float(ideal_err.max() * 1e3),
        "um_per_count": (full.metres_per_count * 1e6).tolist(), "compute_time_ms": elapsed * 1e3, "rows": rows,
    }
    if json:
        print_json(summary)
        return
    table = Table("pose", "ok", "band 1 mm", "band 1 counts", "FK it", "err µm", "err mdeg", "ideal err mm")
    for r in rows:
        table.add_row(r["name"], "yes" if r["reachable"] else "[red]no[/]", f"{r['band_lengths_mm'][0]:.3f}",
                      str(r["counts"][0]), str(r["fk_iterations"]), f"{r['roundtrip_position_error_um']:.2f}",
                      f"{r['roundtrip_angle_error_mdeg']:.2f}", f"{r['ideal_model_position_error_mm']:.3f}")
    console.print(f"[bold]{robot.config.name}[/]: pose → band lengths → encoder counts (full band model) → pose")
    console.print(table)
    console.print(f"round trip through the encoders: ≤ {summary['max_roundtrip_position_error_um']:.2f} µm, "
                  f"≤ {summary['max_roundtrip_angle_error_mdeg']:.2f} mdeg (encoder quantisation, "
                  f"{np.mean(summary['um_per_count']):.2f} µm/count)")
    console.print(f"the paper's ideal band model would leave the platform up to "
                  f"{summary['max_ideal_model_position_error_mm']:.3f} mm off these poses")
    if not summary["all_reachable"]:
        raise typer.Exit(1)
