"""Argument checks shared by the batch APIs: shape (..., n), float64, finite."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

__all__ = ["as_batch"]


def as_batch(values: ArrayLike, name: str, width: int = 6, unit: str = "") -> NDArray[np.float64]:
    """Return ``values`` as a float64 array of shape (..., width), or raise InputError naming it.

    Parameters
    ----------
    values : array-like
        The argument as given.
    name : str
        Its name, for the message (``poses``, ``lengths``).
    width : int
        Required size of the last axis.
    unit : str
        Unit of the values, for the message.
    """
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: cannot read {values!r} as numbers ({exc})") from None
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise InputError(f"{name}: shape {arr.shape} not allowed; the last axis must have {width} entries")
    bad = ~np.isfinite(arr)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InputError(f"{name}{list(where)} = {arr[where]} is not finite; give finite values{' in ' + unit if unit else ''}")
    return arr
