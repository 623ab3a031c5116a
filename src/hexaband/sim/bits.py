"""The twin's names for the controller facts of :mod:`hexaband.control.codes` (one table for all)."""

from __future__ import annotations

from ..control.codes import *  # noqa: F401,F403 - the names the twin's modules use
from ..control.codes import (AXIS_LETTERS, COMMAND_REFUSED, CONNECT_DEFCON, MFLAGS_WHILE_ENABLED, MOTION_IN_PROGRESS,
                             MOTOR_DISABLED, POSE_AXES, fault_names)

__all__ = ["AXIS_LETTERS", "POSE_AXES", "fault_names", "ERR_MOTION_IN_PROGRESS", "ERR_MOTOR_DISABLED",
           "ERR_MFLAGS_WHILE_ENABLED", "ERR_CONNECT_DEFCON", "ERR_COMMAND_REFUSED"]

ERR_MOTION_IN_PROGRESS = MOTION_IN_PROGRESS
ERR_MOTOR_DISABLED = MOTOR_DISABLED
ERR_MFLAGS_WHILE_ENABLED = MFLAGS_WHILE_ENABLED
ERR_CONNECT_DEFCON = CONNECT_DEFCON
ERR_COMMAND_REFUSED = COMMAND_REFUSED
