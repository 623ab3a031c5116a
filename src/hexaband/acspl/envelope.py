"""The safety envelope a controller enforces itself: per-axis limits derived from a robot file.

A SPiiPlus runs whatever a terminal user or a program commands within the limits it holds in its own
variables; no host-side check runs there. ``hexaband.motion.envelope.safety_envelope`` derives those
limits from the robot file and the planner's band limits (``hexaband.motion.limits``) into an
:class:`Envelope`, and the generated program (:mod:`.generator`) writes them:

- ``XVEL`` / ``XACC`` of each pose axis (X Y Z in mm/s and mm/s², A B C in deg/s and deg/s²): the
  largest pose rates and accelerations whose band speeds ``|J_e|·XVEL`` and band accelerations
  ``|J_e|·XACC`` stay inside the planner's band speed (and the motor speed) and band acceleration
  at every sampled workspace pose, all six axes moving at once. They keep the ratios of the
  planner's default pose limits (``PoseLimits``) between translation and rotation.
- ``JERK`` of each pose axis at most ``XACC / JERK_RAMP_S``: no variable of the card bounds jerk
  (public sources name none), so the twin applies this bound at every JERK write and the
  generated supervisor holds it on a card (hexaband's choice).
- ``SLLIMIT`` / ``SRLIMIT`` of each motor (RPOS, mm of band): the motor-length range over sampled
  workspace poses widened by ``LIMIT_MARGIN`` of the file's range, inside the file's
  ``free_length`` range.
- ``CERRV`` of each motor from the file's ``critical_position_error`` (mm).
- ``FMASK`` / ``FDEF`` bits: the faults the card detects and answers by default (``SAFETY_FAULTS``).
  ``#VL`` and ``#AL`` are left alone: the card compares them with RVEL/RACC, which for a connected
  axis is its band (mm), while XVEL/XACC here bound its pose coordinate (deg for A B C).

What the card cannot see is a band's force. The supervisor program (``generate_supervisor_program``)
stops the robot coherently — one KILL of all axes, decelerating along the path — on what it can
see: a motor's position error above ``PE_SHARE`` of its CERRV, a motor's feedback speed above the
band speed limit by ``SPEED_SHARE``, or a pose axis outside the workspace box.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..control import codes as B

if TYPE_CHECKING:
    from ..robot import Robot

__all__ = ["Envelope", "envelope_lines", "supervisor_lines", "jerk_bound", "JERK_RAMP_S", "SAFETY_FAULTS", "LIMIT_MARGIN", "BOX_MARGIN",
           "PE_SHARE", "SPEED_SHARE", "ENVELOPE_SAMPLES"]

JERK_RAMP_S = 0.002        # s: shortest ramp of the acceleration from 0 to XACC (two 1 ms cycles)
LIMIT_MARGIN = 0.05        # share of the file's free-length range added around the workspace's motor lengths
PE_SHARE = 0.5             # the supervisor stops at this share of CERRV, before the card's own #CPE
SPEED_SHARE = 1.2          # the supervisor stops at this multiple of the band speed limit
ENVELOPE_SAMPLES = 400     # reachable workspace poses the envelope is worked out over
BOX_MARGIN = 0.02          # m / rad added around the sampled workspace box for the supervisor's watch
# Faults the generated program enables (FMASK) with their default responses (FDEF): limit switches,
# software limits, encoder, drive, position errors, current limit, emergency stop.
SAFETY_FAULTS = (B.FAULT_RL | B.FAULT_LL | B.FAULT_SRL | B.FAULT_SLL | B.FAULT_ENCNC | B.FAULT_DRIVE | B.FAULT_ENC
                 | B.FAULT_PE | B.FAULT_CPE | B.FAULT_CL | B.FAULT_ES)


def jerk_bound(xacc: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
    """Largest JERK (user units/s³) an axis with maximum acceleration ``xacc`` (user units/s²) accepts."""
    return xacc / JERK_RAMP_S


@dataclass(frozen=True)
class Envelope:
    """Per-axis limits of a robot, controller user units (mm, deg), arrays by axis 0..7.

    Attributes
    ----------
    xvel, xacc : ndarray (8,)
        XVEL (mm/s or deg/s) and XACC (mm/s², deg/s²); pose axes from the band limits, the other
        axes the largest pose-axis translation values.
    sllimit, srlimit, cerrv : ndarray (8,)
        Software limits and critical position error of the motor axes (mm of band); NaN elsewhere.
    box_low, box_high : ndarray (8,)
        The pose axes' range over the sampled workspace widened by ``BOX_MARGIN`` (mm, deg); NaN
        elsewhere: what the supervisor watches.
    band_speed : ndarray (6,)
        mm/s, the planner's band speed limit per band (motor speed included).
    home_force_share : float
        At the home pose, the share of XACC (all axes at once) that the smallest band-tension
        headroom allows; below 1, the band force is the supervisor's and the planner's to keep.
    fmask : int
        ``SAFETY_FAULTS``.
    """

    xvel: NDArray[np.float64]
    xacc: NDArray[np.float64]
    sllimit: NDArray[np.float64]
    srlimit: NDArray[np.float64]
    cerrv: NDArray[np.float64]
    box_low: NDArray[np.float64]
    box_high: NDArray[np.float64]
    band_speed: NDArray[np.float64]
    home_force_share: float
    fmask: int = SAFETY_FAULTS




def _n(value: float) -> str:
    """A limit as program text: a plain decimal, 9 significant digits (a limit, not a formula)."""
    return f"{float(value):.9g}"


def _jerk_clip(axis: int) -> str:
    """The line that brings JERK(axis) back to at most XACC(axis) / JERK_RAMP_S."""
    bound = f"XACC({axis}) / {_n(JERK_RAMP_S)}"
    return f"IF JERK({axis}) > {bound}; JERK({axis}) = {bound}; END"


def envelope_lines(robot: "Robot", envelope: Envelope) -> list[str]:
    """Program lines that write ``envelope`` into the controller (user units: mm, deg).

    Written every time the program starts, before it connects anything: XVEL and XACC of every
    axis; the present VEL, ACC, DEC, KDEC and JERK of the pose axes brought inside them; the motors'
    SLLIMIT, SRLIMIT and CERRV; ``SAFETY_FAULTS`` OR-ed into FMASK and FDEF (bits already set stay
    set: the program only ever adds detection).
    """
    letters = B.AXIS_LETTERS
    out = ["!", "! ----- Safety envelope: limits the controller enforces itself (mm, deg) -----",
           "! XVEL/XACC bound every profile the card runs (VEL, ACC, DEC, KDEC; JERK <= XACC / "
           f"{JERK_RAMP_S:g} s, held by the supervisor).",
           "! Pose axes: band speed and acceleration of the planner's band limits at every sampled workspace",
           "! pose, all axes at once. At home the band tensions allow "
           f"{envelope.home_force_share:.3g} of XACC on all axes at once: the band force is",
           "! the supervisor's (position error, speed, workspace box) and the planner's to keep.",
           "! Motors: SLLIMIT/SRLIMIT from the workspace's motor lengths (mm of band), CERRV from the robot file."]
    for a in range(8):
        out.append(f"XVEL({a}) = {_n(envelope.xvel[a])}; XACC({a}) = {_n(envelope.xacc[a])}")
    for a in B.POSE_AXES:
        out.append(f"IF VEL({a}) > XVEL({a}); VEL({a}) = XVEL({a}); END; "
                   + "; ".join(f"IF {v}({a}) > XACC({a}); {v}({a}) = XACC({a}); END" for v in ("ACC", "DEC", "KDEC"))
                   + f"; {_jerk_clip(a)}  ! {letters[a]}")
    for i in range(6):
        a = int(robot.axes[i])
        out.append(f"SLLIMIT({a}) = {_n(envelope.sllimit[a])}; SRLIMIT({a}) = {_n(envelope.srlimit[a])}; "
                   f"CERRV({a}) = {_n(envelope.cerrv[a])}; FMASK({a}) = FMASK({a}) | {envelope.fmask}; "
                   f"FDEF({a}) = FDEF({a}) | {envelope.fmask}  ! band {i + 1}")
    return out


def supervisor_lines(robot: "Robot", envelope: Envelope) -> list[str]:
    """The supervisor program: under the ``AUTOEXEC`` label (a card starts it at power-up), every
    cycle it holds JERK of the pose axes within ``XACC / JERK_RAMP_S`` and stops the robot with one
    KILL of all axes when a motor's position error passes ``PE_SHARE`` of its CERRV, a motor's
    feedback speed passes ``SPEED_SHARE`` times its band speed limit, or a pose axis leaves the
    workspace box. HXSTOP holds the reason: 1 position error, 2 speed, 3 workspace box."""
    motors = [int(a) for a in robot.axes]
    all_axes = ", ".join(str(a) for a in sorted(set(motors) | set(B.POSE_AXES)))
    jerk = [_jerk_clip(a) for a in B.POSE_AXES]
    pe = " | ".join(f"(ABS(PE({a})) > {_n(PE_SHARE)} * CERRV({a}))" for a in motors)
    speed = " | ".join(f"(ABS(FVEL({a})) > {_n(SPEED_SHARE * envelope.band_speed[i])})" for i, a in enumerate(motors))
    box = " | ".join(f"({B.AXIS_LETTERS[a]}_APOS < {_n(envelope.box_low[a])}) | "
                     f"({B.AXIS_LETTERS[a]}_APOS > {_n(envelope.box_high[a])})" for a in B.POSE_AXES)
    return ["!", "! ----- Supervisor: what the card can see where it cannot see a band's force -----",
            f"! One KILL of axes ({all_axes}), decelerating along the path with KDEC, when a motor's",
            f"! |PE| > {PE_SHARE:g}*CERRV (before the card's #CPE disables it), a motor's |FVEL| > {SPEED_SHARE:g} x its",
            "! band speed limit (mm/s), or a pose axis leaves the sampled workspace box (mm, deg). HXSTOP: the",
            "! reason while it lasts; the KILL comes once as it begins, so that a move back stays possible.",
            "GLOBAL INT HXSTOP, HXNOW",
            "AUTOEXEC:",
            "HXSTOP = 0",
            "WHILE 1",
            "  BLOCK",
            *("    " + line for line in jerk),
            "    HXNOW = 0",
            f"    IF {pe}; HXNOW = 1; END",
            f"    IF (HXNOW = 0) & ({speed}); HXNOW = 2; END",
            f"    IF (HXNOW = 0) & ({box}); HXNOW = 3; END",
            "  END",
            f"  IF (HXNOW <> 0) & (HXSTOP = 0); KILL ({all_axes}); END",
            "  HXSTOP = HXNOW",
            "END"]
