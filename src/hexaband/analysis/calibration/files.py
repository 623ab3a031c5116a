"""Files of a calibration: the measurement CSV in, the corrected robot file (TOML) out.

Measurement CSV
---------------
One header line, then one row per measured pose; lines starting with ``#`` are comments::

    counts_1,counts_2,counts_3,counts_4,counts_5,counts_6,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg
    118801,118801,118800,118797,118797,118800,0.0,0.0,-600.0,0.0,0.0,0.0

``counts_k`` are band k's encoder counts (integers) read when the platform stood at the pose; the pose
is the measured position of the platform frame's origin in the base frame (mm) and its orientation
R = Rz(a)·Ry(b)·Rx(c) (degrees), from an external instrument (laser tracker, CMM). Columns may come
in any order; other columns are ignored. An optional ``temperature_c`` column holds the temperature
channel's reading (°C) at each pose, and comment lines ``# sigma_position_mm = 0.005`` and
``# sigma_angle_deg = 0.00057`` the instrument's noise (``hexaband measure`` writes both), which
``hexaband calibrate`` takes unless told otherwise.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError

__all__ = ["CSV_COLUMNS", "read_measurements", "read_campaign", "write_measurements", "toml_text", "write_robot_file"]

COUNT_COLUMNS = tuple(f"counts_{k}" for k in range(1, 7))
POSE_COLUMNS = ("x_mm", "y_mm", "z_mm", "a_deg", "b_deg", "c_deg")
CSV_COLUMNS = COUNT_COLUMNS + POSE_COLUMNS
TEMPERATURE_COLUMN = "temperature_c"
NOTE_KEYS = ("sigma_position_mm", "sigma_angle_deg")


def read_measurements(path: str | Path) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Read a measurement CSV.

    Returns
    -------
    counts : ndarray of int, shape (n, 6)
    poses : ndarray, shape (n, 6)
        Measured poses in SI: m and rad.

    Raises
    ------
    InputError
        If the file cannot be read, a column is missing, or a value is not a number (naming the line).
    """
    counts, poses, _, _ = read_campaign(path)
    return counts, poses


def read_campaign(path: str | Path) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64] | None,
                                             dict[str, float]]:
    """Read a measurement CSV with what a campaign adds: counts (n, 6), poses (n, 6) in m and rad,
    the temperatures (n,) in °C or None, and the noise notes (``NOTE_KEYS`` found in its comments).

    Raises
    ------
    InputError
        As ``read_measurements``; also for a temperature or a note that is not a number.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise InputError(f"measurements {path}: cannot read the file ({exc.strerror})") from None
    notes: dict[str, float] = {}
    for line in text:
        key, _, value = line.lstrip().lstrip("#").partition("=")
        if line.lstrip().startswith("#") and key.strip() in NOTE_KEYS:
            try:
                notes[key.strip()] = float(value)
            except ValueError:
                raise InputError(f"measurements {path}: {line.strip()!r}: the value must be a number") from None
    lines = [line for line in text if line.strip() and not line.lstrip().startswith("#")]
    rows = list(csv.reader(lines))
    if not rows:
        raise InputError(f"measurements {path}: empty; give a header line {','.join(CSV_COLUMNS)} and rows")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise InputError(f"measurements {path}: columns {missing} missing; the header must name "
                         f"{','.join(CSV_COLUMNS)}")
    index = [header.index(c) for c in CSV_COLUMNS]
    values = np.empty((len(rows) - 1, 12))
    for n, row in enumerate(rows[1:]):
        try:
            values[n] = [float(row[j]) for j in index]
        except (ValueError, IndexError):
            raise InputError(f"measurements {path}: data row {n + 1} {row!r} must hold 12 numbers") from None
    if not np.all(np.isfinite(values)):
        raise InputError(f"measurements {path}: values must be finite")
    counts = values[:, :6]
    if np.any(counts != np.rint(counts)):
        raise InputError(f"measurements {path}: counts must be whole numbers")
    poses = np.concatenate([values[:, 6:9] / 1e3, np.radians(values[:, 9:])], axis=1)
    temperatures = None
    if TEMPERATURE_COLUMN in header:
        j = header.index(TEMPERATURE_COLUMN)
        try:
            temperatures = np.array([float(row[j]) for row in rows[1:]])
        except (ValueError, IndexError):
            raise InputError(f"measurements {path}: column {TEMPERATURE_COLUMN} must hold a number (°C) in every "
                             "row") from None
        if not np.all(np.isfinite(temperatures)):
            raise InputError(f"measurements {path}: {TEMPERATURE_COLUMN} values must be finite")
    return counts.astype(np.int64), poses, temperatures, notes


def write_measurements(path: str | Path, counts: NDArray[np.int64], poses: NDArray[np.float64],
                       temperatures: NDArray[np.float64] | None = None, notes: dict[str, float] | None = None,
                       header: str = "") -> None:
    """Write counts (n, 6) and SI poses (n, 6) as a measurement CSV (see the module docstring), with the
    temperatures (°C) as a column and ``notes`` (``NOTE_KEYS``) and ``header`` as comments when given."""
    counts = np.asarray(counts)
    poses = np.asarray(poses, dtype=np.float64)
    user = np.concatenate([poses[:, :3] * 1e3, np.degrees(poses[:, 3:])], axis=1)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        for line in header.splitlines():
            fh.write(f"# {line}\n")
        for key, value in (notes or {}).items():
            fh.write(f"# {key} = {float(value)!r}\n")
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS + ((TEMPERATURE_COLUMN,) if temperatures is not None else ()))
        for k, (c, p) in enumerate(zip(counts, user)):
            extra = [repr(float(temperatures[k]))] if temperatures is not None else []
            writer.writerow([int(v) for v in c] + [repr(float(v)) for v in p] + extra)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise InputError(f"cannot write {v!r} ({type(v).__name__}) to TOML")


def _table(d: dict[str, Any]) -> list[str]:
    return [f"{k} = {_value(v)}" for k, v in d.items() if v is not None and not isinstance(v, dict)]


def toml_text(raw: dict[str, Any], header: str = "") -> str:
    """A robot file's contents as TOML text; None values are left out (they mean "the default").

    Band fields equal to their ``[band_defaults]`` value are left out of the ``[[bands]]`` entries.
    """
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += _table({k: v for k, v in raw.items() if k not in ("bands", "band_defaults")})
    for key, value in raw.items():
        if isinstance(value, dict) and key != "band_defaults":
            lines += ["", f"[{key}]"] + _table(value)
    defaults = {k: v for k, v in (raw.get("band_defaults") or {}).items() if v is not None}
    if defaults:
        lines += ["", "[band_defaults]"] + _table(defaults)
    for band in raw.get("bands", []):
        own = {k: v for k, v in band.items()
               if v is not None and not (k in defaults and _value(defaults[k]) == _value(v))}
        lines += ["", "[[bands]]"] + _table(own)
    return "\n".join(lines) + "\n"


def write_robot_file(path: str | Path, raw: dict[str, Any], header: str = "") -> Path:
    """Write a robot file's contents as TOML to ``path`` and return the path."""
    path = Path(path)
    try:
        path.write_text(toml_text(raw, header), encoding="utf-8")
    except OSError as exc:
        raise InputError(f"robot file {path}: cannot write ({exc.strerror})") from None
    return path
