"""``njit`` for the robot kernels: numba's, or the plain Python function when NUMBA_DISABLE_JIT is set.

With JIT disabled numba is not even imported, which is what makes one-pose commands (``hexaband
ik``) start in a fraction of a second: their few microseconds of kernel work cost far less
interpreted than numba's start-up.
"""

from __future__ import annotations

import os
from typing import Any, Callable

__all__ = ["jit_disabled", "njit", "prange"]


def jit_disabled() -> bool:
    """True when NUMBA_DISABLE_JIT asks for interpreted kernels (numba reads the variable as an int)."""
    return os.environ.get("NUMBA_DISABLE_JIT", "0").strip() not in ("", "0")


def njit(*args: Any, **kwargs: Any) -> Any:
    """``numba.njit`` with its arguments, or an identity decorator when JIT is disabled."""
    if jit_disabled():
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda function: function
    from numba import njit as numba_njit

    return numba_njit(*args, **kwargs)



def _prange() -> Any:
    """numba's ``prange`` (the very object, which numba recognises in kernels), or ``range``."""
    if jit_disabled():
        return range
    from numba import prange as numba_prange

    return numba_prange


prange = _prange()
