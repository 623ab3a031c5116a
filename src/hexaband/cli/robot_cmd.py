"""`hexaband robot show|validate|perturb`: inspect and validate robot files, draw as-built ones."""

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

app = typer.Typer(help="Show, validate or perturb a robot file.", no_args_is_help=True)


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


@app.command(**COMMAND)
def perturb(
        robot_file: Annotated[Path | None, typer.Argument(help="Nominal robot file (TOML); default: the packaged "
                                                          "robot.", show_default=False)] = None,
        tolerances: Annotated[Path | None, typer.Option("--tolerances", help="Tolerance file (TOML); default: the "
                                                        "packaged ordinary machining tolerances.",
                                                        show_default=False)] = None,
        seed: Annotated[int, typer.Option(help="Seed of the draw: one seed, one machine.")] = 0,
        out: Annotated[Path, typer.Option("--out", help="Write the as-built robot file (TOML) here.",
                                          dir_okay=False, show_default=False)] = ...,
        json: JsonOption = False) -> None:
    """Draw an as-built robot from a nominal one: each toleranced field (joints, core radius, thickness, zero
    offset, modulus, mass, centre of mass) moved by its distribution, seeded.

    The written file is the machine a build to the nominal file could give; use it as the twin's plant
    (--plant) while the controller knows only the nominal file.
    """
    import numpy as np

    from ..analysis.calibration.files import write_robot_file
    from ..analysis.calibration.params import pinned_dict
    from ..robot import load_robot
    from ..robot.tolerances import default_tolerances_path, load_tolerances, perturb_raw
    from .common import number, output_file, readable_file

    number("--seed", seed, "", 0, 2 ** 63 - 1)
    output_file("--out", out)
    if tolerances is not None:
        readable_file("--tolerances", tolerances)
    nominal = robot_from_option(robot_file)
    table = load_tolerances(tolerances)
    raw = perturb_raw(pinned_dict(nominal), table, seed)
    source = tolerances or default_tolerances_path()
    header = (f"{nominal.config.name}: as built, drawn by hexaband robot perturb (seed {seed}) from\n"
              f"{nominal.source} with the tolerances of {source.name}.")
    write_robot_file(out, raw, header)
    built = load_robot(out)   # the written file must load and validate
    moved = {
        "joint_max_mm": float(max(np.abs(built.base_joints - nominal.base_joints).max(),
                                  np.abs(built.platform_joints - nominal.platform_joints).max()) * 1e3),
        "core_radius_max_um": float(np.abs(built.core_radius - nominal.core_radius).max() * 1e6),
        "thickness_max_percent": float(np.abs(built.thickness / nominal.thickness - 1).max() * 100),
        "zero_offset_max_mm": float(np.abs(built.zero_offset - nominal.zero_offset).max() * 1e3),
        "youngs_modulus_max_percent": float(np.abs(built.youngs_modulus / nominal.youngs_modulus - 1).max() * 100),
    }
    data = {"out": str(out), "nominal": nominal.source, "tolerances": str(source), "seed": seed,
            "fields": sorted(table), **moved}
    if json:
        print_json(data)
        return
    console.print(f"as-built robot: {out} (seed {seed}, tolerances {source.name}); largest deviations: joints "
                  f"{moved['joint_max_mm']:.3f} mm, core radius {moved['core_radius_max_um']:.1f} µm, thickness "
                  f"{moved['thickness_max_percent']:.2f} %, zero offset {moved['zero_offset_max_mm']:.3f} mm, "
                  f"modulus {moved['youngs_modulus_max_percent']:.2f} %")
