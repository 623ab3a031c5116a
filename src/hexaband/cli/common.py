"""Shared CLI pieces: the --robot option, poses in mm and degrees, checked numbers and paths, output.

Nothing heavy is imported here (no numba, scipy or the robot model at module level): every
command imports what it needs when it runs, so `hexaband --help` starts fast.
"""

from __future__ import annotations

import json
import math
import os
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Callable, Iterator

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from ..errors import InputError
from .errors import HexabandCommand

if TYPE_CHECKING:
    import numpy as np

    from ..robot import Robot

# Off a terminal (a pipe, a file) no width is known and rich would assume 80 columns, cutting table
# cells to "…"; there the lines are as long as their text (COLUMNS, when set, still rules).
PIPE_WIDTH = 1000


def _console(stderr: bool) -> Console:
    stream = sys.stderr if stderr else sys.stdout
    on_terminal = hasattr(stream, "isatty") and stream.isatty()
    return Console(stderr=stderr, width=None if on_terminal or "COLUMNS" in os.environ else PIPE_WIDTH)


console = _console(False)
err_console = _console(True)

# Every command is registered with these settings: negative numbers as arguments, misspelt options named.
COMMAND: dict[str, Any] = {"cls": HexabandCommand}

RobotOption = Annotated[
    Path | None, typer.Option("--robot", "-r", help="Robot file (TOML); default: the packaged robot.",
                              show_default=False)]
JsonOption = Annotated[bool, typer.Option("--json", help="Print JSON (units in the key names).")]
PlantOption = Annotated[
    Path | None, typer.Option("--plant", help="Robot file (TOML) of the machine as built: the twin's plant, while "
                              "the controller knows only --robot; default: the robot itself.", show_default=False)]
TemperatureOption = Annotated[
    str | None, typer.Option("--temperature", help="The plant's temperature: °C, or a CSV schedule "
                             "(time_s,temperature_c); default: the robot file's reference temperature.",
                             show_default=False)]
LevelOption = Annotated[str, typer.Option("--level", help="Transmission model: ideal, winding, full or elastic.")]
LEVELS = ("ideal", "winding", "full", "elastic")
POSE_HELP = "'X,Y,Z,A,B,C': X Y Z in mm and A B C in degrees"


def robot_from_option(path: Path | None) -> "Robot":
    """Load the robot named by --robot (or the packaged default), after checking the path is a readable file."""
    from ..robot import load_robot

    if path is not None:
        readable_file("--robot", path)
    return load_robot(path)


def level_option(level: str) -> str:
    """--level checked against the transmission models."""
    if level not in LEVELS:
        raise InputError(f"--level {level!r} is not a transmission model; allowed: {', '.join(LEVELS)}")
    return level


def readable_file(name: str, path: Path) -> Path:
    """``path`` if it is an existing regular file we may read; else InputError naming ``name``."""
    if not path.exists():
        raise InputError(f"{name} {path}: no such file")
    if path.is_dir():
        raise InputError(f"{name} {path}: is a directory; give a file")
    if not os.access(path, os.R_OK):
        raise InputError(f"{name} {path}: not readable (permission denied)")
    return path


def output_dir(name: str, path: Path) -> Path:
    """Create the output directory ``path`` (and parents) or raise InputError saying why it cannot be."""
    if path.exists() and not path.is_dir():
        raise InputError(f"{name} {path}: is a file; give a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{name} {path}: cannot create the directory ({exc.strerror})") from None
    if not os.access(path, os.W_OK):
        raise InputError(f"{name} {path}: the directory is not writable")
    return path


def output_file(name: str, path: Path) -> Path:
    """Check that the file ``path`` can be written, creating its missing parent directories (as
    ``output_dir`` creates a directory); InputError naming ``name`` if it cannot be."""
    if path.is_dir():
        raise InputError(f"{name} {path}: is a directory; give a file name")
    if not path.parent.is_dir():
        output_dir(f"{name} {path}: its directory", path.parent)
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"{name} {path}: not writable (permission denied)")
    return path


def number(name: str, value: float, unit: str = "", low: float | None = None, high: float | None = None,
           low_open: bool = False) -> float:
    """``value`` if finite and within [low, high] (``low_open``: > low); else InputError in the user's unit."""
    shown = f"{value:g}{' ' + unit if unit else ''}"
    if not math.isfinite(value):
        raise InputError(f"{name} {shown}: give a finite number" + _range_text(unit, low, high, low_open))
    if (low is not None and (value <= low if low_open else value < low)) or (high is not None and value > high):
        raise InputError(f"{name} {shown}:" + _range_text(unit, low, high, low_open).removeprefix(";"))
    return value


def _range_text(unit: str, low: float | None, high: float | None, low_open: bool) -> str:
    u = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return (f"; allowed > {low:g}{u} and ≤ {high:g}{u}" if low_open else f"; allowed {low:g} … {high:g}{u}")
    if low is not None:
        return f"; allowed {'>' if low_open else '≥'} {low:g}{u}"
    if high is not None:
        return f"; allowed ≤ {high:g}{u}"
    return ""


