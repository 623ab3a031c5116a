"""The Controller API that every back end (the in-process twin, later the link) implements."""

from .state import ControllerState, Fault
from .url import connect

__all__ = ["ControllerState", "Fault", "connect"]
