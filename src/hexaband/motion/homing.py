"""Referencing (homing) over the Controller API: encoders with index pulses, a slow search, latching, zero offsets.

Each motor's encoder gives one index pulse per motor turn, at a settable shaft angle φ (rad). The
shaft angle is modelled from the encoder position, the motor length m (band at the nominal drum
radius): ψ = direction·belt_ratio·m / nominal_radius, so the pulses lie at the motor lengths
m_k = (φ + 2πk)·nominal_radius / (direction·belt_ratio), one motor turn (2π·r_nom/belt_ratio of
band, 55 mm on the default robot) apart.

The procedure (:func:`reference`):

1. **approach**: move at the normal profile to the start of the sweep, ``travel`` below the home pose;
2. **search**: sweep ``2·travel`` upwards at ``speed`` (slow), watching each motor's length; the first
   index pulse each motor passes is *latched*: which pulse it was (k), hence its motor length m_k,
   the encoder's count there and the pose at that moment (interpolated between two samples);
3. **offset**: the zero-offset setup puts encoder count 0 at the latched index pulse: the new
   ``zero_offset`` of band i is m_k(i). The sweep is long enough (more than one motor turn of band
   on every motor) that every motor passes a pulse; the procedure fails, naming the band, if one
   does not. Then it moves back home.

:func:`write_zero_offsets` writes those offsets into a copy of the robot file (each ``[[bands]]``
entry gets its own ``zero_offset``), which loads and validates like any robot file.
"""

from __future__ import annotations

import re
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import HexabandError
from ..robot import Robot

__all__ = ["IndexEncoders", "ReferenceResult", "ReferencingError", "reference", "write_zero_offsets",
           "SEARCH_SPEED_MM_S", "TRAVEL_M"]

SEARCH_SPEED_MM_S = 8.0     # mm/s: the slow search sweep
TRAVEL_M = 0.032            # m each side of home: 64 mm of z turn every motor more than once on the default robot
POLL_S = 0.002              # s between samples while searching (controller time)


class ReferencingError(HexabandError):
    """The referencing procedure could not finish (a motor saw no index, a fault, a stop)."""


@dataclass(frozen=True)
class IndexEncoders:
    """Index pulses of the six motors' encoders.

    Parameters
    ----------
    robot : Robot
    index_angles : array-like (6,), optional
        Shaft angle of each index pulse, rad (default 0).
    """

    robot: Robot
    index_angles: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))

    @property
    def _scale(self) -> NDArray[np.float64]:
        r = self.robot
        return r.direction * np.array([b.belt_ratio for b in r.config.bands]) / r.nominal_radius

    def shaft_angle(self, motor_lengths: NDArray[np.float64]) -> NDArray[np.float64]:
        """ψ (rad) of each motor at motor lengths (m)."""
        return self._scale * np.asarray(motor_lengths, dtype=np.float64)

    def pulse_length(self, k: NDArray[np.int64]) -> NDArray[np.float64]:
        """Motor length (m) of index pulse k of each motor."""
        return (np.asarray(self.index_angles) + 2 * np.pi * np.asarray(k)) / self._scale

    def crossed(self, m0: NDArray[np.float64], m1: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray]:
        """Which motors passed an index pulse between motor lengths m0 and m1, and which pulse (k)."""
        turns0 = (self.shaft_angle(m0) - self.index_angles) / (2 * np.pi)
        turns1 = (self.shaft_angle(m1) - self.index_angles) / (2 * np.pi)
        k = np.where(turns1 >= turns0, np.floor(turns1), np.floor(turns0))
        passed = np.floor(turns0) != np.floor(turns1)
        return passed, k.astype(np.int64)


@dataclass
class ReferenceResult:
    """What the referencing found, per band: the latched pulse, its motor length (the new zero
    offset, m), the encoder count there under the old zero offset, and the pose at the latch."""

    pulse: list[int]
    zero_offset_m: list[float]
    old_zero_offset_m: list[float]
    count_at_index: list[int]
    latch_pose: list[list[float]]
    search_s: float


