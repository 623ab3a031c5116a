"""DAQ time series as CSV: a header row, a time column (s) and one named column per channel."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError

__all__ = ["read_daq_csv"]

TIME_NAMES = ("time", "time_s", "t", "t_s", "time [s]", "time (s)")


def read_daq_csv(path: str | Path) -> tuple[dict[str, NDArray[np.float64]], float]:
    """Channels and sample period of a DAQ CSV export: ({name: samples}, period s).

    The first column whose header is a time name (``time``, ``time_s``, ``t``, ``time (s)``, …;
    else the first column) holds the sample times in s, evenly spaced; every other column is a
    channel named by its header. Separators ``,`` ``;`` and tab are recognised.

    Raises
    ------
    InputError
        If the file is missing, not text, has fewer than two columns or 8 rows, a cell that is not
        a finite number, or unevenly spaced times.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"CSV file {path}: no such file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"CSV file {path}: cannot read it as UTF-8 text ({exc})") from None
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if len(lines) < 9:
        raise InputError(f"CSV file {path}: {max(len(lines) - 1, 0)} data rows; give a header and at least 8 rows")
    try:
        dialect = csv.Sniffer().sniff(lines[0], delimiters=",;\t")
    except csv.Error:
        dialect = csv.excel
    rows = list(csv.reader(lines, dialect))
    header = [h.strip() for h in rows[0]]
    if len(header) < 2 or len(set(header)) != len(header):
        raise InputError(f"CSV file {path}: header {header}; give a time column and named channels, names unique")
    try:
        values = np.array([[float(v) for v in row] for row in rows[1:]], dtype=float)
    except ValueError as exc:
        raise InputError(f"CSV file {path}: {exc}; every cell below the header must be a number") from None
    if values.ndim != 2 or values.shape[1] != len(header):
        raise InputError(f"CSV file {path}: rows of unequal length; each row needs {len(header)} cells")
    if not np.all(np.isfinite(values)):
        row = int(np.flatnonzero(~np.isfinite(values).all(axis=1))[0]) + 2
        raise InputError(f"CSV file {path}: line {row} holds NaN or inf; give finite samples")
    lower = [h.lower() for h in header]
    t_col = next((lower.index(n) for n in TIME_NAMES if n in lower), 0)
    step = np.diff(values[:, t_col])
    if np.any(step <= 0) or np.ptp(step) > 1e-3 * step.mean():
        raise InputError(f"CSV file {path}: column {header[t_col]!r} (time, s) is not increasing evenly "
                         f"(steps {step.min():.6g} … {step.max():.6g} s)")
    channels = {h: values[:, j] for j, h in enumerate(header) if j != t_col}
    return channels, float(step.mean())
