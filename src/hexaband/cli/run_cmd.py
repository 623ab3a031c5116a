"""`hexaband run FILE`: check a motion program as a whole (dry run), then run it with a progress display."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Column, Table

from typing import TYPE_CHECKING

from .common import COMMAND, JsonOption, RobotOption, console, err_console, print_json, readable_file, robot_from_option

if TYPE_CHECKING:
    from ..motion.program import CheckedProgram, ProgramResult

FileArgument = Annotated[Path, typer.Argument(help="Motion program (TOML).", dir_okay=False)]
ControllerOption = Annotated[str, typer.Option("--controller", "-c",
                                               help="Controller URL: 'sim' (the twin) or 'acs://host[:port]'.")]
DryRunOption = Annotated[bool, typer.Option("--dry-run", help="Check every step; move nothing.")]


def register(app: typer.Typer) -> None:
    app.command("run", **COMMAND)(run)


def _planned(checked: "CheckedProgram") -> list[dict[str, Any]]:
    out = []
    for s in checked.steps:
        out.append({"index": s.index, "type": s.step.type, "label": s.label, "ok": s.ok,
                    "duration_s": s.duration,
                    "scale": min((p.scale for p in s.plans), default=1.0), "problems": s.problems})
    return out


def _summary(url: str, checked: "CheckedProgram", result: "ProgramResult | None") -> dict[str, Any]:
    base = {"program": checked.program.name, "mode": checked.program.mode, "controller": url,
            "dry_run": result is None}
    if result is None:
        return {**base, "ok": checked.ok, "steps": _planned(checked), "max_tracking_error_mm": None}
    steps = [{"index": r.index, "type": r.type, "label": r.label, "ok": r.ok, "duration_s": r.duration_s,
              "scale": r.scale, "max_tracking_error_mm": r.max_tracking_error_mm, "message": r.message}
             for r in result.steps]
    return {**base, "ok": result.ok, "steps": steps, "max_tracking_error_mm": result.max_tracking_error_mm}


def run(file: FileArgument, controller: ControllerOption = "sim", dry_run: DryRunOption = False,
        robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Run a motion program. Every step is planned and checked first (reachability, pose and band
    limits, band forces); if any fails, nothing moves and the failing steps are named (exit code 1).
    """
    from ..backends import connect
    from ..motion.program import ProgramRefusedError, check_program, load_program

    robot = robot_from_option(robot_file)
    program = load_program(readable_file("FILE", file))
    ctl = connect(controller, robot=robot)
    try:
        try:
            checked = check_program(robot, program, ctl.state().pose_command, controller=ctl)
        except ProgramRefusedError as exc:
            if json:
                print_json({"program": program.name, "mode": program.mode, "controller": controller,
                            "dry_run": dry_run, "ok": False,
                            "steps": [{"label": label, "ok": False, "problems": problems}
                                      for label, problems in exc.failures],
                            "max_tracking_error_mm": None})
            else:
                err_console.print(f"[bold red]refused:[/] {exc}", highlight=False)
            raise typer.Exit(1)
        if dry_run:
            summary = _summary(controller, checked, None)
            print_json(summary) if json else _print(summary)
            return
        # Enabling re-reads the pose command from the encoders (µm from the checked start); execute
        # joins the first plan to it with a short bridge.
        ctl.enable()
        result = _run_with_progress(ctl, checked, quiet=json)
        summary = _summary(controller, checked, result)
        print_json(summary) if json else _print(summary)
        if not result.ok:
            raise typer.Exit(1)
    finally:
        ctl.close()


def _run_with_progress(ctl: Any, checked: "CheckedProgram", quiet: bool) -> "ProgramResult":
    from ..motion.program import run_program

    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
               TimeElapsedColumn())
    with Progress(*columns, console=err_console, disable=quiet, transient=False) as progress:
        tasks = {s.index: progress.add_task(s.label, total=1.0) for s in checked.steps}

        def update(step, fraction: float) -> None:
            progress.update(tasks[step.index], completed=fraction)

        return run_program(ctl, checked, on_progress=update)


def _fmt(value: Any, digits: int = 4) -> str:
    return "—" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.{digits}f}"


def _print(s: dict[str, Any]) -> None:
    what = "dry run" if s["dry_run"] else "run"
    verdict = "[green]ok[/]" if s["ok"] else "[red]failed[/]"
    console.print(f"[bold]{s['program']}[/] ({s['mode']}-side on {s['controller']}), {what}: {verdict}")
    # The step names stay on one line; the note (refusals, files written) wraps when the terminal is narrow.
    # Columns: duration, time scale of the plan, largest tracking error (true pose against the plan).
    table = Table(Column("step", no_wrap=True), "ok", Column("time s", justify="right"), Column("scale", justify="right"),
                  Column("track mm", justify="right"), Column("note", ratio=1))
    for step in s["steps"]:
        note = step.get("message") or "\n".join(step.get("problems") or [])
        table.add_row(step["label"], "yes" if step["ok"] else "[red]no[/]", _fmt(step.get("duration_s"), 3),
                      _fmt(step.get("scale"), 3), _fmt(step.get("max_tracking_error_mm")), note)
    console.print(table, highlight=False)
    if not s["dry_run"]:
        console.print(f"max tracking error: {_fmt(s['max_tracking_error_mm'])} mm", highlight=False)
