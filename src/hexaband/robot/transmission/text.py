"""ACSPL+ constants and small expressions as text, for the levels' program text and the generator."""

from __future__ import annotations

import math
from typing import Sequence

from ...errors import InputError

__all__ = ["num", "minus", "dot", "PI2", "PI4"]

PI2 = 2.0 * math.pi
PI4 = 4.0 * math.pi


def num(value: float) -> str:
    """A constant with full float precision (repr), negative ones in parentheses.

    Raises
    ------
    InputError
        If the value is not finite (an ACSPL+ program cannot hold it).
    """
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"cannot write {value} as an ACSPL+ constant")
    text = repr(value)
    return f"({text})" if text.startswith("-") else text


def minus(value: float) -> str:
    """``- c`` as text: ``- 0.3864`` or ``+ 0.1035`` (a − (−c) and a + c are the same IEEE result)."""
    text = num(value)
    return f"+ {text[2:-1]}" if text.startswith("(") else f"- {text}"


def dot(names: Sequence[str], values: Sequence[float]) -> str:
    """``N0 * v0 + N1 * v1 + N2 * v2`` with the constants at full precision."""
    return " + ".join(f"{n} * {num(v)}" for n, v in zip(names, values))
