"""How the terminal prints a value."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["format_value"]


def format_value(value: Any) -> str:
    """A value as the terminal prints it: integers without a decimal point, reals with up to 15
    significant digits, arrays a row per line with values separated by spaces."""
    if isinstance(value, np.ndarray):
        rows = value.reshape(1, -1) if value.ndim == 1 else value.reshape(value.shape[0], -1)
        return "\r".join(" ".join(format_value(v) for v in row) for row in rows)
    number = float(value)
    if number.is_integer() and abs(number) < 1e15:
        return str(int(number))
    return f"{number:.15g}"
