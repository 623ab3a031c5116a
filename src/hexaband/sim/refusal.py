"""The twin's refusal: :class:`ControllerError`, raised by every part of its Controller API."""

from __future__ import annotations

from ..errors import ControllerRefused

__all__ = ["ControllerError"]


class ControllerError(ControllerRefused):
    """A command the twin refuses, with the controller's error code (``?NNNN``)."""
