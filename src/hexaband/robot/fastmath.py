"""sin and cos together, in arithmetic that numba (LLVM) can vectorise across a loop.

``math.sin`` and ``math.cos`` are calls into the C library, one value at a time: in a loop over poses
they stop LLVM from vectorising. ``sincos`` is branch-free arithmetic (selects only): Cody–Waite range
reduction with π/2 in three parts, degree-6 minimax polynomials on |r| ≤ π/4 (the published fdlibm
coefficients), the quadrant swapping and negating the pair. The result is within ~1 ulp of the
correctly rounded value (absolute error ≤ 2.3e-16 over |x| ≤ ``SINCOS_MAX``, 2¹⁹ rad; callers use
``math.sin``/``math.cos`` beyond it). Signed zeros keep their sign; NaN and ±inf give NaN. Why the
reduction is exact and what the tests check: docs/model.md, "Kinematics".
"""

from __future__ import annotations

import numpy as np

from .jit import njit

__all__ = ["sincos", "SINCOS_MAX"]

SINCOS_MAX = 2.0 ** 19   # rad; |k| = |round(x·2/π)| < 2²⁰ keeps k·PIO2_1 and k·PIO2_2 exact

_TWO_OVER_PI = 0.6366197723675814
PIO2_1 = 1.5707963267341256       # π/2 to 33 significant bits
PIO2_2 = 6.077100506303966e-11    # the next 33 bits
PIO2_3 = 2.0222662487959506e-21   # the remainder, rounded (π/2 − PIO2_1 − PIO2_2 − PIO2_3 ≈ 1e-37)

# sin r = r + r·z·(S1 + z·S2 + … + z⁵·S6), z = r²
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
# cos r = 1 − z/2 + z²·(C1 + z·C2 + … + z⁵·C6)
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) for |x| ≤ SINCOS_MAX (rad), ~1 ulp, without library calls or branches."""
    # np.floor keeps k a float (math.floor would make it an int, and int conversion does not vectorise).
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    s = r if r == 0.0 else s   # −0 + 0 would round to +0: sin(±0) = ±0
    half = 0.5 * z
    w = 1.0 - half
    # (1 − w) − half is the rounding error of w, exact: adding it back keeps cos within an ulp.
    c = w + (((1.0 - w) - half) + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    q = k - 4.0 * np.floor(k * 0.25)   # quadrant 0, 1, 2 or 3 (a float: the selects stay vector code)
    odd = (q == 1.0) | (q == 3.0)
    sin_abs = c if odd else s
    cos_abs = s if odd else c
    sin_x = -sin_abs if q >= 2.0 else sin_abs
    cos_x = -cos_abs if (q == 1.0) | (q == 2.0) else cos_abs
    return sin_x, cos_x
