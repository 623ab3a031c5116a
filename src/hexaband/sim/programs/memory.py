"""The twin's memory as compiled ACSPL+ code sees it: where each standard variable lives.

The compiler asks a :class:`TwinMemory` for the Python source that reads or writes a standard
variable and for the objects that source names; nothing else of the twin reaches the compiler.
Reals and integers are columns of the engine's per-axis arrays (``AXR``, ``AXI``), read directly;
settings are written through the controller (``M``), which checks them; the rest (EFAC, MFLAGS)
are read through the controller too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ...control import codes as B
from .. import engine as E

if TYPE_CHECKING:
    from ..controller import SimController

__all__ = ["TwinMemory", "BITS", "WRITABLE"]

# Bit numbers by variable for `.#NAME` access: the one table of controller facts.
BITS = B.BITS
_REAL_COLUMNS = {name: getattr(E, name) for name in
                 ("APOS", "RPOS", "FPOS", "FVEL", "PE", "VEL", "ACC", "DEC", "JERK", "KDEC", "SLLIMIT", "SRLIMIT",
                  "CERRV", "TARGRAD", "RVEL", "RACC")}
_INT_COLUMNS = {"MST": E.MST, "AST": E.MST, "FAULT": E.FAULT, "FMASK": E.FMASK, "FDEF": E.FDEF, "MERR": E.MERR}
WRITABLE = B.WRITABLE_AXIS_VARIABLES


class TwinMemory:
    """Sources and objects through which compiled code reaches one twin.

    Parameters
    ----------
    controller : SimController
        Its ``axr``/``axi`` arrays are read in place; commands and checked writes go through it.
    """

    def __init__(self, controller: "SimController"):
        self.controller = controller
        # Operations left to the running buffer in this cycle: reset by the program buffers before each
        # buffer's turn, spent by the compiled code (``_B[0]``).
        self.budget = [0]
        # The names the generated source uses (globals of every compiled function).
        self._glob, self._time = controller.glob, E.TIME
        self.env: dict[str, Any] = {"M": controller, "AXR": controller.axr, "AXI": controller.axi, "_B": self.budget,
                                    "_now_ms": self.now_ms}

    def now_ms(self) -> float:
        """TIME in ms, rounded to a µs so that sums of cycle times read as whole numbers of ms."""
        return round(self._glob.item(self._time) * 1e6) / 1000.0     # round(x) is far quicker than round(x, 3)

    @staticmethod
    def read(name: str, axis: str) -> tuple[str, str]:
        """Source reading standard variable ``name`` of the axis whose source is ``axis``, and its
        type: ``"f"`` (a Python float) or ``"?"``."""
        if name in _REAL_COLUMNS:
            return f"float(AXR[{axis}, {_REAL_COLUMNS[name]}])", "f"
        if name in _INT_COLUMNS:
            return f"float(AXI[{axis}, {_INT_COLUMNS[name]}])", "f"
        return f"M.variable({name!r}, {axis})", "f"

    @staticmethod
    def column(name: str) -> tuple[str, int] | None:
        """Where native code reads standard variable ``name``: (``"AXR"`` or ``"AXI"``, its column), or
        None for one read through the controller."""
        if name in _REAL_COLUMNS:
            return "AXR", _REAL_COLUMNS[name]
        if name in _INT_COLUMNS:
            return "AXI", _INT_COLUMNS[name]
        return None

    @staticmethod
    def bits(name: str) -> dict[str, int] | None:
        """Bit numbers of a standard variable's named bits, or None if it has none."""
        return BITS.get(name)

    @staticmethod
    def writable(name: str) -> bool:
        return name in WRITABLE

    @staticmethod
    def write(name: str, axis: str, value: str) -> str:
        """Source of the checked write ``name(axis) = value``."""
        return f"M.set_variable({name!r}, {axis}, {value})"

    @staticmethod
    def write_bit(name: str, axis: str, bit: int, value: str) -> str | None:
        """Source of a write of one bit (MFLAGS.#DEFCON, FMASK bits); None for read-only bits."""
        if name == "MFLAGS":
            return f"M.set_mflags_bit({axis}, {bit}, {value})"
        if name in ("FMASK", "FDEF"):
            column = _INT_COLUMNS[name]
            return f"M.set_variable({name!r}, {axis}, _setbit(AXI[{axis}, {column}], {bit}, {value}))"
        if name in B.TUNING_AXIS_VARIABLES:
            return f"M.set_variable({name!r}, {axis}, _setbit(M.variable({name!r}, {axis}), {bit}, {value}))"
        return None

    @staticmethod
    def set_position(name: str, axis: str, value: str) -> str:
        """Source of ``SET name(axis) = value``."""
        return f"M.set_position({name!r}, {axis}, {value})"

    @staticmethod
    def time() -> str:
        """Source of TIME in ms."""
        return "_now_ms()"
