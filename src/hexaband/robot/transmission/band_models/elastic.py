"""The ``elastic`` level's kernel: the full model with each band stretched by its static tension.

A band pulls with f = (E·A / l_f)·G while its stretch G > 0 (the band on the drum held by friction,
as the twin's plant models it); at rest at a pose the tensions are the statics of the pose, so each
band is wound until G(θ) = ε_i·l_f(θ), ε_i = f_i / (E·A)_i: one more Newton per band on top of the
full model (``full.solve_drum_angle`` with ε_i), the tensions from the full model's band directions.
The kernel's Jacobian is dm/dx = r_nom·Φ_x / Φ_θ without the tension gradient;
``jacobian_kernel`` adds it by central differences of the statics (step ``TENSION_STEP``). The
derivation and its figures: docs/model.md, "The elastic level".
"""

from __future__ import annotations

import math

import numpy as np

from ...jit import njit
from ... import kernels as K
from ...statics import static_tensions_into
from . import full

__all__ = ["evaluate_into", "jacobian_kernel", "TENSION_STEP"]

TENSION_STEP = 1e-5   # m and rad: central-difference step of the tension gradient in ``jacobian_kernel``


@njit(cache=True, fastmath=False)
def _stretched_band(pose, R, g, i, grad, aux):
    """Band i of a full-level evaluation in aux, re-solved with the stretch of the tension in
    aux[AUX_TENSION]; returns the motor length (m), the first Jacobian term into grad."""
    base, hinge, drum_c, plat, r_nom, M = g[0], g[2], g[4], g[1], g[8][i], g[9][i]
    strain = aux[K.AUX_TENSION] / g[10][i]
    p = aux[K.AUX_JOINT:K.AUX_JOINT + 3]
    theta = full.solve_drum_angle(p, g, i, aux[K.AUX_DRUM_ANGLE], strain, aux)
    if not math.isfinite(theta):
        return K.invalid_band(grad, aux)
    free = aux[K.AUX_FREE_LENGTH]
    aux[K.AUX_STRETCH] = strain * free
    # v = (1 − ε)·u − ε·(T − C)/l_f, C = b + c_u·h + c_v·e the drum centre in the seat plane.
    along, rho, e0, e1, e2 = K._seat_plane(p, g, i, aux)
    cu, cv = drum_c[i, 0], drum_c[i, 1]
    scale = strain / free
    u = aux[K.AUX_DIRECTION:K.AUX_DIRECTION + 3]
    T = aux[K.AUX_DEPARTURE:K.AUX_DEPARTURE + 3]
    v0 = (1.0 - strain) * u[0] - scale * (T[0] - base[i, 0] - cu * hinge[i, 0] - cv * e0)
    v1 = (1.0 - strain) * u[1] - scale * (T[1] - base[i, 1] - cu * hinge[i, 1] - cv * e1)
    v2 = (1.0 - strain) * u[2] - scale * (T[2] - base[i, 2] - cu * hinge[i, 2] - cv * e2)
    k = r_nom / full.drum_slope(g, i, strain, aux)
    rx = R[0, 0] * plat[i, 0] + R[0, 1] * plat[i, 1] + R[0, 2] * plat[i, 2]
    ry = R[1, 0] * plat[i, 0] + R[1, 1] * plat[i, 1] + R[1, 2] * plat[i, 2]
    rz = R[2, 0] * plat[i, 0] + R[2, 1] * plat[i, 1] + R[2, 2] * plat[i, 2]
    grad[0], grad[1], grad[2] = k * v0, k * v1, k * v2
    grad[3] = k * (ry * v2 - rz * v1)
    grad[4] = k * (rz * v0 - rx * v2)
    grad[5] = k * (rx * v1 - ry * v0)
    return M - r_nom * theta


@njit(cache=True, fastmath=False)
def _tensions(pose, g, aux):
    """Static tensions at the pose from the full-level band state in aux, into aux[:, AUX_TENSION]."""
    return static_tensions_into(pose, aux[:, K.AUX_DIRECTION:K.AUX_DIRECTION + 3], aux[:, K.AUX_JOINT:K.AUX_JOINT + 3],
                                g[11], aux[:, K.AUX_WORK:K.AUX_WORK + 7], aux[:, K.AUX_TENSION])


@njit(cache=True, fastmath=False)
def evaluate_into(pose, R, g, values, J, aux, details):
    """All six bands at a pose whose rotation R (3, 3) is filled: values (6,), J (6, 6) (first term),
    aux (6, AUX_SIZE) with the tensions and stretches. NaN where the statics is singular."""
    full.evaluate_into(pose, R, g, values, J, aux, details)
    if not _tensions(pose, g, aux):
        for i in range(6):
            values[i] = K.invalid_band(J[i], aux[i])
        return
    for i in range(6):
        values[i] = _stretched_band(pose, R, g, i, J[i], aux[i])


@njit(cache=True)
def jacobian_kernel(poses, g, J):
    """The elastic level's full Jacobian (n, 6, 6) at poses (n, 6): the kernel's term plus
    −(r_nom/Φ_θ)·(l_f/EA)·∂f/∂x, ∂f/∂x by central differences of the statics (``TENSION_STEP``)."""
    R = np.empty((3, 3))
    values = np.empty(6)
    aux = np.empty((6, K.AUX_SIZE))
    scratch = np.empty((6, K.AUX_SIZE))
    J_scratch = np.empty((6, 6))
    moved = np.empty(6)
    R_old = np.empty((3, 3))
    step = np.zeros(6)
    plus = np.empty(6)
    for n in range(poses.shape[0]):
        pose = poses[n]
        K.rotation_into(pose[3], pose[4], pose[5], R)
        evaluate_into(pose, R, g, values, J[n], aux, False)
        for k in range(6):
            for side in range(2):
                step[k] = TENSION_STEP if side == 0 else -TENSION_STEP
                K.move_pose_into(pose, step, 1.0, moved, R_old, R)
                K.rotation_into(moved[3], moved[4], moved[5], R)
                full.evaluate_into(moved, R, g, values, J_scratch, scratch, False)
                _tensions(moved, g, scratch)
                for i in range(6):
                    if side == 0:
                        plus[i] = scratch[i, K.AUX_TENSION]
                    else:
                        df = (plus[i] - scratch[i, K.AUX_TENSION]) / (2.0 * TENSION_STEP)
                        strain = aux[i, K.AUX_TENSION] / g[10][i]
                        J[n, i, k] -= (g[8][i] / full.drum_slope(g, i, strain, aux[i])
                                       * aux[i, K.AUX_FREE_LENGTH] / g[10][i] * df)
            step[k] = 0.0
