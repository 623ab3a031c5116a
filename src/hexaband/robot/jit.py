"""``njit`` and ``prange`` for the robot kernels: numba's, or plain Python when NUMBA_DISABLE_JIT is set.

With JIT disabled numba is not even imported, which is what makes one-pose commands (``hexaband
ik``) start in a fraction of a second: their few microseconds of kernel work cost far less
interpreted than numba's start-up. The choice is made once, when this module is first imported
(numba reads the variable once too).
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["jit_disabled", "njit", "prange", "ROUNDING_FASTMATH"]

# Floating-point freedoms of the kernels that step the twin and check trajectories along their
# samples: fused multiply-add, division by a reciprocal, signless zeros. A result moves by a few ulps
# and the loop costs a tenth less; the no-NaN/no-inf flags stay off (slack and degenerate geometry
# are found by finiteness tests that they would delete) and so does reassociation (the sums keep
# their written order, which holds the small stretch of a band apart from its free length of about
# a metre).
ROUNDING_FASTMATH = {"contract", "arcp", "nsz"}
# numba hands a caller's fastmath (and error model, and reference counting) on to a callee that it
# compiles from inside the caller and that sets none itself, and keeps that compilation for every
# later call: the solves shared by kernels with and without these freedoms (statics, the 6×6
# eliminations, the band levels' entry points, forward kinematics) say ``fastmath=False``, so that
# they give the same bits whichever kernel happens to compile them first.


def jit_disabled() -> bool:
    """True when NUMBA_DISABLE_JIT asks for interpreted kernels (numba reads the variable as an int)."""
    return os.environ.get("NUMBA_DISABLE_JIT", "0").strip() not in ("", "0")


if jit_disabled():
    def njit(*args: Any, **kwargs: Any) -> Any:
        """An identity decorator with numba.njit's signature: the kernel runs as plain Python."""
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda function: function

    prange = range
else:
    # numba recognises prange by identity inside compiled code: these must be numba's own objects.
    from numba import njit, prange  # noqa: F401
