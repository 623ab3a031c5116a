"""`hexaband robot show|validate`: inspect and validate robot files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from typing import TYPE_CHECKING

import typer
from rich.table import Table

from .common import (COMMAND, JsonOption, RobotOption, console, pose_to_user, print_json, readable_file,
                     robot_from_option)

if TYPE_CHECKING:
    from ..robot import Robot

app = typer.Typer(help="Show or validate a robot file.", no_args_is_help=True)


def summary(robot: "Robot") -> dict:
    """The robot as a JSON-ready dict in mm, degrees, kg and N."""
    import numpy as np

    home = robot.check(robot.home_pose)
    tx = robot.transmission("full")
    bands = []
    for i in range(6):
        bands.append({
            "band": i + 1,
            "axis": int(robot.axes[i]),
            "base_joint_mm": (robot.base_joints[i] * 1e3).tolist(),
            "platform_joint_mm": (robot.platform_joints[i] * 1e3).tolist(),
            "hinge_axis": robot.hinge_axes[i].tolist(),
            "core_radius_mm": robot.core_radius[i] * 1e3,
            "nominal_radius_mm": robot.nominal_radius[i] * 1e3,
            "thickness_mm": robot.thickness[i] * 1e3,
            "width_mm": robot.width[i] * 1e3,
            "total_length_mm": robot.total_length[i] * 1e3,
            "free_length_mm": (robot.free_length_limits[i] * 1e3).tolist(),
            "force_n": robot.force_limits[i].tolist(),
            "belt_ratio": robot.belt_ratio[i],
            "counts_per_rev": int(robot.counts_per_rev[i]),
            "direction": int(robot.direction[i]),
            "um_per_count": tx.metres_per_count[i] * 1e6,
            "stiffness_at_home_n_per_um": robot.youngs_modulus[i] * robot.width[i] * robot.thickness[i]
            / home.values["free_length"][i] * 1e-6,
            "home_tension_n": home.values["band_force"][i],
        })
    return {
        "name": robot.config.name,
        "source": robot.source,
        "home_pose": pose_to_user(robot.home_pose),
        "home_reachable": home.ok,
        "mass_kg": robot.mass,
        "limits": {
            "hinge_range_deg": np.degrees(robot.hinge_range).tolist(),
            "ball_cone_half_angle_deg": float(np.degrees(robot.ball_cone_half_angle)),
            "band_clearance_mm": robot.band_clearance * 1e3,
            "condition_max": robot.condition_max,
            "characteristic_length_mm": robot.characteristic_length * 1e3,
        },
        "home_condition_number": home.values["condition_number"],
        "bands": bands,
    }


@app.command(**COMMAND)
def show(robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Show a robot: joints, drums, transmission, limits and the home state."""
    robot = robot_from_option(robot_file)
    data = summary(robot)
    if json:
        print_json(data)
        return
    console.print(f"[bold]{data['name']}[/]  ({data['source']})")
    home = data["home_pose"]
    console.print(f"home pose: {home['position_mm']} mm, {home['angles_deg']} deg   mass {robot.mass:g} kg   "
                  f"condition number at home {data['home_condition_number']:.2f}")
    joints = Table("band", "axis", "base joint mm (base frame)", "platform joint mm (platform frame)")
    drums = Table("band", "r0 mm", "r_nom mm", "t mm", "µm/count", "k N/µm", "tension at home N")
    for b in data["bands"]:
        joints.add_row(str(b["band"]), str(b["axis"]), ", ".join(f"{v:.1f}" for v in b["base_joint_mm"]),
                       ", ".join(f"{v:.1f}" for v in b["platform_joint_mm"]))
        drums.add_row(str(b["band"]), f"{b['core_radius_mm']:.3f}", f"{b['nominal_radius_mm']:.3f}",
                      f"{b['thickness_mm']:.3f}", f"{b['um_per_count']:.3f}",
                      f"{b['stiffness_at_home_n_per_um']:.3f}", f"{b['home_tension_n']:.2f}")
    console.print(joints)
    console.print(drums)
    lim = data["limits"]
    lo, hi = lim["hinge_range_deg"]
    console.print(f"limits: hinge [{lo:.1f}, {hi:.1f}] deg, ball cone {lim['ball_cone_half_angle_deg']:.1f} deg, "
                  f"clearance {lim['band_clearance_mm']:.1f} mm, condition ≤ {lim['condition_max']:g}")


@app.command(**COMMAND)
def validate(robot_file: Annotated[Path, typer.Argument(help="Robot file (TOML) to check.", show_default=False)],
             json: JsonOption = False) -> None:
    """Validate a robot file: schema, geometry and a reachable home pose. Exit code 2 if invalid."""
    readable_file("ROBOT_FILE", robot_file)         # named as the argument it is, not as --robot
    robot = robot_from_option(robot_file)
    if json:
        print_json({"valid": True, "source": robot.source, "name": robot.config.name})
    else:
        console.print(f"[green]valid[/]: {robot.source} ({robot.config.name})")