def numbers(name: str, text: str, count: int) -> list[float]:
    """``count`` comma-separated numbers from an option value (spaces allowed), finite."""
    parts = [p for p in text.replace(" ", ",").split(",") if p]
    values = []
    for part in parts:
        try:
            values.append(float(part))
        except ValueError:
            raise InputError(f"{name} {text!r}: {part!r} is not a number; give {count} comma-separated "
                             "numbers") from None
    if len(values) != count:
        raise InputError(f"{name} {text!r}: {len(values)} numbers; give {count}, comma-separated")
    return values


def tokens_to_numbers(name: str, tokens: list[str]) -> list[float]:
    """Numbers typed as separate arguments; InputError naming the first token that is not a number."""
    values = []
    for k, token in enumerate(tokens):
        try:
            values.append(float(token))
        except ValueError:
            raise InputError(f"{name}: argument {k + 1}, {token!r}, is not a number") from None
    return values


def pose_values(name: str, values: list[float]) -> list[float]:
    """Six pose numbers checked: finite, X Y Z within ±100 m (mm), A B C within ±3600 degrees."""
    if len(values) != 6:
        raise InputError(f"{name}: {len(values)} numbers given {values}; give six: X Y Z in mm and A B C in degrees")
    for k, v in enumerate(values):
        label = f"{name} {'XYZABC'[k]}"
        if k < 3:
            number(label, v, "mm", -1e5, 1e5)
        else:
            number(label, v, "deg", -3600.0, 3600.0)
    return values


def pose_option(name: str, text: str, robot: "Robot", relative: bool) -> "np.ndarray":
    """A pose-valued option ('X,Y,Z,A,B,C', mm and degrees) as an SI pose; offset from home if ``relative``."""
    return pose_from_user(numbers(name, text, 6), robot, relative, name)


def pose_from_user(values: list[float] | list[str], robot: "Robot", relative: bool,
                   name: str = "pose") -> "np.ndarray":
    """[x, y, z] mm and [a, b, c] deg from the command line (numbers or their text) to an SI pose (m, rad)."""
    from ..units import pose_from_user as si_pose

    values = tokens_to_numbers(name, [str(v) for v in values])
    pose_values(name, values)
    pose = si_pose(values)
    return robot.home_pose + pose if relative else pose


def millimetre_hint(robot: "Robot", pose: "np.ndarray", relative: bool, command: str) -> str | None:
    """"Did you mean millimetres?" for an unreachable pose whose X Y Z look typed in metres, else None.

    The hint is given when every |X|, |Y|, |Z| as typed is at most 5 (mm), one is not 0, and the same
    numbers read as metres (times 1000 in mm) give a reachable pose.
    """
    import numpy as np

    from ..units import user_from_pose

    base = robot.home_pose if relative else np.zeros(6)
    typed = user_from_pose(pose - base)
    xyz = typed[:3]
    if not (np.any(xyz != 0) and np.all(np.abs(xyz) <= 5.0)):
        return None
    scaled = pose.copy()
    scaled[:3] = base[:3] + (pose[:3] - base[:3]) * 1e3
    if not bool(robot.check(scaled).ok):
        return None
    numbers_mm = " ".join(f"{v:g}" for v in np.r_[xyz * 1e3, typed[3:]])
    return (f"did you mean millimetres? X Y Z are in mm at the command line, and {', '.join(f'{v:g}' for v in xyz)} "
            f"look like metres: `hexaband {command} {numbers_mm}{' --relative' if relative else ''}` is reachable")


def pose_to_user(pose: "np.ndarray") -> dict[str, list[float]]:
    """An SI pose as {"position_mm": [...], "angles_deg": [...]}."""
    from ..units import user_from_pose

    user = user_from_pose(pose)
    return {"position_mm": user[:3].tolist(), "angles_deg": user[3:].tolist()}


def print_json(data: Any) -> None:
    """JSON to stdout, NaN and inf written as null."""
    import numpy as np

    def clean(obj: Any) -> Any:
        if isinstance(obj, float):
            return obj if math.isfinite(obj) else None
        if isinstance(obj, dict):
            return {k: clean(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [clean(v) for v in obj]
        if isinstance(obj, np.generic):
            return clean(obj.item())
        if isinstance(obj, np.ndarray):
            return clean(obj.tolist())
        if isinstance(obj, Path):
            return str(obj)
        return obj

    typer.echo(json.dumps(clean(data), indent=2))


def fmt(values: Any, digits: int = 4) -> str:
    """Numbers joined for a table cell."""
    import numpy as np

    return "  ".join(f"{v:.{digits}f}" for v in np.atleast_1d(values))


@contextmanager
def progress_bar(label: str, enabled: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A rich progress bar on stderr, fed by callback(done, total); None when disabled."""
    if not enabled:
        yield None
        return
    with Progress(TextColumn(label), BarColumn(), TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                  console=err_console, transient=True) as bar:
        task = bar.add_task(label, total=None)
        yield lambda done, total: bar.update(task, completed=done, total=total)


def plant_from_option(path: Path | None) -> "Robot | None":
    """The robot of --plant (None when not given), after checking the path is a readable file."""
    return None if path is None else robot_from_option(path)


def temperature_from_option(text: str | None) -> "float | Path | None":
    """--temperature as a number (°C) or the path of a readable CSV schedule; None when not given."""
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        return readable_file("--temperature", Path(text))
    return number("--temperature", value, "°C", -100.0, 200.0)
