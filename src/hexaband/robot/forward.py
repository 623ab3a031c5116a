"""Newton–Raphson forward kinematics over any transmission level, without allocation in the loop.

The step solves J·[δt; δφ] = −e with the angular columns scaled by a length (m), applies δφ as a
rotation R ← exp([δφ]×)·R, and halves it until the residual norm falls (at most 10 times). A pivot
ratio below ``pivot_min`` is a singular configuration: the item stops unconverged. Once max |e| ≤ tol
one polishing step follows (quadratic convergence takes the pose error from ~cond·tol down to
rounding). Unconverged items get NaN poses; iterations and the final max |e| (m) are reported.

``forward_into`` solves one item in a caller's work array (``WORK_SIZE`` floats, laid out below), so
that a single warm-started call from Python (``Robot.forward`` on one pose) costs one small numba
call; ``forward_kernel`` runs a batch on every core (numba ``prange`` over chunks, one work array
per chunk). Settings travel as one array: [length_scale (m), tol (m), max_iter, pivot_min].
"""

from __future__ import annotations

import math

import numpy as np
from .jit import njit, prange

from . import kernels as K
from .transmission.kernel import level_into

__all__ = ["forward_into", "forward_kernel", "WORK_SIZE", "SETTINGS_SIZE"]

# Work array layout (float64): R (3×3), values (6), J (6×6), aux (6×AUX_SIZE), augmented system (6×7),
# residual e (6), pose (6), trial pose (6).
_R = 0
_VALUES = _R + 9
_J = _VALUES + 6
_AUX = _J + 36
_SYSTEM = _AUX + 6 * K.AUX_SIZE
_E = _SYSTEM + 42
_POSE = _E + 6
_TRIAL = _POSE + 6
WORK_SIZE = _TRIAL + 6
SETTINGS_SIZE = 4
LINE_SEARCH_HALVINGS = 10


@njit(cache=True)
def _residual(target, values, e):
    """e = values − target; returns (Σe², max |e|)."""
    norm = 0.0
    worst = 0.0
    for i in range(6):
        d = values[i] - target[i]
        e[i] = d
        norm += d * d
        worst = max(worst, abs(d))
    return norm, worst


@njit(cache=True)
def forward_into(target, guess, g, level, settings, work, pose_out):
    """Pose (m, rad) into pose_out (6,) whose motor lengths under ``level`` are target (6,) (m).

    Returns (converged, iterations, final max |e| in m); pose_out is NaN unless converged.
    """
    length_scale, tol, max_iter, pivot_min = settings[0], settings[1], int(settings[2]), settings[3]
    R = work[_R:_VALUES].reshape((3, 3))
    values = work[_VALUES:_J]
    J = work[_J:_AUX].reshape((6, 6))
    aux = work[_AUX:_SYSTEM].reshape((6, K.AUX_SIZE))
    M = work[_SYSTEM:_E].reshape((6, 7))
    e = work[_E:_POSE]
    pose = work[_POSE:_TRIAL]
    trial = work[_TRIAL:WORK_SIZE]
    for c in range(6):
        pose[c] = guess[c]
    K.rotation_into(pose[3], pose[4], pose[5], R)
    level_into(pose, R, g, level, values, J, aux, False)
    norm, worst = _residual(target, values, e)
    ok = False
    polished = False
    it = 0
    inv_scale = 1.0 / length_scale
    while math.isfinite(norm):
        if worst <= tol:
            ok = True
            if polished or worst < 1e-14:
                break
            polished = True
        if it >= max_iter:
            break
        for i in range(6):
            M[i, 0], M[i, 1], M[i, 2] = J[i, 0], J[i, 1], J[i, 2]
            M[i, 3], M[i, 4], M[i, 5] = J[i, 3] * inv_scale, J[i, 4] * inv_scale, J[i, 5] * inv_scale
            M[i, 6] = -e[i]
        if K.solve6_inplace(M) < pivot_min:
            break
        # The step sits in column 6; its angular part goes back to rad.
        for c in range(3, 6):
            M[c, 6] *= inv_scale
        step = M[:, 6]
        it += 1
        alpha = 1.0
        accepted = False
        for _ in range(LINE_SEARCH_HALVINGS + 1):
            K.move_pose_into(pose, step, alpha, trial)
            K.rotation_into(trial[3], trial[4], trial[5], R)
            level_into(trial, R, g, level, values, J, aux, False)
            tnorm = 0.0
            for i in range(6):
                d = values[i] - target[i]
                tnorm += d * d
            if tnorm < norm:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            break   # converged items keep ok; others stop unconverged
        for c in range(6):
            pose[c] = trial[c]
        norm, worst = _residual(target, values, e)
    for c in range(6):
        pose_out[c] = pose[c] if ok else math.nan
    return ok, it, worst if math.isfinite(worst) else math.inf


@njit(cache=True, parallel=True)
def forward_kernel(targets, guesses, g, level, settings, poses_out, converged, iterations, residuals):
    """``forward_into`` for each row of targets (n, 6) from guesses (n, 6), on every core."""
    n = targets.shape[0]
    chunks = min(n, 64)
    for c in prange(chunks):
        work = np.empty(WORK_SIZE)
        for k in range(c * n // chunks, (c + 1) * n // chunks):
            ok, it, worst = forward_into(targets[k], guesses[k], g, level, settings, work, poses_out[k])
            converged[k] = ok
            iterations[k] = it
            residuals[k] = worst
