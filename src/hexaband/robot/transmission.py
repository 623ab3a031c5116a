"""Band transmission: pose → hinge, wrap and free length → drum angle → motor angle → encoder counts.

Three model levels share one contract (the ``Transmission`` methods):

``ideal``
    The paper's listing: the band runs straight from the base joint b_i and the drum radius is
    constant (the nominal radius), so the motor length equals the point-to-point length.
``winding``
    Straight from b_i, but the band winds on a spiral: r(θ) = r0 + t·θ/2π, ℓ(θ) = r0·θ + t·θ²/4π.
``full``
    The motor seat swivels about its hinge axis until the drum's plane holds the ball joint; the
    band leaves the drum tangentially, so the band on the drum changes with the band's direction
    (r·Δφ), and the radius follows the spiral.

Every level ends in the same linear motor coordinate, the *motor length* m (m):
``m = motor_reference − nominal_radius·θ``, θ the drum angle wound up to the reference point, with
``motor_reference`` set so that m equals the point-to-point length at the home pose under the full
model (and so under the ideal one; the winding model, which lacks the departure geometry, is about
1 µm off there on the packaged robot). It is the band
length the motor axis shows in user units (the paper's RPOS), and counts follow from it:
``counts = direction·(m − zero_offset)·belt_ratio·counts_per_rev / (2π·nominal_radius)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..units import counts_from_lengths, lengths_from_counts
from . import kernels
from .arrays import as_batch

if TYPE_CHECKING:
    from .model import ForwardResult, Robot

__all__ = ["Transmission", "BandState", "LEVELS"]

LEVELS = {"ideal": kernels.LEVEL_IDEAL, "winding": kernels.LEVEL_WINDING, "full": kernels.LEVEL_FULL}


@dataclass(frozen=True)
class BandState:
    """Per-band state at poses under one model level; arrays of shape (..., 6) unless noted.

    Attributes
    ----------
    hinge_angle : rad, swivel of each motor seat about its hinge axis from its reference.
    wrap_angle : rad, tangent departure point past the drum's reference point (0 below full).
    free_length : m, band from departure point to ball joint.
    paid_out : m, band beyond the drum's reference point: free length + r·wrap angle.
    drum_angle : rad, band angle wound on the drum (negative: the drum would have run empty).
    radius : m, outer winding radius.
    motor_length : m, motor coordinate (band at nominal radius), as the motor axis reads it.
    motor_angle : rad, motor shaft angle from encoder zero.
    counts : int, encoder counts (rounded).
    departure_point : (..., 6, 3) m, base frame, where the band leaves the drum.
    direction : (..., 6, 3) unit vectors from departure point to ball joint, base frame.
    joint : (..., 6, 3) m, ball-joint centres in the base frame.
    """

    hinge_angle: NDArray[np.float64]
    wrap_angle: NDArray[np.float64]
    free_length: NDArray[np.float64]
    paid_out: NDArray[np.float64]
    drum_angle: NDArray[np.float64]
    radius: NDArray[np.float64]
    motor_length: NDArray[np.float64]
    motor_angle: NDArray[np.float64]
    counts: NDArray[np.int64]
    departure_point: NDArray[np.float64]
    direction: NDArray[np.float64]
    joint: NDArray[np.float64]


class Transmission:
    """The band transmission of a robot at one model level.

    Parameters
    ----------
    robot : Robot
    level : {"ideal", "winding", "full"}
    """

    def __init__(self, robot: "Robot", level: str = "full"):
        if level not in LEVELS:
            raise InputError(f"transmission level {level!r} not known; allowed: {', '.join(LEVELS)}")
        self.robot = robot
        self.level = level
        self._level = LEVELS[level]

    @property
    def metres_per_count(self) -> NDArray[np.float64]:
        """Motor length per encoder count, m (6,): 2π·nominal_radius / (belt_ratio·counts_per_rev)."""
        r = self.robot
        return 2.0 * np.pi * r.nominal_radius / (r.belt_ratio * r.counts_per_rev)

    def motor_lengths(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Motor lengths (m) that put the platform at the poses, shape (..., 6)."""
        values, _, _ = self.robot._evaluate(as_batch(poses, "poses", unit="m and rad"), self._level)
        return values

    def jacobian(self, poses: ArrayLike) -> NDArray[np.float64]:
        """d(motor length)/d[v, ω] (..., 6, 6): ṁ = J·[v; ω], v in m/s and ω in rad/s, base frame."""
        _, J, _ = self.robot._evaluate(as_batch(poses, "poses", unit="m and rad"), self._level)
        return J

    def counts(self, poses: ArrayLike) -> NDArray[np.int64]:
        """Encoder counts (..., 6) that put the platform at the poses."""
        return self.counts_from_motor_lengths(self.motor_lengths(poses))

    def bands(self, poses: ArrayLike) -> BandState:
        """Every intermediate of the chain pose → counts, per band."""
        values, _, aux = self.robot._evaluate(as_batch(poses, "poses", unit="m and rad"), self._level)
        motor_angle = self.motor_angles_from_motor_lengths(values)
        K = kernels
        finite = np.isfinite(values)
        counts = np.where(finite, self.counts_from_motor_lengths(np.where(finite, values, 0.0), check=False), 0)
        return BandState(
            hinge_angle=aux[..., K.AUX_HINGE_ANGLE], wrap_angle=aux[..., K.AUX_WRAP_ANGLE],
            free_length=aux[..., K.AUX_FREE_LENGTH], paid_out=aux[..., K.AUX_PAID_OUT],
            drum_angle=aux[..., K.AUX_DRUM_ANGLE], radius=aux[..., K.AUX_RADIUS],
            motor_length=values, motor_angle=motor_angle, counts=counts,
            departure_point=aux[..., K.AUX_DEPARTURE:K.AUX_DEPARTURE + 3],
            direction=aux[..., K.AUX_DIRECTION:K.AUX_DIRECTION + 3],
            joint=aux[..., K.AUX_JOINT:K.AUX_JOINT + 3])

    def motor_angles_from_motor_lengths(self, motor_lengths: ArrayLike) -> NDArray[np.float64]:
        """Motor shaft angle from encoder zero, rad: direction·belt_ratio·(m − zero_offset)/nominal_radius."""
        r = self.robot
        m = np.asarray(motor_lengths, dtype=np.float64)
        return r.direction * r.belt_ratio * (m - r.zero_offset) / r.nominal_radius

    def counts_from_motor_lengths(self, motor_lengths: ArrayLike, check: bool = True) -> NDArray[np.int64]:
        """Encoder counts (rounded to the nearest count) of motor lengths in m, shape (..., 6)."""
        m = as_batch(motor_lengths, "motor_lengths", unit="m") if check else np.asarray(motor_lengths, float)
        return counts_from_lengths(m, self.robot.zero_offset, self.robot.direction, self.metres_per_count)

    def motor_lengths_from_counts(self, counts: ArrayLike) -> NDArray[np.float64]:
        """Motor lengths in m of encoder counts, shape (..., 6); exact inverse of the rounding above."""
        c = as_batch(counts, "counts")
        return lengths_from_counts(c, self.robot.zero_offset, self.robot.direction, self.metres_per_count)

    def forward(self, motor_lengths: ArrayLike, guess: ArrayLike | None = None) -> "ForwardResult":
        """Platform pose from motor lengths (m) by Newton–Raphson on this model level.

        Parameters
        ----------
        motor_lengths : array-like, shape (..., 6)
        guess : array-like, shape (..., 6) or (6,), optional
            Starting pose, m and rad; default the home pose.
        """
        return self.robot.solve_forward(motor_lengths, guess, self._level, "motor_lengths")

    def pose_from_counts(self, counts: ArrayLike, guess: ArrayLike | None = None) -> "ForwardResult":
        """Platform pose from encoder counts: counts → motor lengths → forward kinematics."""
        return self.forward(self.motor_lengths_from_counts(counts), guess)

    def __repr__(self) -> str:
        return f"Transmission({self.level!r})"
