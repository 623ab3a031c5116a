"""What every part of the twin's Controller API reads from the controller: the engine's arrays, the
plant and geometry records, the robot and its cycle, the CONNECT formulas.

``SimController`` is built from one base class per concern (``MotionAPI``, ``SafetyAPI``,
``RecordingAPI``, ``VariablesAPI``, ``ProgramAPI``); each reads the same state that the controller
creates in its constructor. :class:`TwinBase` declares that state once, with its types and units, so
the parts declare only what is their own.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from ..robot import Robot
    from .sides import Belief, Machine

__all__ = ["TwinBase"]


class TwinBase:
    """The controller state the API parts share (declarations only; ``SimController`` fills them).

    Attributes
    ----------
    axr, axi : ndarray
        Per-axis real (user units: mm, deg, s) and integer variables, one row per axis 0..7.
    glob : ndarray
        Controller-wide variables (time in s, stop and fault state).
    tables : ndarray (8, 3, n)
        Per-axis position, velocity and acceleration profiles (user units) per cycle.
    mot, sensors : ndarray
        Per-motor drive state (SI) and the platform's sensor readings (SI).
    dc_spec, dc_buf : ndarray
        The data-collection channels and their buffer.
    robot : Robot
    cycle_time : float
        s, the controller cycle.
    pose_axes : ndarray (6,)
        The axes of x, y, z (mm), a, b, c (deg).
    machine, belief : sides.Machine, sides.Belief
        The machine as built (its robot file, drive, the engine's plant record and geometry, its
        temperature) and the controller's model of it (robot file, servo tuning, the records CONNECT,
        the model feed-forward and the stop planner use, the temperature channel).
    _formulas : dict
        CONNECT formulas by axis: APOS of every axis (user units) → RPOS.
    connect_errors : dict
        The message of the last failed CONNECT formula by axis.
    _depends : dict
        DEPENDS: axis → the axes it depends on.
    """

    axr: NDArray[np.float64]
    axi: NDArray[np.int64]
    glob: NDArray[np.float64]
    tables: NDArray[np.float64]
    mot: NDArray[np.float64]
    sensors: NDArray[np.float64]
    dc_spec: NDArray[np.int64]
    dc_buf: NDArray[np.float64]
    robot: "Robot"
    cycle_time: float
    pose_axes: NDArray[np.int64]
    machine: "Machine"
    belief: "Belief"
    _formulas: dict[int, Callable[[NDArray[np.float64]], float]]
    connect_errors: dict[int, str]
    _depends: dict[int, list[int]]
