"""Motion limits: pose-space limits for the planner and band-space limits for the check after IK.

Pose-space limits (``PoseLimits``) bound the planned pose coordinates: translation x, y, z in m and
rotation a, b, c in rad, each axis on its own (as ruckig does). Band-space limits (``BandLimits``)
bound what the motors and bands see after inverse kinematics through ``robot.transmission("full")``.

The robot file has no band speed, band acceleration or motor speed limits; they are planner settings
with the defaults below. Torque and force limits come from the robot file (``torque_limit``,
``force``); the torque limit is derated by ``TORQUE_MARGIN`` so that the servo loop keeps headroom
to correct errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..robot import Robot

__all__ = ["PoseLimits", "BandLimits", "BAND_SPEED", "BAND_ACCELERATION", "MOTOR_SPEED", "TORQUE_MARGIN",
           "FORCE_MARGIN"]

BAND_SPEED = 0.5            # m/s: largest motor-length rate (band over the drum at the nominal radius)
BAND_ACCELERATION = 10.0    # m/s²: largest motor-length acceleration
MOTOR_SPEED = 3000.0 * 2.0 * math.pi / 60.0   # rad/s (3000 rpm): a typical small servo motor's rated speed
TORQUE_MARGIN = 0.8         # share of the robot file's peak torque the planned motion may use
FORCE_MARGIN = 1.0          # N kept clear of [f_min, f_max]: the twin's tensions ring about the planned ones


def _positive(name: str, value: float, unit: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{name}: {value} {unit}; give a finite value > 0")
    return value


@dataclass(frozen=True)
class PoseLimits:
    """Per-axis limits of the planned pose, SI. The defaults equal the twin's default pose-axis
    profiles (VEL 100 mm/s, ACC 1000 mm/s², JERK 20000 mm/s³; 20 deg/s, 200 deg/s², 4000 deg/s³).

    Attributes
    ----------
    translation_velocity : m/s      translation_acceleration : m/s²     translation_jerk : m/s³
    rotation_velocity : rad/s       rotation_acceleration : rad/s²      rotation_jerk : rad/s³
    """

    translation_velocity: float = 0.1
    translation_acceleration: float = 1.0
    translation_jerk: float = 20.0
    rotation_velocity: float = math.radians(20.0)
    rotation_acceleration: float = math.radians(200.0)
    rotation_jerk: float = math.radians(4000.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            unit = ("m" if f.name.startswith("translation") else "rad") + \
                {"velocity": "/s", "acceleration": "/s²", "jerk": "/s³"}[f.name.split("_")[1]]
            _positive(f.name, getattr(self, f.name), unit)

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(velocity, acceleration, jerk) limits per pose coordinate, each (6,): m and rad based."""
        t, r = np.ones(3), np.ones(3)

        def pair(a: float, b: float) -> NDArray[np.float64]:
            return np.concatenate([a * t, b * r])

        return (pair(self.translation_velocity, self.rotation_velocity),
                pair(self.translation_acceleration, self.rotation_acceleration),
                pair(self.translation_jerk, self.rotation_jerk))

    def scaled(self, s: float) -> "PoseLimits":
        """Limits of the same motion run ``1/s`` times slower: velocity·s, acceleration·s², jerk·s³."""
        s = _positive("scale", s, "")
        return PoseLimits(self.translation_velocity * s, self.translation_acceleration * s**2,
                          self.translation_jerk * s**3, self.rotation_velocity * s,
                          self.rotation_acceleration * s**2, self.rotation_jerk * s**3)

    def updated(self, **changes: float) -> "PoseLimits":
        """A copy with some limits replaced (InputError for an unknown name)."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise InputError(f"limits: {', '.join(unknown)} not known; known: {', '.join(sorted(known))}")
        return replace(self, **changes)

    def user_units(self) -> dict[str, float]:
        """The limits in the controller's user units (mm, deg), keys as ``move_to``'s ``limits``."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = value * 1e3 if f.name.startswith("translation") else math.degrees(value)
        return out


@dataclass(frozen=True)
class BandLimits:
    """Band-space limits per band (6,), SI.

    Attributes
    ----------
    band_speed : m/s, |ṁ| of the motor length (band at the nominal drum radius).
    band_acceleration : m/s², |m̈|.
    motor_speed : rad/s at the motor shaft, |ṁ|·belt_ratio/nominal_radius.
    motor_torque : N·m at the motor shaft.
    force_min, force_max : N, allowed band tension under the motion's accelerations.
    """

    band_speed: NDArray[np.float64]
    band_acceleration: NDArray[np.float64]
    motor_speed: NDArray[np.float64]
    motor_torque: NDArray[np.float64]
    force_min: NDArray[np.float64]
    force_max: NDArray[np.float64]

    @classmethod
    def from_robot(cls, robot: Robot, band_speed: float = BAND_SPEED, band_acceleration: float = BAND_ACCELERATION,
                   motor_speed: float = MOTOR_SPEED, torque_margin: float = TORQUE_MARGIN,
                   force_margin: float = FORCE_MARGIN) -> "BandLimits":
        """Defaults for a robot: planner settings for speeds, the robot file for torque and force.

        Parameters
        ----------
        band_speed : m/s.  band_acceleration : m/s².  motor_speed : rad/s.
        torque_margin : share (0, 1] of each band's ``torque_limit`` (N·m) the plan may use.
        force_margin : N kept inside [f_min, f_max] of each band.
        """
        if not (math.isfinite(torque_margin) and 0 < torque_margin <= 1):
            raise InputError(f"torque_margin: {torque_margin}; give a share in (0, 1]")
        lo, hi = robot.force_limits[:, 0] + force_margin, robot.force_limits[:, 1] - force_margin
        if np.any(lo >= hi):
            raise InputError(f"force_margin: {force_margin} N leaves no force range for some band")
        six = np.ones(6)
        torque = np.array([b.torque_limit for b in robot.config.bands]) * torque_margin
        return cls(band_speed=_positive("band_speed", band_speed, "m/s") * six,
                   band_acceleration=_positive("band_acceleration", band_acceleration, "m/s²") * six,
                   motor_speed=_positive("motor_speed", motor_speed, "rad/s") * six,
                   motor_torque=torque, force_min=lo, force_max=hi)
