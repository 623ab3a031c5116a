"""How far the simpler transmission models are from a reference one, in band length and in pose.

A controller that drives the motors with a simpler model's motor lengths puts the real robot (the
reference model: "full", or "elastic" with the bands' stretch) somewhere else: the pose error is
reference.forward(level.motor_lengths(pose)) − pose.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ...robot.rotation import matrix_from_angles

if TYPE_CHECKING:
    from ...robot.model import Robot

__all__ = ["LevelComparison", "compare_levels"]


@dataclass(frozen=True)
class LevelComparison:
    """One model level against the reference model over a set of poses (SI units).

    Attributes
    ----------
    level : str
    band_error_max, band_error_rms : float
        m, |motor length(level) − motor length(reference)| over all poses and bands.
    position_error_max, position_error_rms : float
        m, platform position error when the motors follow this level's lengths.
    orientation_error_max : float
        rad, angle of the platform's rotation error.
    unsolved : int
        Poses where the reference model's forward kinematics did not converge (left out).
    """

    level: str
    band_error_max: float
    band_error_rms: float
    position_error_max: float
    position_error_rms: float
    orientation_error_max: float
    unsolved: int

    def as_dict(self) -> dict[str, float | int | str]:
        return asdict(self)


def compare_levels(robot: "Robot", poses: NDArray[np.float64], levels: tuple[str, ...] = ("ideal", "winding"),
                   reference: str = "full") -> list[LevelComparison]:
    """Compare model levels with a reference transmission model at the given poses.

    Parameters
    ----------
    robot : Robot
    poses : ndarray, shape (n, 6)
        m and rad, reachable poses.
    levels : tuple of str
        Levels to compare ("ideal", "winding", "full").
    reference : str
        The model taken for the real robot: "full" (inextensible bands) or "elastic" (bands stretched
        by the static tensions of each pose).
    """
    full = robot.transmission(reference)
    reference_lengths = full.motor_lengths(poses)
    out = []
    for level in levels:
        lengths = robot.transmission(level).motor_lengths(poses)
        band_error = np.abs(lengths - reference_lengths)
        reached = full.forward(lengths, guess=poses)
        ok = np.asarray(reached.converged)
        dp = np.linalg.norm(reached.pose[ok, :3] - poses[ok, :3], axis=-1)
        R_err = np.swapaxes(matrix_from_angles(poses[ok, 3:]), -1, -2) @ matrix_from_angles(reached.pose[ok, 3:])
        cos_angle = np.clip((np.trace(R_err, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
        # arccos loses precision near 1; the skew part gives small angles accurately.
        skew = np.stack([R_err[:, 2, 1] - R_err[:, 1, 2], R_err[:, 0, 2] - R_err[:, 2, 0],
                         R_err[:, 1, 0] - R_err[:, 0, 1]], axis=-1)
        angle = np.arctan2(np.linalg.norm(skew, axis=-1) / 2.0, cos_angle)
        out.append(LevelComparison(
            level=level,
            band_error_max=float(band_error.max()),
            band_error_rms=float(np.sqrt(np.mean(band_error**2))),
            position_error_max=float(dp.max()) if dp.size else float("nan"),
            position_error_rms=float(np.sqrt(np.mean(dp**2))) if dp.size else float("nan"),
            orientation_error_max=float(angle.max()) if angle.size else float("nan"),
            unsolved=int((~ok).sum()),
        ))
    return out
