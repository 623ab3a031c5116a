"""`hexaband acspl`: write the CONNECT inverse-kinematics ACSPL+ program for a robot file;
`hexaband acspl run FILE.prg`: run an ACSPL+ program on the digital twin.

``acspl [OPTIONS]`` with no subcommand generates the program as it always has; ``acspl run`` loads
a program file into a buffer of a fresh twin, runs it until it ends (STOP, the last line, an error)
or a simulated-time limit, optionally recording channels into an HDF5 file, and reports compile and
run-time errors at the file's line and column.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import InputError
from .common import (COMMAND, JsonOption, RobotOption, console, err_console, level_option, number, output_file,
                     print_json, readable_file, robot_from_option)
from .errors import HexabandGroup

OutOption = Annotated[Path | None, typer.Option("--out", "-o", help="File to write (its directory is created); "
                                                "default: standard output.", dir_okay=False)]
SupervisorOption = Annotated[bool, typer.Option("--supervisor", help="Write the safety supervisor (its own buffer, "
                                                "AUTOEXEC) instead of the CONNECT program.")]
DEFAULT_CHANNELS = ("time,X_APOS,Y_APOS,Z_APOS,A_APOS,B_APOS,C_APOS,RPOS(0),RPOS(1),RPOS(2),RPOS(4),RPOS(5),"
                    "RPOS(6),FPOS(0),FPOS(1),FPOS(2),FPOS(4),FPOS(5),FPOS(6)")

app = typer.Typer(cls=HexabandGroup, invoke_without_command=True, no_args_is_help=False, add_completion=False,
                  rich_markup_mode=None, help="ACSPL+: the CONNECT program for a robot file (no subcommand), or "
                  "`run FILE.prg` on the digital twin.")


def register(parent: typer.Typer) -> None:
    parent.add_typer(app, name="acspl")


@app.callback()
def acspl(ctx: typer.Context, robot_file: RobotOption = None,
          level: Annotated[str | None, typer.Option(
              "--level", help="Transmission model: ideal, winding, full, elastic or thermal (elastic at the "
              "temperature in HXTEMP); default: the level the robot file was calibrated for, else full.",
              show_default=False)] = None,
          out: OutOption = None, supervisor: SupervisorOption = False) -> None:
    """ACSPL+ program: CONNECT each motor to its band's motor length (mm) from the pose axes (mm, deg),
    with the safety envelope the controller enforces (XVEL, XACC, software limits, CERRV, FMASK, FDEF).

    `hexaband acspl run FILE.prg` runs a program file on the twin instead.
    """
    if ctx.invoked_subcommand is not None:
        return
    from ..acspl.generator import generate_connect_program, generate_supervisor_program
    from ..motion.envelope import safety_envelope

    robot = robot_from_option(robot_file)
    fitted = robot.config.controller.compensation
    level = level or fitted or "full"
    if level != "thermal":
        level_option(level)
    if fitted is not None and level != fitted:
        err_console.print(f"warning: robot file {robot.source} was calibrated for the {fitted} level; the program "
                          f"at {level} leaves the error its fit did not see", highlight=False)
    if out is not None:
        output_file("--out", out)
    envelope = safety_envelope(robot)
    text = (generate_supervisor_program(robot, envelope) if supervisor
            else generate_connect_program(robot, level, envelope))
    if out is None:
        typer.echo(text, nl=False)
        return
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write: {exc.strerror}") from None
    err_console.print(f"wrote {out} ({len(text.splitlines())} lines, level {level})", highlight=False)


_EXPORTED = re.compile(r"^#(/|\s*\d+\s*$)", re.M)     # a controller's exported file: #/ header, #N buffers


def _where(file: Path, error, exported: bool = False) -> str:
    """``FILE, line L, column C: message (?code)`` for an ACSPL+ error (with the buffer for an
    exported program file, whose line numbers count within each buffer)."""
    at = f", line {error.line}" + (f", column {error.column}" if error.column else "") if error.line else ""
    buffer = f", buffer {error.buffer}" if exported and error.buffer is not None else ""
    return f"{file}{buffer}{at}: {error.detail} (?{error.code})"


def _globals(ctl) -> dict[str, Any]:
    """The program's global variables at the end: INT as int, REAL as float, arrays as lists."""
    import numpy as np

    values = {}
    for name in ctl.programs.globals:
        value = ctl.programs.globals[name]
        values[name] = value.tolist() if isinstance(value, np.ndarray) else value
    return values


