"""One entry to the level kernels for numba code, and the batch loops over poses.

``evaluate_into(pose, R, g, level, values, J, aux)`` evaluates the level with kernel id ``level``
(``kernels.LEVEL_*``) at one pose: it fills R (3, 3) from the pose's angles, then the level's own
kernel (one module per level) fills the motor lengths values (6,), their twist Jacobian J (6, 6) and
the per-band details aux (6, ``kernels.AUX_SIZE``). numba has no table of functions that it can
cache, so the id picks the kernel here, in one place; a new level is one more branch.

``transmission_kernel_along`` evaluates poses that are consecutive samples of a trajectory: the
full level's per-band Newton starts from the drum angle extrapolated from the two samples before
(θ ≈ 2·θ[k−1] − θ[k−2]), a second-order guess from which one or two steps reach the tolerance,
instead of the winding model's guess, which needs three or four. The root is the same (the stretch
equation has one), so the results equal the cold solve's to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from ..jit import ROUNDING_FASTMATH, njit, prange
from numpy.typing import NDArray

from .. import kernels as K
from .band_models import elastic, full, ideal, winding

__all__ = ["evaluate_into", "level_into", "transmission_kernel", "transmission_kernel_along", "along_step",
           "evaluate"]


@njit(cache=True, inline="always")
def level_into(pose, R, g, level, values, J, aux, details):
    """The level's kernel at a pose whose rotation R is filled; without ``details`` the straight-band
    levels skip the seat's hinge angle (a Newton step of forward kinematics needs only values and J)."""
    if level == K.LEVEL_IDEAL:
        ideal.evaluate_into(pose, R, g, values, J, aux, details)
    elif level == K.LEVEL_WINDING:
        winding.evaluate_into(pose, R, g, values, J, aux, details)
    elif level == K.LEVEL_FULL:
        full.evaluate_into(pose, R, g, values, J, aux, details)
    else:
        elastic.evaluate_into(pose, R, g, values, J, aux, details)


@njit(cache=True, error_model="numpy", fastmath=False)
def evaluate_into(pose, R, g, level, values, J, aux):
    """All six bands at one pose under a level, every detail: R (3, 3) out, values (6,), J (6, 6), aux."""
    K.rotation_into(pose[3], pose[4], pose[5], R)
    level_into(pose, R, g, level, values, J, aux, True)


# Below this many poses a batch runs in the calling thread: a parallel region costs more than the work
# (thread hand-over, and on a busy machine a wait for the other core), in wall and in CPU time.
PARALLEL_MIN_POSES = 256


@njit(cache=True, error_model="numpy", fastmath=False)
def evaluate_range(poses, g, level, values, J, aux, start, stop):
    """``evaluate_into`` for poses[start:stop], in this thread (one rotation matrix for the range)."""
    R = np.empty((3, 3))
    for k in range(start, stop):
        evaluate_into(poses[k], R, g, level, values[k], J[min(k, J.shape[0] - 1)], aux[k])


@njit(cache=True, parallel=True, error_model="numpy")
def transmission_kernel(poses, g, level, values, J, aux):
    """Motor lengths (N,6), their Jacobians (N,6,6) and band details (N,6,AUX_SIZE) for each pose, on
    every core (chunks of poses, one rotation matrix per chunk)."""
    n = poses.shape[0]
    chunks = min(n, 64)
    for c in prange(chunks):
        evaluate_range(poses, g, level, values, J, aux, c * n // chunks, (c + 1) * n // chunks)


@njit(cache=True, error_model="numpy")
def transmission_kernel_along(poses, g, level, values, J, aux):
    """``transmission_kernel`` for poses (N, 6) that follow one another along a trajectory: the full
    level's Newton warm-starts from the previous samples' drum angles (other levels: as
    ``transmission_kernel``, the winding and ideal levels have no iteration to warm-start). One
    thread: each sample needs the one before, and a trajectory of a few thousand samples costs less
    CPU time in one chain than in parallel chunks with their thread start-up and cold starts."""
    if level != K.LEVEL_FULL:
        evaluate_range(poses, g, level, values, J, aux, 0, poses.shape[0])
        return
    _full_along(poses, g, values, J, aux, np.empty((3, 3)), np.empty(6))


@njit(cache=True, inline="always")
def along_step(pose, g, R, guesses, k, before, before2, values, J, aux):
    """Sample k of a trajectory under the full level, warm-started: each band's Newton from the drum
    angle extrapolated from the two samples before (their details before, before2 (6, AUX_SIZE)),
    2·θ[k−1] − θ[k−2] (sample 1: θ[0]; sample 0 cold); values (6,), J (6, 6) and aux (6, AUX_SIZE)
    out, R (3, 3) and guesses (6,) scratch."""
    for i in range(6):
        if k >= 2:
            guesses[i] = 2.0 * before[i, K.AUX_DRUM_ANGLE] - before2[i, K.AUX_DRUM_ANGLE]
        elif k == 1:
            guesses[i] = before[i, K.AUX_DRUM_ANGLE]
        else:
            guesses[i] = math.nan
    K.rotation_into(pose[3], pose[4], pose[5], R)
    full.evaluate_from(pose, R, g, guesses, values, J, aux)


# Compiled without numba's reference counting: the loop allocates nothing (R and the guesses come
# in), and the count updates of the views and of the geometry tuple's arrays handed to the inlined
# band kernels cost half of its time (2.1 → 1.1 µs per pose, measured side by side).
@njit(cache=True, error_model="numpy", _nrt=False, fastmath=ROUNDING_FASTMATH)
def _full_along(poses, g, values, J, aux, R, guesses):
    """The full level of ``transmission_kernel_along``; R (3, 3) and guesses (6,) are scratch."""
    for k in range(poses.shape[0]):
        along_step(poses[k], g, R, guesses, k, aux[max(k - 1, 0)], aux[max(k - 2, 0)], values[k],
                   J[min(k, J.shape[0] - 1)], aux[k])


def evaluate(g: tuple, level: int, poses: NDArray[np.float64], along: bool = False, jacobian: bool = True
             ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64]]:
    """Motor lengths (..., 6), Jacobians (..., 6, 6) and details (..., 6, AUX_SIZE) at poses (..., 6)
    for a kernel geometry ``g`` (``Robot.kernel_geometry()``) and a level id. ``along``: the poses,
    in C order, are consecutive samples of a trajectory (``transmission_kernel_along``).
    ``jacobian=False``: None for the Jacobians, which the kernels then write into one scratch row
    (a check along a long trajectory that reads only lengths and details keeps 288 bytes per
    sample off the heap)."""
    flat = np.ascontiguousarray(poses.reshape(-1, 6), dtype=np.float64)
    n = flat.shape[0]
    values = np.empty((n, 6))
    J = np.empty((n if jacobian else 1, 6, 6))
    aux = np.empty((n, 6, K.AUX_SIZE))
    if along:
        transmission_kernel_along(flat, g, level, values, J, aux)
    elif n < PARALLEL_MIN_POSES:
        evaluate_range(flat, g, level, values, J, aux, 0, n)
    else:
        transmission_kernel(flat, g, level, values, J, aux)
    shape = poses.shape[:-1]
    return (values.reshape(shape + (6,)), J.reshape(shape + (6, 6)) if jacobian else None,
            aux.reshape(shape + (6, K.AUX_SIZE)))
