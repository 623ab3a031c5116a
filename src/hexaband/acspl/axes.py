"""Axis names the language knows: letters of axes 0..7 and the axes that carry the platform pose."""

from __future__ import annotations

__all__ = ["AXIS_LETTERS", "POSE_AXES"]

AXIS_LETTERS = "XYZTABCD"          # axes 0..7
POSE_AXES = (0, 1, 2, 4, 5, 6)     # X Y Z A B C carry x, y, z (mm) and a, b, c (deg) in APOS
