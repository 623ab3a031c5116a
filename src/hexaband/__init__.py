"""hexaband: motion control, digital twin and analysis for six-DOF steel-band parallel robots."""

from .errors import ConfigError, HexabandError, InputError, UnreachablePoseError
from .control import ControllerState, Fault, connect
from .robot import CheckResult, ForwardResult, Robot, Transmission, load_robot

__all__ = ["load_robot", "connect", "ControllerState", "Fault", "Robot", "ForwardResult", "CheckResult", "Transmission",
           "HexabandError", "ConfigError", "InputError", "UnreachablePoseError"]
__version__ = "0.1.0"
