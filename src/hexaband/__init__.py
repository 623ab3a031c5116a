"""hexaband: motion control, digital twin and analysis for six-DOF steel-band parallel robots.

The public names below load on first use (PEP 562), so importing a light part of the package
(the command line's help, the errors) does not pull in numba and the robot model.
"""

from importlib import import_module
from typing import Any

from .errors import ConfigError, ControllerRefused, HexabandError, InputError, UnreachablePoseError

__all__ = ["load_robot", "connect", "Controller", "ControllerState", "Fault", "Robot", "ForwardResult", "CheckResult", "Transmission",
           "HexabandError", "ControllerRefused", "ConfigError", "InputError", "UnreachablePoseError"]
__version__ = "0.1.0"

_LAZY = {"connect": ".backends", "Controller": ".control", "ControllerState": ".control", "Fault": ".control",
         "load_robot": ".robot", "Robot": ".robot", "ForwardResult": ".robot", "CheckResult": ".robot",
         "Transmission": ".robot"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hexaband' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
