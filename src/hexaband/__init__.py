"""hexaband: motion control, digital twin and analysis for six-DOF steel-band parallel robots.

The public names below load on first use (PEP 562), so importing a light part of the package
(the command line's help, the errors) does not pull in numba and the robot model.
"""

from .errors import ConfigError, ControllerRefused, HexabandError, InputError, UnreachablePoseError
from .lazy import lazy_exports

__all__ = ["load_robot", "connect", "Controller", "ControllerState", "Fault", "Robot", "ForwardResult", "CheckResult", "Transmission",
           "HexabandError", "ControllerRefused", "ConfigError", "InputError", "UnreachablePoseError"]
__version__ = "0.1.0"

__getattr__, __dir__ = lazy_exports(__name__, {
    "connect": ".backends", "Controller": ".control", "ControllerState": ".control", "Fault": ".control",
    "load_robot": ".robot", "Robot": ".robot", "ForwardResult": ".robot", "CheckResult": ".robot",
    "Transmission": ".robot"})
