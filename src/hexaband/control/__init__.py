"""The Controller API that every back end (the in-process twin, a controller over the link) implements:
the contract, the state it reports, the one table of controller facts and recordings."""

from .api import Capabilities, Controller
from .recording import Recording
from .state import ControllerState, Fault

__all__ = ["Controller", "Capabilities", "ControllerState", "Fault", "Recording"]
