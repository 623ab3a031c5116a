"""What the console sends to the browser: the robot's geometry once, then state frames.

Frames carry SI arrays for the 3D view (m, rad, N) and the readouts in the operator's units
(mm, deg); every key that carries a unit names it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control import codes as B
from ..control.state import ControllerState
from ..robot import Robot
from ..units import pose_from_user, user_from_pose

__all__ = ["POSE_LABELS", "FAULT_BITS", "model_message", "frame_message", "mm_deg", "si_pose"]

POSE_LABELS = ("x", "y", "z", "a", "b", "c")
FAULT_BITS = tuple(B.FAULT_NAMES.values())


def mm_deg(pose: NDArray[np.float64]) -> list[float]:
    """SI pose (m, rad) → [x, y, z mm, a, b, c deg]."""
    return user_from_pose(pose).tolist()


def si_pose(values: Any) -> NDArray[np.float64]:
    """[x, y, z mm, a, b, c deg] → SI pose (m, rad)."""
    return pose_from_user(values)


def _finite(values: Any) -> list[float | None]:
    """JSON-safe list: non-finite values become None (the link reads band forces as NaN)."""
    return [float(v) if math.isfinite(float(v)) else None for v in np.ravel(values)]


def model_message(robot: Robot, url: str, token_required: bool) -> dict[str, Any]:
    """The geometry for the 3D view and the limits for the forms, sent once per connection.

    Keys carry units: joints and drum centres in m (base frame for the base side, platform frame for
    the platform joints), force limits in N, the home pose in mm/deg.
    """
    tx = robot.transmission("full").bands(robot.home_pose)
    return {
        "type": "model",
        "robot": robot.config.name,
        "controller": url,
        "token_required": token_required,
        "axes": [int(a) for a in robot.axes],
        "axis_letters": [B.AXIS_LETTERS[int(a)] for a in robot.axes],
        "pose_axes": [B.AXIS_LETTERS[a] for a in B.POSE_AXES],
        "fault_bits": list(FAULT_BITS),
        "base_joints_m": robot.base_joints.tolist(),
        "platform_joints_m": robot.platform_joints.tolist(),
        "hinge_axes": robot.hinge_axes.tolist(),
        "drum_radius_m": robot.core_radius.tolist(),
        "drum_width_m": robot.width.tolist(),
        "drum_points_m": np.asarray(tx.departure_point).tolist(),
        "force_limits_n": robot.force_limits.tolist(),
        "home_mm_deg": mm_deg(robot.home_pose),
    }


def axis_lamps(state: ControllerState, mst: list[int], fault_bits: list[int], homed: bool) -> list[dict[str, Any]]:
    """Per motor axis: enabled, moving, in position, homed and each FAULT bit by name."""
    lamps = []
    for k in range(6):
        bits = fault_bits[k]
        lamps.append({
            "enabled": bool(state.enabled[k]),
            "moving": bool(mst[k] & B.MST_MOVE),
            "in_position": bool(mst[k] & B.MST_INPOS),
            "homed": homed,
            "faults": {name: bool(bits & bit) for bit, name in B.FAULT_NAMES.items()},
        })
    return lamps


def frame_message(state: ControllerState, mst: list[int], fault_bits: list[int], homed: bool,
                  extra: dict[str, Any]) -> dict[str, Any]:
    """One state frame for the browser.

    Parameters
    ----------
    state : ControllerState
    mst, fault_bits : list of int
        MST and FAULT of each band's motor axis.
    homed : bool
    extra : dict
        Console keys (scope samples, program progress, jog, e-stop) merged into the frame.
    """
    return {
        "type": "frame",
        "time_s": state.time,
        "pose_command_si": state.pose_command.tolist(),
        "pose_feedback_si": state.pose_feedback.tolist(),
        "pose_command_mm_deg": mm_deg(state.pose_command),
        "pose_feedback_mm_deg": mm_deg(state.pose_feedback),
        "band_length_mm": _finite(np.asarray(state.band_lengths) * 1e3),
        "band_force_n": _finite(state.band_force),
        "following_error_um": _finite(np.asarray(state.following_error) * 1e6),
        "moving": bool(state.moving),
        "enabled": bool(np.all(state.enabled)),
        "faults": [str(f) for f in state.faults],
        "axes": axis_lamps(state, mst, fault_bits, homed),
        **extra,
    }