def reference(ctl: Any, robot: Robot, encoders: IndexEncoders | None = None, travel: float = TRAVEL_M,
              speed_mm_s: float = SEARCH_SPEED_MM_S, on_progress: Callable[[dict[str, Any]], None] | None = None,
              stop: threading.Event | None = None) -> ReferenceResult:
    """Run the referencing procedure on an enabled controller (see the module's description).

    Parameters
    ----------
    ctl : controller
        The twin (or anything with its API); its time advances in ``ctl.sleep``.
    robot : Robot
    encoders : IndexEncoders, optional
        Index pulses (default: at shaft angle 0).
    travel : float
        m below and above home swept by the search.
    speed_mm_s : float
        Search speed, mm/s.
    on_progress : callable, optional
        Called with ``{"phase", "fraction", "latched"}`` as the procedure goes.
    stop : threading.Event, optional
        Set to abandon the procedure (the caller halts the motion).
    """
    encoders = encoders or IndexEncoders(robot)
    stop = stop or threading.Event()
    report = on_progress or (lambda status: None)
    latched = np.zeros(6, dtype=bool)
    pulses = np.zeros(6, dtype=np.int64)
    poses = np.zeros((6, 6))

    def check() -> None:
        if stop.is_set():
            raise ReferencingError("referencing stopped by the operator")
        faults = ctl.faults
        if faults:
            raise ReferencingError(f"referencing stopped by a fault: {faults[0]}")

    def wait_motion(phase: str, fraction_of: Callable[[], float]) -> None:
        while ctl.moving:
            check()
            report({"phase": phase, "fraction": fraction_of(), "latched": latched.tolist()})
            ctl.sleep(POLL_S)

    home = robot.home_pose
    start, end = home + np.array([0, 0, -travel, 0, 0, 0]), home + np.array([0, 0, travel, 0, 0, 0])
    report({"phase": "approach", "fraction": 0.0, "latched": latched.tolist()})
    ctl.move_to(start)
    wait_motion("approach", lambda: 0.0)
    check()
    state = ctl.state()
    m_prev, pose_prev = np.asarray(state.motor_lengths_feedback), np.asarray(state.pose_feedback)
    t0 = ctl.time
    ctl.move_to(end, limits={"translation_velocity": float(speed_mm_s)})
    while ctl.moving and not latched.all():
        check()
        ctl.sleep(POLL_S)
        state = ctl.state()
        m, pose = np.asarray(state.motor_lengths_feedback), np.asarray(state.pose_feedback)
        passed, k = encoders.crossed(m_prev, m)
        new = passed & ~latched
        if new.any():
            at = encoders.pulse_length(k)
            span = np.where(m != m_prev, m - m_prev, 1.0)
            fraction = np.clip((at - m_prev) / span, 0.0, 1.0)
            for i in np.flatnonzero(new):
                latched[i], pulses[i] = True, k[i]
                poses[i] = pose_prev + fraction[i] * (pose - pose_prev)
        m_prev, pose_prev = m, pose
        report({"phase": "search", "fraction": float(np.clip((pose[2] - start[2]) / (2 * travel), 0, 1)),
                "latched": latched.tolist()})
    search_s = ctl.time - t0
    ctl.halt()
    wait_motion("search", lambda: 1.0)
    if not latched.all():
        missing = ", ".join(str(i + 1) for i in np.flatnonzero(~latched))
        raise ReferencingError(f"no index pulse on band(s) {missing} within ±{travel * 1e3:.0f} mm of z; "
                               "lengthen the sweep")
    zero = encoders.pulse_length(pulses)
    tx = robot.transmission("full")
    counts = np.rint(robot.direction * (zero - robot.zero_offset) / tx.metres_per_count).astype(np.int64)
    report({"phase": "return", "fraction": 1.0, "latched": latched.tolist()})
    ctl.move_to(home)
    wait_motion("return", lambda: 1.0)
    check()
    return ReferenceResult(pulse=pulses.tolist(), zero_offset_m=zero.tolist(),
                           old_zero_offset_m=np.asarray(robot.zero_offset).tolist(), count_at_index=counts.tolist(),
                           latch_pose=poses.tolist(), search_s=float(search_s))


_HEADER = re.compile(r"^\s*\[")
_BANDS = re.compile(r"^\s*\[\[\s*bands\s*\]\]")
_ZERO = re.compile(r"^\s*zero_offset\s*=")


def write_zero_offsets(source: Path, zero_offsets: list[float], target: Path) -> Path:
    """A copy of robot file ``source`` at ``target`` with each band's ``zero_offset`` (m) set.

    The copy keeps every other line (and comment); each ``[[bands]]`` entry, in order, gets its own
    ``zero_offset`` line (an earlier one in that entry is replaced). The copy is loaded once to check it.
    """
    from ..robot import load_robot

    lines = Path(source).read_text(encoding="utf-8").splitlines()
    out, band, in_band = [], -1, False
    for line in lines:
        if _HEADER.match(line):
            in_band = bool(_BANDS.match(line))
            out.append(line)
            if in_band:
                band += 1
                if band >= len(zero_offsets):
                    raise HexabandError(f"{source}: more [[bands]] entries than the {len(zero_offsets)} offsets given")
                out.append(f"zero_offset = {float(zero_offsets[band])!r}   # m, set by referencing "
                           f"{time.strftime('%Y-%m-%d %H:%M:%S')}")
            continue
        if in_band and _ZERO.match(line):
            continue
        out.append(line)
    if band + 1 != len(zero_offsets):
        raise HexabandError(f"{source}: {band + 1} [[bands]] entries for {len(zero_offsets)} offsets")
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text("\n".join(out) + "\n", encoding="utf-8")
    loaded = load_robot(target)
    if not np.allclose(loaded.zero_offset, zero_offsets, rtol=0, atol=1e-12):
        raise HexabandError(f"{target}: the zero offsets did not take (read back {loaded.zero_offset.tolist()})")
    return target
