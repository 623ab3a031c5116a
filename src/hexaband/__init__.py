"""hexaband: motion control, digital twin and analysis for six-DOF steel-band parallel robots."""

from .errors import ConfigError, ControllerRefused, HexabandError, InputError, UnreachablePoseError
from .backends import connect
from .control import Controller, ControllerState, Fault
from .robot import CheckResult, ForwardResult, Robot, Transmission, load_robot

__all__ = ["load_robot", "connect", "Controller", "ControllerState", "Fault", "Robot", "ForwardResult", "CheckResult", "Transmission",
           "HexabandError", "ControllerRefused", "ConfigError", "InputError", "UnreachablePoseError"]
__version__ = "0.1.0"
