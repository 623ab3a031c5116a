"""The twin's refusal: :class:`ControllerError`, raised by every part of its Controller API, and
:func:`records_refusal`, which leaves a refused motion command's code in its axes' MERR."""

from __future__ import annotations

import functools
from typing import Any, Callable, Sequence, TypeVar

from ..control.codes import error_of
from ..errors import ControllerRefused, HexabandError
from . import engine as E

__all__ = ["ControllerError", "records_refusal", "POSE"]

F = TypeVar("F", bound=Callable[..., Any])
POSE = "pose"        # records_refusal's axes: the pose axes of the controller


def records_refusal(axes_of: Callable[..., "Sequence[int] | str"]) -> Callable[[F], F]:
    """Make a motion command visible to a client that polls MERR (hexaband's choice, docs/protocol.md).

    A refusal stores its error code (``?NNNN``) in MERR of each of the command's axes that has no
    latched fault, and re-raises; an accepted command clears MERR on them. ``axes_of(self, *args,
    **kwargs)`` names the axes (``POSE`` for the pose axes); a fault's MERR is never overwritten.
    """
    def wrap(method: F) -> F:
        @functools.wraps(method)
        def run(self, *args, **kwargs):
            try:
                axes = axes_of(self, *args, **kwargs)
                axes = [int(a) for a in (self.pose_axes if isinstance(axes, str) else axes) if 0 <= int(a) <= 7]
            except (TypeError, ValueError):
                axes = []
            try:
                result = method(self, *args, **kwargs)
            except HexabandError as exc:
                code = error_of(exc)[0]
                for a in axes:
                    if not self.axi[a, E.FAULT]:
                        self.axi[a, E.MERR] = code
                raise
            for a in axes:
                if not self.axi[a, E.FAULT]:
                    self.axi[a, E.MERR] = 0
            return result
        return run  # type: ignore[return-value]
    return wrap



class ControllerError(ControllerRefused):
    """A command the twin refuses, with the controller's error code (``?NNNN``)."""
