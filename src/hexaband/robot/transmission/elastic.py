"""The ``elastic`` level: the full model with each band stretched by its static tension.

A steel band pulls with f = (E·A / l_f)·G while its stretch G > 0, l_f the free length from the
departure point to the ball joint: the band on the drum is held by friction and does not stretch,
exactly as the twin's plant (``hexaband.sim.plant.band_forces``) models it. At rest at a pose the
tensions are the statics of the pose (``hexaband.robot.statics``: weight, payload, centre of mass),
so the band must be wound until its geometric length exceeds its unstretched length by

    G(θ) = ε_i·l_f(θ),    ε_i = f_i / (E·A)_i,

one more Newton per band on top of the full model (``full.solve_drum_angle`` with ε_i). On the
packaged robot the stretch is ≈ 10 µm per band and differs from band to band and pose to pose: the
full level, which takes G = 0, leaves the platform that far off its command.

The tensions come from the full model's band directions at the pose; the elastic drum angles move the
departure points by nanometres, which changes the tensions by parts in 10⁸ (below 1e-13 m of stretch).

Jacobian. m = M − r_nom·θ with Φ(θ, x) = G − ε·l_f = 0, so dm/dx = r_nom·Φ_x / Φ_θ and

    Φ_x = [v; (R·p) × v] − (l_f / EA)·∂f/∂x,    v = (1 − ε)·u − ε·(T − C)/l_f,

using ∂G/∂p = u and ∂l_f/∂p = (p − C)/l_f = u + (T − C)/l_f (C the drum centre, T the departure
point). The kernel (and forward kinematics) uses the first term; ``Elastic.jacobian`` adds the
tension gradient ∂f/∂x, a term of relative size ≈ 1e-4, by central differences of the statics
(step 1e-5 m or rad: truncation and rounding both below 1e-15 m/m after the factor l_f/EA ≈ 1e-6 m/N).
"""

from __future__ import annotations

import math

import numpy as np
from ..jit import njit
from numpy.typing import ArrayLike, NDArray

from .. import kernels as K
from ..arrays import as_batch
from ..statics import (PLATFORM_COM, PLATFORM_GRAVITY, PLATFORM_LENGTH, PLATFORM_MASS, SINGULAR_PIVOT_RATIO,
                       pack_platform, static_tensions_into)
from . import full
from .contract import Transmission
from .text import num

__all__ = ["Elastic", "evaluate_into", "jacobian_kernel", "TENSION_STEP"]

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


