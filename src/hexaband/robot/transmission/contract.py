"""The contract every transmission level implements: pose → motor lengths → encoder counts and back.

A level is a small subclass of ``Transmission`` with a name, a numba kernel id (its kernel function
lives in its own module and is reached through ``kernel.evaluate_into``) and its ACSPL+ text for the
generated CONNECT program. Everything else (counts, band details, forward kinematics, the pose
from counts) is shared here.

Every level ends in the same linear motor coordinate, the *motor length* m (m):
``m = motor_reference − nominal_radius·θ``, θ the drum angle wound up to the reference point, with
``motor_reference`` set so that m equals the point-to-point length at the home pose under the full
model (and so under the ideal one; the winding model, which lacks the departure geometry, is about
1 µm off there on the packaged robot). It is the band length the motor axis shows in user units (the
paper's RPOS), and counts follow from it:
``counts = direction·(m − zero_offset)·belt_ratio·counts_per_rev / (2π·nominal_radius)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InputError
from ...units import counts_from_lengths, lengths_from_counts
from .. import kernels
from ..arrays import as_batch
from .kernel import evaluate

if TYPE_CHECKING:
    from ..model import ForwardResult, Robot

__all__ = ["Transmission", "BandState"]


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
    tension : N, static band tension the level compensates (elastic; NaN for the rigid levels).
    stretch : m, band stretch f·l_f/EA the level compensates (elastic; 0 for the rigid levels).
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
    tension: NDArray[np.float64]
    stretch: NDArray[np.float64]


class Transmission:
    """The band transmission of a robot at one model level (subclasses: one per level).

    Parameters
    ----------
    robot : Robot

    Attributes
    ----------
    name : str
        The level's name, as ``robot.transmission(name)`` takes it.
    level_id : int
        Its kernel id (``kernels.LEVEL_*``), for numba code that evaluates it.
    acspl_note : str
        One line for the generated program's header.
    """

    name: ClassVar[str]
    level_id: ClassVar[int]
    acspl_note: ClassVar[str]

    def __init__(self, robot: "Robot"):
        self.robot = robot

    @property
    def level(self) -> str:
        """The level's name."""
        return self.name

    def evaluate(self, poses: ArrayLike, along: bool = False, jacobian: bool = True
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64]]:
        """Motor lengths (..., 6) m, their twist Jacobians (..., 6, 6) and the per-band details
        (..., 6, ``kernels.AUX_SIZE``) of this level's kernel at poses (m, rad).

        ``along``: the poses are consecutive samples of a trajectory (close to one another), and
        the full level's per-band Newton starts from the samples before (same results to rounding,
        about half the work; ``kernel.transmission_kernel_along``). ``jacobian=False``: None in
        place of the Jacobians, for a caller that reads only the lengths and details."""
        return evaluate(self.robot.kernel_geometry(), self.level_id, as_batch(poses, "poses", unit="m and rad"),
                        along, jacobian)

    @property
    def metres_per_count(self) -> NDArray[np.float64]:
        """Motor length per encoder count, m (6,): 2π·nominal_radius / (belt_ratio·counts_per_rev)."""
        r = self.robot
        return 2.0 * np.pi * r.nominal_radius / (r.belt_ratio * r.counts_per_rev)

    def motor_lengths(self, poses: ArrayLike) -> NDArray[np.float64]:
        """Motor lengths (m) that put the platform at the poses, shape (..., 6)."""
        return self.evaluate(poses)[0]

    def jacobian(self, poses: ArrayLike) -> NDArray[np.float64]:
        """d(motor length)/d[v, ω] (..., 6, 6): ṁ = J·[v; ω], v in m/s and ω in rad/s, base frame."""
        return self.evaluate(poses)[1]

    def counts(self, poses: ArrayLike) -> NDArray[np.int64]:
        """Encoder counts (..., 6) that put the platform at the poses."""
        return self.counts_from_motor_lengths(self.motor_lengths(poses))

    def bands(self, poses: ArrayLike, along: bool = False) -> BandState:
        """Every intermediate of the chain pose → counts, per band; ``along`` as for ``evaluate``."""
        values, _, aux = self.evaluate(poses, along)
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
            joint=aux[..., K.AUX_JOINT:K.AUX_JOINT + 3],
            tension=aux[..., K.AUX_TENSION], stretch=aux[..., K.AUX_STRETCH])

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
        return self.robot.solve_forward(motor_lengths, guess, self.level_id, "motor_lengths")

    def pose_from_counts(self, counts: ArrayLike, guess: ArrayLike | None = None) -> "ForwardResult":
        """Platform pose from encoder counts: counts → motor lengths → forward kinematics."""
        return self.forward(self.motor_lengths_from_counts(counts), guess)

    # ----- ACSPL+ text of the generated CONNECT program (``hexaband.acspl.generator``) --------------
    def acspl_names(self, axis: int) -> list[str]:
        """Global REAL names this level adds per band (suffix: the band's motor axis)."""
        return []

    def acspl_declarations(self) -> list[str]:
        """Comment lines describing the level's variables, and its extra GLOBAL declarations."""
        return []

    def acspl_globals(self) -> list[str]:
        """GLOBAL declarations the level adds besides its per-band REAL names."""
        return []

    def acspl_temporaries(self) -> list[str]:
        """Local REAL names the level's per-band text uses besides the common ones."""
        return []

    def acspl_setup(self) -> list[str]:
        """Program lines run once before the motors are connected (initial values of the level's globals)."""
        return []

    def acspl_after_bands(self) -> list[str]:
        """Program lines run after all six bands' text in the cycle (levels that couple the bands)."""
        return []

    def acspl_band(self, i: int) -> list[str]:
        """Program lines that turn band i's D_X D_Y D_Z and DL_ into its motor length ML_ (m)."""
        raise InputError(f"transmission level {self.name!r} has no ACSPL+ text; "
                                "generate the program at a level that has it")

    def __repr__(self) -> str:
        return f"Transmission({self.name!r})"
