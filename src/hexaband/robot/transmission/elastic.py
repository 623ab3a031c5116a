"""The ``elastic`` level's transmission: its name, kernel id, ACSPL+ text and the Jacobian with the
tension gradient (the kernel and the model's notes: ``band_models.elastic``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import kernels as K
from ..arrays import as_batch
from ..statics import PLATFORM_COM, PLATFORM_GRAVITY, PLATFORM_LENGTH, PLATFORM_MASS, SINGULAR_PIVOT_RATIO, pack_platform
from . import full
from .band_models.elastic import jacobian_kernel
from .contract import Transmission
from .text import num

__all__ = ["Elastic"]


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
