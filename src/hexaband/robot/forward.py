"""Newton–Raphson forward kinematics over any transmission level, without allocation in the loop.

The step solves J·[δt; δφ] = −e with the angular columns scaled by a length (m), applies δφ as a
rotation R ← exp([δφ]×)·R (the iterate is the position and R; Euler angles, within π of the guess,
are read back once at the end), and halves it until the residual norm falls (at most 10 times). A pivot
ratio below ``pivot_min`` is a singular configuration: the item stops unconverged. Once max |e| ≤ tol
one polishing step follows (quadratic convergence takes the pose error from ~cond·tol down to
rounding). Unconverged items get NaN poses; iterations and the final max |e| (m) are reported.

``forward_into`` solves one item in a caller's work array (``WORK_SIZE`` floats, laid out below), so
that a single warm-started call from Python (``Robot.forward`` on one pose) costs one small numba
call (``forward_single``: five arguments, one of them the robot's geometry, settings and work array
packed together); ``forward_kernel`` runs a batch on every core (numba ``prange`` over chunks, one
work array per chunk). Settings travel as one array: [length_scale (m), tol (m), max_iter, pivot_min].
"""

from __future__ import annotations

import math

import numpy as np
from .jit import njit, prange

from . import kernels as K
from .transmission.kernel import level_into

__all__ = ["forward_into", "forward_single", "forward_range", "forward_kernel", "pack_state", "WORK_SIZE",
           "SETTINGS_SIZE"]

# Work array layout (float64). numba's reshape costs ~25 ns a call, a large part of a warm solve, so
# the matrices come from two reshapes: the trial and accepted rotations (2, 3, 3), and a (2, 6,
# AUX_SIZE) block of the augmented system (its first 7 columns: the Jacobian, which the level
# kernels write straight into it, and the right-hand side) and the band details. Then the motor
# lengths, the residual, the pose, the trial pose and the step, 6 each.
_ROTATIONS = 0
_SYSTEM = _ROTATIONS + 18
_VALUES = _SYSTEM + 12 * K.AUX_SIZE
_E = _VALUES + 6
_POSE = _E + 6
_TRIAL = _POSE + 6
_STEP = _TRIAL + 6
WORK_SIZE = _STEP + 6
assert K.AUX_SIZE >= 7, "the augmented 6×7 system lives in rows of the band details' width"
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


@njit(cache=True, inline="always")
def _evaluate(pose, R, g, level, values, J, aux):
    """Motor lengths and their Jacobian at (pose, R) under the level; the ideal level's motor length is
    the point-to-point length, which a Newton step needs without the band details."""
    if level == K.LEVEL_IDEAL:
        K.point_to_point_into(pose, R, g[0], g[1], values, J)
    else:
        level_into(pose, R, g, level, values, J, aux, False)


@njit(cache=True, error_model="numpy", fastmath=False)
def forward_into(target, guess, g, level, settings, work, pose_out):
    """Pose (m, rad) into pose_out (6,) whose motor lengths under ``level`` are target (6,) (m).

    Returns (converged, iterations, final max |e| in m); pose_out is NaN unless converged.
    """
    length_scale, tol, max_iter, pivot_min = settings[0], settings[1], int(settings[2]), settings[3]
    rotations = work[_ROTATIONS:_SYSTEM].reshape((2, 3, 3))
    R, R_pose = rotations[0], rotations[1]
    system = work[_SYSTEM:_VALUES].reshape((2, 6, K.AUX_SIZE))
    M, aux = system[0], system[1]
    values = work[_VALUES:_E]
    e = work[_E:_POSE]
    pose = work[_POSE:_TRIAL]
    trial = work[_TRIAL:_STEP]
    step = work[_STEP:WORK_SIZE]
    # The iterate is (t, R): the rigid levels read only the position and R, so the Euler angles are
    # read back once at the end; the elastic level's statics needs them at every trial.
    angles_needed = level == K.LEVEL_ELASTIC
    for c in range(6):
        pose[c] = guess[c]
        trial[c] = guess[c]
    K.rotation_into(pose[3], pose[4], pose[5], R_pose)
    _evaluate(pose, R_pose, g, level, values, M, aux)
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
        # The evaluation left the Jacobian in M's first six columns.
        for i in range(6):
            M[i, 3] *= inv_scale
            M[i, 4] *= inv_scale
            M[i, 5] *= inv_scale
            M[i, 6] = -e[i]
        if K.solve6_inplace(M) < pivot_min:
            break
        # The step, in column 6, is kept apart (the trials below overwrite M); its angular part back to rad.
        for c in range(6):
            step[c] = M[c, 6] * inv_scale if c >= 3 else M[c, 6]
        it += 1
        alpha = 1.0
        accepted = False
        for _ in range(LINE_SEARCH_HALVINGS + 1):
            for c in range(3):
                trial[c] = pose[c] + alpha * step[c]
            K.rotate_into(R_pose, step, alpha, R)
            if angles_needed:
                K.angles_into(R, pose[3], pose[5], trial[3:6])
            _evaluate(trial, R, g, level, values, M, aux)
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


