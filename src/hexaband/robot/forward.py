"""Newton–Raphson forward kinematics over any transmission level, without allocation in the loop.

The step solves J·[δt; δφ] = −e with the angular columns scaled by a length (m), applies δφ as a
rotation R ← exp([δφ]×)·R (the iterate is the position and R; Euler angles, within π of the guess,
are read back once at the end), and halves it until the residual norm falls (at most 10 times). A pivot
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

__all__ = ["forward_into", "forward_single", "forward_kernel", "pack_geometry", "WORK_SIZE", "SETTINGS_SIZE"]

# Work array layout (float64): R (3×3), accepted R (3×3), values (6), J (6×6), aux (6×AUX_SIZE),
# augmented system (6×7), residual e (6), pose (6), trial pose (6).
_R = 0
_R_POSE = _R + 9
_VALUES = _R_POSE + 9
_J = _VALUES + 6
_AUX = _J + 36
_SYSTEM = _AUX + 6 * K.AUX_SIZE
_E = _SYSTEM + 42
_POSE = _E + 6
_TRIAL = _POSE + 6
WORK_SIZE = _TRIAL + 6
SETTINGS_SIZE = 4
LINE_SEARCH_HALVINGS = 10


@njit(cache=True, inline="always")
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


@njit(cache=True, error_model="numpy")
def forward_into(target, guess, g, level, settings, work, pose_out):
    """Pose (m, rad) into pose_out (6,) whose motor lengths under ``level`` are target (6,) (m).

    Returns (converged, iterations, final max |e| in m); pose_out is NaN unless converged.
    """
    length_scale, tol, max_iter, pivot_min = settings[0], settings[1], int(settings[2]), settings[3]
    R = work[_R:_R_POSE].reshape((3, 3))
    R_pose = work[_R_POSE:_VALUES].reshape((3, 3))
    values = work[_VALUES:_J]
    J = work[_J:_AUX].reshape((6, 6))
    aux = work[_AUX:_SYSTEM].reshape((6, K.AUX_SIZE))
    M = work[_SYSTEM:_E].reshape((6, 7))
    e = work[_E:_POSE]
    pose = work[_POSE:_TRIAL]
    trial = work[_TRIAL:WORK_SIZE]
    # The iterate is (t, R): the rigid levels read only the position and R, so the Euler angles are
    # read back once at the end; the elastic level's statics needs them at every trial.
    angles_needed = level == K.LEVEL_ELASTIC
    for c in range(6):
        pose[c] = guess[c]
        trial[c] = guess[c]
    K.rotation_into(pose[3], pose[4], pose[5], R_pose)
    level_into(pose, R_pose, g, level, values, J, aux, False)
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
            for c in range(3):
                trial[c] = pose[c] + alpha * step[c]
            K.rotate_into(R_pose, step, alpha, R)
            if angles_needed:
                K.angles_into(R, pose[3], pose[5], trial[3:6])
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
        for r in range(3):
            for c in range(3):
                R_pose[r, c] = R[r, c]
        norm, worst = _residual(target, values, e)
    if ok:
        for c in range(6):
            pose_out[c] = pose[c]
        if it > 0 and not angles_needed:
            # Without a step the guess comes back bit for bit; after one, the angles of the final R.
            K.angles_into(R_pose, pose[3], pose[5], pose_out[3:6])
    else:
        for c in range(6):
            pose_out[c] = math.nan
    return ok, it, worst if math.isfinite(worst) else math.inf


def pack_geometry(g: tuple, settings: np.ndarray) -> np.ndarray:
    """The kernel geometry tuple and the settings in one flat float64 array, for ``forward_single``:
    one argument to hand over from Python instead of a tuple of twelve arrays."""
    return np.concatenate([np.ravel(a) for a in g] + [settings]).astype(np.float64)


@njit(cache=True, inline="always")
def _unpack(packed):
    """Views of ``pack_geometry``'s array: the geometry tuple and the settings (no copy)."""
    o = 0
    base = packed[o:o + 18].reshape((6, 3))
    o += 18
    plat = packed[o:o + 18].reshape((6, 3))
    o += 18
    hinge = packed[o:o + 18].reshape((6, 3))
    o += 18
    sref = packed[o:o + 18].reshape((6, 3))
    o += 18
    drum = packed[o:o + 12].reshape((6, 2))
    o += 12
    r0, t, L, r_nom, M, ea = (packed[o:o + 6], packed[o + 6:o + 12], packed[o + 12:o + 18], packed[o + 18:o + 24],
                              packed[o + 24:o + 30], packed[o + 30:o + 36])
    o += 36
    platform = packed[o:packed.shape[0] - SETTINGS_SIZE]
    return (base, plat, hinge, sref, drum, r0, t, L, r_nom, M, ea, platform), packed[packed.shape[0] - SETTINGS_SIZE:]


@njit(cache=True, error_model="numpy")
def forward_single(target, guess, level, packed, work, pose_out):
    """``forward_into`` for one item with the geometry and settings packed (``pack_geometry``).

    Returns (status, iterations, final max |e|): status 1 converged, 0 not, −1 when target or guess
    holds a non-finite value (nothing solved; the caller reports it).
    """
    for c in range(6):
        if not (math.isfinite(target[c]) and math.isfinite(guess[c])):
            return -1, 0, math.inf
    g, settings = _unpack(packed)
    ok, it, worst = forward_into(target, guess, g, level, settings, work, pose_out)
    return (1 if ok else 0), it, worst


@njit(cache=True, parallel=True, error_model="numpy")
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
