"""Platform dynamics at rest for the acceleration range: band tensions under acceleration and the
damped modes of the platform on its bands.

Coordinates are twists at the platform frame's origin in the base frame: [v; ω] (m/s, rad/s) and
accelerations [a; α] (m/s², rad/s²). Velocity terms (centripetal, gyroscopic) are left out: the
figures hold for a platform starting from rest, where a move's peak acceleration comes before much
speed builds up (``hexaband.motion.dynamics.band_tensions`` keeps them, along a trajectory).

Tensions: the one solver, ``hexaband.robot.statics``, at rest (ω = 0). It is linear in the
acceleration: f = f0 − s·g_d for an acceleration s along a unit direction d, g_d the inertial part
of a unit acceleration with the sign turned.

Modes: the stiffness and mass of ``hexaband.analysis.stiffness`` with the drums held (``drive="brake"``:
K = Jᵀ·diag(E·A/l_f)·J plus the tension stiffness, M the platform's inertia), which matches the
twin's first frequencies (its position loop is stiff against the bands); the damping ratios come from
the bands' axial damping c_i (``band_damping``, N·s/m): ζ_k = φ_kᵀ·Jᵀ·diag(c)·J·φ_k / (2·ω_k). That is
the light, conservative end: the twin's servo adds damping on top.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InputError
from ...robot.arrays import as_batch
from ...robot.model import Robot
from ...robot.statics import band_tensions
from ..stiffness.matrices import elastic_stiffness, linearise_bands, modes_at, platform_mass_matrix

__all__ = ["PlatformModes", "acceleration_gain", "platform_modes"]


def acceleration_gain(robot: Robot, poses: ArrayLike, directions: ArrayLike
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Static tensions f0 (..., 6) N and their drop per unit acceleration along each direction.

    ``f(s) = f0 − s·g`` for an acceleration s·d (d a unit twist-acceleration direction, s in m/s² for
    translations, rad/s² for rotations).

    Parameters
    ----------
    poses : array-like (..., 6)
        m and rad.
    directions : array-like (k, 6)

    Returns
    -------
    f0 : ndarray (..., 6)
        N, gravity alone (NaN where the bands cannot balance it).
    g : ndarray (..., k, 6)
        N per m/s² (or per rad/s²).
    """
    poses = as_batch(poses, "poses", unit="m and rad")
    d = np.asarray(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 6 or not np.all(np.isfinite(d)):
        raise InputError(f"directions: shape {d.shape}; give finite (k, 6) acceleration directions")
    state = robot.transmission("full").bands(poses)
    lead = poses.shape[:-1]
    f0 = band_tensions(robot, poses, state.direction, state.joint)
    # The drop per unit acceleration is the inertial part alone (gravity scale 0) with the sign turned.
    g = -band_tensions(robot, np.broadcast_to(poses[..., None, :], lead + d.shape),
                       state.direction[..., None, :, :], state.joint[..., None, :, :],
                       np.broadcast_to(d, lead + d.shape), gravity_scale=0.0)
    return f0, g


@dataclass(frozen=True)
class PlatformModes:
    """Damped modes of the platform on its bands at one pose.

    Attributes
    ----------
    frequencies_hz : ndarray (6,)
        Undamped natural frequencies, ascending.
    damping : ndarray (6,)
        Modal damping ratios.
    shapes : ndarray (6, 6)
        Columns are mass-normalised mode shapes (twists, Φᵀ·M·Φ = I).
    mass : ndarray (6, 6)
        The mass matrix M.
    """

    frequencies_hz: NDArray[np.float64]
    damping: NDArray[np.float64]
    shapes: NDArray[np.float64]
    mass: NDArray[np.float64]


def platform_modes(robot: Robot, pose: ArrayLike) -> PlatformModes:
    """Frequencies, damping ratios and shapes at one pose (drums held; see the module notes)."""
    pose = as_batch(pose, "pose", unit="m and rad")
    if pose.shape != (6,):
        raise InputError(f"pose: shape {pose.shape}; give one pose of 6 values")
    modes = modes_at(robot, pose, drive="brake")
    if not np.all(np.isfinite(modes.frequencies_hz)) or np.any(modes.frequencies_hz <= 0):
        raise InputError(f"pose {pose.tolist()}: the platform has no stable modes there "
                         f"(frequencies {modes.frequencies_hz.tolist()} Hz)")
    bands = linearise_bands(robot, pose)
    damping = np.array([b.band_damping for b in robot.config.bands])
    C = elastic_stiffness(bands.jacobian, damping)
    omega = 2 * np.pi * modes.frequencies_hz
    zeta = np.einsum("ik,ij,jk->k", modes.shapes, C, modes.shapes) / (2.0 * omega)
    return PlatformModes(modes.frequencies_hz, np.clip(zeta, 0.0, 0.99), modes.shapes,
                         platform_mass_matrix(robot, pose))
