"""`hexaband ik`, `fk` and `check`: the kinematics and reachability for people (mm, degrees).

``ik`` of a pose the model cannot solve (no finite band lengths) is an error; ``fk`` reports a
reachability verdict of the pose it finds and exits with code 1 when it does not converge or the
pose is unreachable.
"""

from __future__ import annotations

from typing import Annotated

import typer

from ..errors import InputError, UnreachablePoseError
from .common import (COMMAND, JsonOption, LevelOption, RobotOption, console, fmt, level_option, millimetre_hint,
                     number, numbers, pose_from_user, pose_to_user, print_json, robot_from_option, tokens_to_numbers)

PoseArgument = Annotated[list[str], typer.Argument(
    help="X Y Z in mm and A B C in degrees, R = Rz(A)·Ry(B)·Rx(C).", metavar="X Y Z A B C", show_default=False)]
RelativeOption = Annotated[bool, typer.Option("--relative", help="The pose is an offset from the home pose.")]
FK_INPUTS = ("lengths", "motor", "counts")


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(ik)
    app.command(**COMMAND)(fk)
    app.command(**COMMAND)(check)


def ik(pose: PoseArgument, relative: RelativeOption = False, level: LevelOption = "full",
       robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Inverse kinematics: band lengths, motor lengths and encoder counts of a pose.

    Prints the reachability verdict too; exit code 1 if the pose is unreachable, 2 if the band
    model has no solution for it (no finite band lengths).
    """
    import numpy as np

    robot = robot_from_option(robot_file)
    p = pose_from_user(pose, robot, relative)
    tx = robot.transmission(level_option(level))
    state = tx.bands(p)
    if not np.all(np.isfinite(state.motor_length)):
        bad = [str(i + 1) for i in np.flatnonzero(~np.isfinite(state.motor_length))]
        hint = millimetre_hint(robot, p, relative, "ik")
        raise UnreachablePoseError(
            f"pose {fmt(p[:3] * 1e3, 3)} mm, {fmt(np.degrees(p[3:]), 3)} deg: the {level} band model has no "
            f"solution for band(s) {', '.join(bad)} (the pose is far outside the workspace)"
            + (f"; {hint}" if hint else ""), [])
    verdict = robot.check(p)
    hint = None if verdict.ok else millimetre_hint(robot, p, relative, "ik")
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
        "hint": hint,
    }
    if json:
        print_json(data)
    else:
        from rich.table import Table

        table = Table("band", "axis", "p-to-p mm", f"motor mm ({level})", "counts", "free mm", "hinge deg",
                      "wrap deg")
        for i in range(6):
            table.add_row(str(i + 1), str(robot.axes[i]), f"{data['point_to_point_lengths_mm'][i]:.4f}",
                          f"{data['motor_lengths_mm'][i]:.4f}", str(data["counts"][i]),
                          f"{data['free_lengths_mm'][i]:.3f}", f"{data['hinge_angles_deg'][i]:.3f}",
                          f"{data['wrap_angles_deg'][i]:.3f}")
        console.print(f"pose {fmt(p[:3] * 1e3, 3)} mm, {fmt(np.degrees(p[3:]), 3)} deg")
        console.print(table)
        _print_verdict(bool(verdict.ok), verdict.reasons(), hint)
    if not verdict.ok:
        raise typer.Exit(1)


def _fk_values(tokens: list[str], input: str) -> list[float]:
    values = tokens_to_numbers("values", tokens)
    if len(values) != 6:
        raise InputError(f"values: {len(values)} numbers given; give six, one per band")
    if input not in FK_INPUTS:
        raise InputError(f"--input {input!r} is not known; allowed: {', '.join(FK_INPUTS)}")
    for k, v in enumerate(values):
        if input == "counts":
            number(f"band {k + 1} counts", v, "", -2.0 ** 53, 2.0 ** 53)
            if v != int(v):
                raise InputError(f"band {k + 1} counts {v:g}: encoder counts are whole numbers")
        else:
            number(f"band {k + 1} length", v, "mm", 0.0, 1e6, low_open=True)
    return values


def fk(values: Annotated[list[str], typer.Argument(
           help="Six values, one per band: lengths in mm, or encoder counts with --input counts.",
           metavar="V1 … V6", show_default=False)],
       input: Annotated[str, typer.Option("--input", help="What the values are: lengths (point-to-point, mm), "
                                          "motor (motor lengths, mm) or counts.")] = "lengths",
       level: LevelOption = "full",
       guess: Annotated[str | None, typer.Option("--guess", help="Starting pose 'X,Y,Z,A,B,C' in mm and degrees "
                                                 "(default: home).", show_default=False)] = None,
       robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Forward kinematics: the pose from six band lengths, motor lengths or encoder counts.

    The pose found is checked like `check` does. Exit code 1 if the solver does not converge
    (no pose has these values near the guess) or the pose is unreachable.
    """
    import numpy as np

    robot = robot_from_option(robot_file)
    values = _fk_values(values, input)
    start = None if guess is None else pose_from_user(numbers("--guess", guess, 6), robot, False, "--guess")
    if input == "lengths":
        result = robot.forward(np.array(values) / 1e3, start)
    elif input == "motor":
        result = robot.transmission(level_option(level)).forward(np.array(values) / 1e3, start)
    else:
        result = robot.transmission(level_option(level)).pose_from_counts(np.array(values), start)
    converged = bool(result.converged)
    verdict = robot.check(result.pose) if converged else None
    reachable = bool(verdict.ok) if verdict is not None else False
    data = {**pose_to_user(result.pose), "input": input, "level": level if input != "lengths" else "point-to-point",
            "converged": converged, "iterations": result.iterations, "residual_mm": result.residual * 1e3,
            "reachable": reachable, "violations": verdict.reasons() if verdict is not None else []}
    if json:
        print_json(data)
    elif not converged:
        console.print(f"not converged after {result.iterations} iterations (max |Δl| "
                      f"{result.residual * 1e3:.3g} mm): no pose has these {input} near the guess", highlight=False)
    else:
        console.print(f"pose {fmt(result.pose[:3] * 1e3, 6)} mm, {fmt(np.degrees(result.pose[3:]), 6)} deg "
                      f"({result.iterations} iterations, max |Δl| {result.residual * 1e3:.2e} mm)", highlight=False)
        _print_verdict(reachable, data["violations"])
    if not (converged and reachable):
        raise typer.Exit(1)


def check(pose: PoseArgument, relative: RelativeOption = False, robot_file: RobotOption = None,
          json: JsonOption = False) -> None:
    """Reachability of a pose: every constraint it breaks, by name. Exit code 1 if unreachable."""
    import numpy as np

    robot = robot_from_option(robot_file)
    p = pose_from_user(pose, robot, relative)
    verdict = robot.check(p)
    hint = None if verdict.ok else millimetre_hint(robot, p, relative, "check")
    v = verdict.values
    data = {**pose_to_user(p), "reachable": verdict.ok, "violated": verdict.violated(),
            "violations": verdict.reasons(), "hint": hint, "band_forces_n": v["band_force"],
            "free_lengths_mm": v["free_length"] * 1e3, "hinge_angles_deg": np.degrees(v["hinge_angle"]),
            "cone_angles_deg": np.degrees(v["cone_angle"]), "clearance_mm": v["clearance"] * 1e3,
            "condition_number": v["condition_number"]}
    if json:
        print_json(data)
    else:
        console.print(f"pose {fmt(p[:3] * 1e3, 3)} mm, {fmt(np.degrees(p[3:]), 3)} deg")
        console.print(f"static band forces {fmt(v['band_force'], 2)} N, condition number "
                      f"{v['condition_number']:.2f}, clearance {v['clearance'] * 1e3:.1f} mm")
        _print_verdict(bool(verdict.ok), verdict.reasons(), hint)
    if not verdict.ok:
        raise typer.Exit(1)


def _print_verdict(ok: bool, reasons: list[str], hint: str | None = None) -> None:
    if ok:
        console.print("[green]reachable[/]")
    else:
        console.print("[red]not reachable[/]")
        for reason in reasons:
            console.print(f"  • {reason}", highlight=False)
        if hint:
            console.print(f"[yellow]hint:[/] {hint}", highlight=False)