def pack_state(g: tuple, settings: np.ndarray) -> np.ndarray:
    """The kernel geometry tuple, the settings and a work array in one flat float64 array, for
    ``forward_single``: one argument to hand over from Python instead of fourteen arrays. The drum
    centres (6, 2) get a third, zero column so that all five per-band point arrays form one
    (5, 6, 3) block (one reshape in ``_unpack``; the kernels read the drum centres' two columns)."""
    base, plat, hinge, sref, drum = g[:5]
    block = np.stack([base, plat, hinge, sref, np.c_[drum, np.zeros(len(drum))]])
    return np.concatenate([block.ravel()] + [np.ravel(a) for a in g[5:]] + [settings, np.zeros(WORK_SIZE)]
                          ).astype(np.float64)


@njit(cache=True, inline="always")
def _unpack(state):
    """Views of ``pack_state``'s array: the geometry tuple, the settings and the work array (no copy)."""
    points = state[:90].reshape((5, 6, 3))
    o = 90
    r0, t, L, r_nom, M, ea = (state[o:o + 6], state[o + 6:o + 12], state[o + 12:o + 18], state[o + 18:o + 24],
                              state[o + 24:o + 30], state[o + 30:o + 36])
    o += 36
    end = state.shape[0] - WORK_SIZE - SETTINGS_SIZE
    return ((points[0], points[1], points[2], points[3], points[4], r0, t, L, r_nom, M, ea, state[o:end]),
            state[end:end + SETTINGS_SIZE], state[end + SETTINGS_SIZE:])


# The solve inlined into the single-pose entry (numba inlines at its own IR level): the call into
# ``forward_into`` with the unpacked state tuple costs ~0.15 µs of a 1.2 µs warm solve. Batches keep
# the call (``forward_range``). Without JIT, ``forward_into`` is the plain function.
_forward_into_inline = njit(cache=True, error_model="numpy", inline="always")(
    getattr(forward_into, "py_func", forward_into))


# One compiled signature, given up front: a call with any other types (another dtype or layout, a
# read-only array) raises TypeError instead of compiling and caching a second specialisation, whose
# presence alone would slow every call's dispatch (numba then resolves the overload in Python).
SINGLE_SIGNATURE = "Tuple((int64, int64, float64))(float64[::1], float64[::1], int64, float64[::1], float64[::1])"


# Without numba's reference counting (nothing is allocated: the work array is in ``state``): the
# count updates of the state's views and of the geometry tuple's arrays cost a quarter of a warm
# call (2.1 → 1.6 µs, measured side by side).
@njit(SINGLE_SIGNATURE, cache=True, error_model="numpy", _nrt=False)
def forward_single(target, guess, level, state, pose_out):
    """``forward_into`` for one item, with the geometry, settings and work array packed in ``state``
    (``pack_state``): target, guess, pose_out (6,) C-contiguous float64.

    Returns (status, iterations, final max |e|): status 1 converged, 0 not, −1 when target or guess
    is not six finite values (nothing solved; the caller reports it).
    """
    if target.shape[0] != 6 or guess.shape[0] != 6:
        return -1, 0, math.inf
    for c in range(6):
        if not (math.isfinite(target[c]) and math.isfinite(guess[c])):
            return -1, 0, math.inf
    g, settings, work = _unpack(state)
    ok, it, worst = _forward_into_inline(target, guess, g, level, settings, work, pose_out)
    return (1 if ok else 0), it, worst


@njit(cache=True, error_model="numpy", fastmath=False)
def forward_range(targets, guesses, g, level, settings, poses_out, converged, iterations, residuals, start, stop):
    """``forward_into`` for rows start … stop − 1 of targets (n, 6) from guesses (n, 6), in this thread."""
    work = np.empty(WORK_SIZE)
    for k in range(start, stop):
        ok, it, worst = forward_into(targets[k], guesses[k], g, level, settings, work, poses_out[k])
        converged[k] = ok
        iterations[k] = it
        residuals[k] = worst


@njit(cache=True, parallel=True, error_model="numpy")
def forward_kernel(targets, guesses, g, level, settings, poses_out, converged, iterations, residuals):
    """``forward_range`` over all rows on every core, in chunks (one work array per chunk)."""
    n = targets.shape[0]
    chunks = min(n, 64)
    for c in prange(chunks):
        forward_range(targets, guesses, g, level, settings, poses_out, converged, iterations, residuals,
                      c * n // chunks, (c + 1) * n // chunks)