class Elastic(Transmission):
    """Full model with each band shortened by its stretch f·l_f/EA under the static tensions of the pose."""

    name = "elastic"
    level_id = K.LEVEL_ELASTIC
    acspl_note = "elastic: the full model with each band stretched by its static tension"

    # ----- ACSPL+ text: the full level's per band, then the statics and the stretched Newton ---------
    # The same arithmetic in the same order as ``evaluate_into``: the full level's geometry of each
    # band, the tensions by ``solve6_inplace`` on the system of ``statics._solve`` at rest, then
    # ``full.solve_drum_angle`` with ε = f/EA from the full level's drum angle.
    def _full(self) -> full.Full:
        return full.Full(self.robot)

    def acspl_names(self, axis: int) -> list[str]:
        extra = ("DQ{}", "AQ{}", "UX{}", "UY{}", "UZ{}", "FT{}", "EP{}", "SE{}")
        return self._full().acspl_names(axis) + [n.format(axis) for n in extra]

    def acspl_declarations(self) -> list[str]:
        return self._full().acspl_declarations() + [
            "! Elastic level: DQ_ AQ_ the joint from the drum centre (m, rad), UX_ UY_ UZ_ band direction at the",
            "! full level (base frame), FT_ static tension (N), EP_ strain f/EA, SE_ stretch (m), NE_ its Newton",
            "! iterations; S00..S56 the augmented 6x7 statics system, HP its pivot row; HXSING = 1 while the",
            "! statics of the pose is singular (smallest/largest pivot below "
            f"{SINGULAR_PIVOT_RATIO:g}): the motor lengths then hold."]

    def acspl_globals(self) -> list[str]:
        return self._full().acspl_globals() + [
            "GLOBAL INT " + ", ".join(f"NE{int(a)}" for a in self.robot.axes),
            "GLOBAL INT HP, HXSING"]

    def acspl_temporaries(self) -> list[str]:
        system = [f"S{r}{c}" for r in range(6) for c in range(7)]
        return self._full().acspl_temporaries() + ["IV", "FQ", "PV", "PMIN", "PMAX", "RC0", "RC1", "RC2"] + system

    def acspl_band(self, i: int) -> list[str]:
        robot = self.robot
        a = int(robot.axes[i])
        h = robot.hinge_axes[i]
        return self._full().acspl_geometry(i) + [
            "  ! Band direction u = (joint - tangent point) / FL at the full level, base frame; joint from the drum",
            f"  DQ{a} = DQ; AQ{a} = AQ",
            f"  UX{a} = (D{a}X - TU{a} * {num(h[0])} - TV{a} * W0 / HV{a}) / FL{a}",
            f"  UY{a} = (D{a}Y - TU{a} * {num(h[1])} - TV{a} * W1 / HV{a}) / FL{a}",
            f"  UZ{a} = (D{a}Z - TU{a} * {num(h[2])} - TV{a} * W2 / HV{a}) / FL{a}"]

    def acspl_after_bands(self) -> list[str]:
        # No STOP here: a BLOCK of assignments, IF and WHILE alone runs as one compiled function.
        return self._statics() + ["  IF HXSING = 0"] + ["  " + line for i in range(6) for line in self._stretched(i)] + ["  END"]

    def _statics(self) -> list[str]:
        """The static tensions FT_ (N): sum f_i [u_i; r_i x u_i / L] = [m g; (R c) x m g / L]."""
        robot = self.robot
        platform = pack_platform(robot)
        m, L = platform[PLATFORM_MASS], platform[PLATFORM_LENGTH]
        c = platform[PLATFORM_COM:PLATFORM_COM + 3]
        load = [num(m * gk) for gk in platform[PLATFORM_GRAVITY:PLATFORM_GRAVITY + 3]]   # m (g - 0) at rest
        inv = num(1.0 / L)
        out = ["  ! Statics at rest: sum f_i [u_i; r_i x u_i / L] = [m g; (R c) x m g / L], r_i = joint - t (m),",
               f"  ! m = {m!r} kg, g = {list(map(float, platform[PLATFORM_GRAVITY:PLATFORM_GRAVITY + 3]))} m/s^2, "
               f"c = {list(map(float, c))} m (platform frame), L = {L!r} m",
               "  ! Columns: bands; rows 0-2 forces, 3-5 moments about the platform origin over L"]
        for i in range(6):
            a = int(robot.axes[i])
            b = robot.base_joints[i]
            out += [f"  W0 = D{a}X + {num(b[0])} - PX; W1 = D{a}Y + {num(b[1])} - PY; W2 = D{a}Z + {num(b[2])} - PZ",
                    f"  S0{i} = UX{a}; S1{i} = UY{a}; S2{i} = UZ{a}",
                    f"  S3{i} = (W1 * UZ{a} - W2 * UY{a}) * {inv}; S4{i} = (W2 * UX{a} - W0 * UZ{a}) * {inv}; "
                    f"S5{i} = (W0 * UY{a} - W1 * UX{a}) * {inv}"]
        out += [f"  RC{r} = {' + '.join(f'C{r}{k} * {num(c[k])}' for k in range(3))}" for r in range(3)]
        out += [f"  S06 = {load[0]}; S16 = {load[1]}; S26 = {load[2]}",
                f"  S36 = (RC1 * {load[2]} - RC2 * {load[1]}) * {inv}",
                f"  S46 = (RC2 * {load[0]} - RC0 * {load[2]}) * {inv}",
                f"  S56 = (RC0 * {load[1]} - RC1 * {load[0]}) * {inv}",
                "  ! Gaussian elimination with partial pivoting, written out on the scalars Src (row r, column c):",
                "  ! pivot row HP = the first row of largest |S| in the column, swapped with row k (a zero pivot is",
                "  ! a math error)"]
        for k in range(6):
            out.append(f"  HP = {k}; PV = ABS(S{k}{k})" + "".join(
                f"; IF ABS(S{r}{k}) > PV; HP = {r}; PV = ABS(S{r}{k}); END" for r in range(k + 1, 6)))
            for r in range(k + 1, 6):
                out.append(f"  IF HP = {r}" + "".join(f"; W0 = S{k}{j}; S{k}{j} = S{r}{j}; S{r}{j} = W0"
                                                      for j in range(k, 7)) + "; END")
            bounds = "PMIN = PV; PMAX = PV" if k == 0 else "PMIN = MIN(PMIN, PV); PMAX = MAX(PMAX, PV)"
            out.append(f"  {bounds}; IV = 1 / S{k}{k}")
            for r in range(k + 1, 6):
                out.append(f"  FQ = S{r}{k} * IV" + "".join(f"; S{r}{j} = S{r}{j} - FQ * S{k}{j}"
                                                            for j in range(k + 1, 7)))
        out += ["  ! A singular statics (the rule of robot/statics.py) holds the motor lengths and sets HXSING",
                f"  IF PMIN < {num(SINGULAR_PIVOT_RATIO)} * PMAX; HXSING = 1; ELSE; HXSING = 0; END"]
        for r in range(5, -1, -1):
            terms = "".join(f" - S{r}{j} * S{j}6" for j in range(r + 1, 6))
            out.append(f"  S{r}6 = (S{r}6{terms}) / S{r}{r}")
        out.append("  " + "; ".join(f"FT{int(a)} = S{i}6" for i, a in enumerate(robot.axes)))
        return out

    def _stretched(self, i: int) -> list[str]:
        """Band i wound in by its stretch: Newton on G = EP·FL from the full level's drum angle."""
        robot = self.robot
        a = int(robot.axes[i])
        return [f"  ! Band {i + 1} (axis {a}): strain EP = f / EA, EA = {float(robot.stiffness_ea[i])!r} N; Newton on "
                "G(theta) = EP*FL from the full level's angle",
                f"  EP{a} = FT{a} / {num(robot.stiffness_ea[i])}; DQ = DQ{a}; AQ = AQ{a}",
                ] + self._full().acspl_newton(i, f"NE{a}", f"EP{a}") + [
                f"  SE{a} = EP{a} * FL{a}"] + self._full().acspl_motor_length(i)

    def jacobian(self, poses: ArrayLike) -> NDArray[np.float64]:
        """d(motor length)/d[v, ω] (..., 6, 6) with the tension gradient (see the module notes)."""
        poses = as_batch(poses, "poses", unit="m and rad")
        flat = np.ascontiguousarray(poses.reshape(-1, 6))
        J = np.empty((flat.shape[0], 6, 6))
        jacobian_kernel(flat, self.robot.kernel_geometry(), J)
        return J.reshape(poses.shape[:-1] + (6, 6))
