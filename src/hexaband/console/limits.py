"""Limits in view: each band's distance to its soft limits, and the workspace's boundary.

Per band, at the feedback pose: free length (mm) within the robot file's free-length limits, the
measured tension (N) within the force limits, the seat's hinge angle (deg) within the hinge range
and the band's angle off its ball-joint axis (deg) within the cone. ``margin`` is the distance to
the nearer limit as a fraction of half the allowed span (1 in the middle, 0 at a limit, negative
beyond it), what the page draws as bars. ``level`` is what the bar's colour says: "near" within
``NEAR`` of a limit in the quantity's own unit, "limit" at or beyond one (or no value), else "ok".
The distances are absolute because the spans are not alike: the force limits span 1…300 N while a
band carries 3–15 N in normal motion, so a fraction of the span would call every normal tension
near a limit (hexaband's choice of figures).

The boundary is the reachable region's edge in the x–y plane at the present z and orientation:
``RAYS`` rays from the present position, each bisected to the last reachable radius (every
constraint of :meth:`Robot.check`), the same rule the controller's moves are checked by.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robot import Robot

__all__ = ["band_limits", "workspace_boundary", "RAYS", "LimitView"]

# Distance to a limit, in the quantity's unit, under which a bar turns amber.
NEAR = {"free_length_mm": 20.0, "force_n": 2.0, "hinge_deg": 5.0, "cone_deg": 3.0}
RAYS = 48
REACH_M = 0.4          # m: the longest ray searched
BISECTIONS = 14        # halvings of each ray: 0.4 m / 2**14 ≈ 25 µm


def _entry(key: str, value: float, lo: float, hi: float, margin: float | None = None) -> dict[str, Any]:
    half = 0.5 * (hi - lo)
    finite = bool(np.isfinite(value))
    if margin is None:
        margin = min(value - lo, hi - value) / half if half > 0 and finite else None
    distance = min(value - lo, hi - value) if finite else -np.inf
    level = "limit" if distance <= 0 else "near" if distance < NEAR[key] else "ok"
    return {"value": float(value) if finite else None, "lo": float(lo), "hi": float(hi),
            "margin": None if margin is None else float(margin), "level": level}


def band_limits(robot: Robot, pose: NDArray[np.float64], forces: NDArray[np.float64],
                values: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Per band: ``free_length_mm``, ``force_n``, ``hinge_deg``, ``cone_deg`` as value, lo, hi, margin
    (``values``: ``robot.check(pose).values`` when already known)."""
    values = robot.check(pose).values if values is None else values
    cone_max = np.degrees(robot.ball_cone_half_angle)
    hinge_lo, hinge_hi = np.degrees(robot.hinge_range)
    out = []
    for i in range(6):
        lo, hi = robot.free_length_limits[i] * 1e3
        f_lo, f_hi = robot.force_limits[i]
        cone = np.degrees(values["cone_angle"][i])
        out.append({
            "free_length_mm": _entry("free_length_mm", values["free_length"][i] * 1e3, lo, hi),
            "force_n": _entry("force_n", float(forces[i]), f_lo, f_hi),
            "hinge_deg": _entry("hinge_deg", np.degrees(values["hinge_angle"][i]), hinge_lo, hinge_hi),
            # The cone allows 0..max (0 is no limit); its margin is what is left of the allowed angle.
            "cone_deg": _entry("cone_deg", float(cone), -np.inf, float(cone_max),
                               float(1.0 - cone / cone_max) if cone_max > 0 else None) | {"lo": 0.0},
        })
    return out


def workspace_boundary(robot: Robot, pose: NDArray[np.float64]) -> list[list[float]]:
    """The x–y boundary (base frame, m) of the reachable poses at ``pose``'s z and orientation."""
    angles = np.linspace(0.0, 2 * np.pi, RAYS, endpoint=False)
    dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    lo, hi = np.zeros(RAYS), np.full(RAYS, REACH_M)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        poses = np.tile(pose, (RAYS, 1))
        poses[:, :2] += dirs * mid[:, None]
        ok = np.asarray(robot.check(poses).ok)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    points = pose[:2] + dirs * lo[:, None]
    return [[float(x), float(y), float(pose[2])] for x, y in points]


class LimitView:
    """:func:`band_limits` for successive frames, checking the pose again only when it moved (the
    tensions are measured and taken every frame).

    Parameters
    ----------
    robot : Robot
    tolerance : float
        m and rad: a pose closer than this to the last one checked reuses its geometry.
    """

    def __init__(self, robot: Robot, tolerance: float = 1e-7):
        self.robot, self.tolerance = robot, tolerance
        self._pose: NDArray[np.float64] | None = None
        self._values: dict[str, Any] = {}

    def __call__(self, pose: NDArray[np.float64], forces: NDArray[np.float64]) -> list[dict[str, Any]]:
        if self._pose is None or np.any(np.abs(pose - self._pose) > self.tolerance):
            self._pose, self._values = pose.copy(), self.robot.check(pose).values
        return band_limits(self.robot, pose, forces, self._values)
