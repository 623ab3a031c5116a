"""`hexaband ik`, `fk` and `check`: the kinematics and reachability for people (mm, degrees)."""

from __future__ import annotations

from typing import Annotated

import numpy as np
import typer
from rich.table import Table

from ..errors import InputError
from ..robot import LEVELS
from .common import (NUMBERS, JsonOption, LevelOption, RobotOption, console, fmt, pose_from_user, pose_to_user,
                     print_json, robot_from_option)

PoseArgument = Annotated[list[float], typer.Argument(help="X Y Z in mm and A B C in degrees, R = Rz(A)·Ry(B)·Rx(C).")]
RelativeOption = Annotated[bool, typer.Option("--relative", help="The pose is an offset from the home pose.")]


def _level(level: str) -> str:
    if level not in LEVELS:
        raise InputError(f"--level {level!r} not known; allowed: {', '.join(LEVELS)}")
    return level


def register(app: typer.Typer) -> None:
    app.command(context_settings=NUMBERS)(ik)
    app.command(context_settings=NUMBERS)(fk)
    app.command(context_settings=NUMBERS)(check)


def ik(pose: PoseArgument, relative: RelativeOption = False, level: LevelOption = "full",
       robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Inverse kinematics: band lengths, motor lengths and encoder counts of a pose."""
    robot = robot_from_option(robot_file)
    p = pose_from_user(pose, robot, relative)
    tx = robot.transmission(_level(level))
    state = tx.bands(p)
    verdict = robot.check(p)
    data = {
        **pose_to_user(p),
        "level": level,
        "point_to_point_lengths_mm": robot.inverse(p) * 1e3,
        "motor_lengths_mm": state.motor_length * 1e3,
        "counts": state.counts.tolist(),
        "free_lengths_mm": state.free_length * 1e3,
        "hinge_angles_deg": np.degrees(state.hinge_angle),
        "wrap_angles_deg": np.degrees(state.wrap_angle),
        "drum_turns": state.drum_angle / (2 * np.pi),
        "reachable": verdict.ok,
        "violations": verdict.reasons(),
    }
    if json:
        print_json(data)
        return
    table = Table("band", "axis", "p-to-p mm", f"motor mm ({level})", "counts", "free mm", "hinge deg", "wrap deg")
    for i in range(6):
        table.add_row(str(i + 1), str(robot.axes[i]), f"{data['point_to_point_lengths_mm'][i]:.4f}",
                      f"{data['motor_lengths_mm'][i]:.4f}", str(data["counts"][i]),
                      f"{data['free_lengths_mm'][i]:.3f}", f"{data['hinge_angles_deg'][i]:.3f}",
                      f"{data['wrap_angles_deg'][i]:.3f}")
    console.print(f"pose {fmt(p[:3] * 1e3, 3)} mm, {fmt(np.degrees(p[3:]), 3)} deg")
    console.print(table)
    _print_verdict(data["reachable"], data["violations"])


def fk(values: Annotated[list[float], typer.Argument(help="Six values, one per band: mm, or counts with --input counts.")],
       input: Annotated[str, typer.Option("--input", help="What the values are: lengths (point-to-point, mm), "
                                          "motor (motor lengths, mm) or counts.")] = "lengths",
       level: LevelOption = "full",
       guess: Annotated[str | None, typer.Option("--guess", help="Starting pose 'X,Y,Z,A,B,C' in mm and degrees; "
                                                 "default: home.")] = None,
       robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Forward kinematics: the pose from six band lengths, motor lengths or encoder counts."""
    robot = robot_from_option(robot_file)
    if len(values) != 6:
        raise InputError(f"values: {len(values)} numbers given; give six, one per band")
    start = None
    if guess is not None:
        try:
            start = pose_from_user([float(v) for v in guess.split(",")], robot, relative=False)
        except ValueError:
            raise InputError(f"--guess {guess!r}: give six comma-separated numbers X,Y,Z,A,B,C (mm, deg)") from None
    if input == "lengths":
        result = robot.forward(np.array(values) / 1e3, start)
    elif input == "motor":
        result = robot.transmission(_level(level)).forward(np.array(values) / 1e3, start)
    elif input == "counts":
        if any(v != int(v) for v in values):
            raise InputError(f"values {values}: counts must be whole numbers")
        result = robot.transmission(_level(level)).pose_from_counts(np.array(values), start)
    else:
        raise InputError(f"--input {input!r} not known; allowed: lengths, motor, counts")
    data = {**pose_to_user(result.pose), "input": input, "level": level if input != "lengths" else "point-to-point",
            "converged": result.converged, "iterations": result.iterations, "residual_mm": result.residual * 1e3}
    if json:
        print_json(data)
        return
    if not result.converged:
        console.print(f"[red]not converged[/] after {result.iterations} iterations "
                      f"(max |Δl| {result.residual * 1e3:.3g} mm): no pose has these lengths near the guess")
        raise typer.Exit(1)
    console.print(f"pose {fmt(result.pose[:3] * 1e3, 6)} mm, {fmt(np.degrees(result.pose[3:]), 6)} deg "
                  f"({result.iterations} iterations, max |Δl| {result.residual * 1e3:.2e} mm)")


def check(pose: PoseArgument, relative: RelativeOption = False, robot_file: RobotOption = None,
          json: JsonOption = False) -> None:
    """Reachability of a pose: every constraint it breaks, by name. Exit code 1 if unreachable."""
    robot = robot_from_option(robot_file)
    p = pose_from_user(pose, robot, relative)
    verdict = robot.check(p)
    v = verdict.values
    data = {**pose_to_user(p), "reachable": verdict.ok, "violated": verdict.violated(),
            "violations": verdict.reasons(), "band_forces_n": v["band_force"],
            "free_lengths_mm": v["free_length"] * 1e3, "hinge_angles_deg": np.degrees(v["hinge_angle"]),
            "cone_angles_deg": np.degrees(v["cone_angle"]), "clearance_mm": v["clearance"] * 1e3,
            "condition_number": v["condition_number"]}
    if json:
        print_json(data)
    else:
        console.print(f"pose {fmt(p[:3] * 1e3, 3)} mm, {fmt(np.degrees(p[3:]), 3)} deg")
        console.print(f"static band forces {fmt(v['band_force'], 2)} N, condition number "
                      f"{v['condition_number']:.2f}, clearance {v['clearance'] * 1e3:.1f} mm")
        _print_verdict(verdict.ok, verdict.reasons())
    if not verdict.ok:
        raise typer.Exit(1)


def _print_verdict(ok: bool, reasons: list[str]) -> None:
    if ok:
        console.print("[green]reachable[/]")
    else:
        console.print("[red]not reachable[/]")
        for reason in reasons:
            console.print(f"  {reason}", highlight=False)