@app.command("run", **COMMAND)
def run(file: Annotated[Path, typer.Argument(help="ACSPL+ program file (.prg, text).", show_default=False)],
        buffer: Annotated[int, typer.Option("--buffer", help="Program buffer, 0..9.")] = 0,
        record: Annotated[Path | None, typer.Option(
            "--record", help="HDF5 file to record --channels into, every cycle (its directory is created).",
            show_default=False)] = None,
        channels: Annotated[str, typer.Option(
            "--channels", help="Channels --record records, comma-separated.")] = DEFAULT_CHANNELS,
        timeout: Annotated[float, typer.Option("--timeout", help="Simulated seconds after which a program still "
                                               "running is stopped (exit code 1).")] = 60.0,
        enable: Annotated[bool, typer.Option("--enable", help="Enable the motors before the program starts "
                                             "(else the program's ENABLE does).")] = False,
        robot_file: RobotOption = None, json: JsonOption = False) -> None:
    """Run an ACSPL+ program on the digital twin until it ends; errors name the file's line and column.

    A controller's exported program file (#/ header lines, #N before each buffer's text) loads every
    buffer it holds, and --buffer runs. Exit code 2 for a program that does not compile, 1 for a
    run-time error, a program still running at --timeout or a latched fault.
    """
    from ..acspl.errors import CompileError
    from ..backends import connect

    readable_file("FILE", file)
    number("--buffer", buffer, "", 0, 9)
    number("--timeout", timeout, "s", 0.0, 86_400.0, low_open=True)
    if record is not None:
        output_file("--record", record)
    try:
        text = file.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"FILE {file}: not UTF-8 text; give an ACSPL+ program file") from None
    names = [c.strip() for c in channels.split(",") if c.strip()]
    with connect("sim", robot=robot_from_option(robot_file)) as ctl:
        exported = bool(_EXPORTED.search(text))
        try:
            if exported:
                loaded = ctl.load_program_file(text, autoexec=False)
                if buffer not in loaded:
                    raise InputError(f"--buffer {buffer}: {file} holds buffers {', '.join(map(str, loaded))}")
            else:
                ctl.load_program(buffer, text)
        except CompileError as exc:
            raise InputError(f"does not compile: {_where(file, exc, exported)}") from None
        recording = None if record is None else ctl.record(names, path=str(record))
        if enable:
            ctl.enable()
        start = ctl.time
        ctl.start(buffer)
        ctl.wait_program(buffer, timeout)
        still_running = ctl.programs.running(buffer)
        if still_running:
            ctl.stop(buffer)
        if recording is not None:
            recording.stop()
        error = ctl.programs.error(buffer)
        status = ctl.program_status(buffer)
        faults = [str(f) for f in ctl.faults]
        data = {"file": str(file), "buffer": buffer, "simulated_s": ctl.time - start, "line": status["line"],
                "ended": not still_running and error is None,
                "error": None if error is None else _where(file, error, exported),
                "error_code": None if error is None else error.code, "timed_out": still_running,
                "faults": faults, "globals": _globals(ctl),
                "recording": None if record is None else str(record),
                "samples": None if recording is None else len(recording.data.get(names[0], []))}
    if json:
        print_json(data)
    else:
        _print_run(data, timeout)
    if not data["ended"] or faults:
        raise typer.Exit(1)


def _print_run(d: dict[str, Any], timeout: float) -> None:
    if d["error"]:
        err_console.print(f"error: run time: {d['error']}", highlight=False)
    elif d["timed_out"]:
        err_console.print(f"error: {d['file']}: still running after {timeout:g} s simulated (line {d['line']}); "
                          "stopped (raise --timeout for a longer program)", highlight=False)
    else:
        console.print(f"{d['file']}: ended after {d['simulated_s']:.3f} s simulated (buffer {d['buffer']}, last line "
                      f"{d['line']})", highlight=False)
    for name, value in d["globals"].items():
        console.print(f"  {name} = {value}", highlight=False)
    if d["faults"]:
        console.print("faults: " + "; ".join(d["faults"]), highlight=False)
    if d["recording"]:
        console.print(f"wrote {d['recording']} ({d['samples']} samples)", highlight=False)
