"""The variables side of the twin's Controller API: per-axis variables, CONNECT, DEPENDS, #DEFCON, SET.

:class:`VariablesAPI` is a base of ``SimController``. It needs from the controller the engine's arrays
(``axr``, ``axi``, ``mot``), the CONNECT formulas (``_formulas``) and their messages
(``connect_errors``), the DEPENDS table (``_depends``), the settings the engine does not use
(``_settings``), ``enabled``, ``homed``, ``axis_moving()``, ``_counts()``, ``_stop()`` and
``_axis_number()``. Each cycle with a formula, ``_evaluate_formulas`` computes its axis's RPOS.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..acspl.envelope import JERK_RAMP_S, jerk_bound
from ..control.codes import PROTECTED
from ..errors import ArgumentRefused, ControllerRefused, InputError
from ..control import codes as B
from . import engine as E
from .refusal import ControllerError
from .twin_base import TwinBase

__all__ = ["VariablesAPI"]

_REAL_VARIABLES = {name: getattr(E, name) for name in
                   ("APOS", "RPOS", "FPOS", "FVEL", "PE", "VEL", "ACC", "DEC", "JERK", "KDEC", "SLLIMIT", "SRLIMIT",
                    "CERRV", "TARGRAD", "RVEL", "RACC")}
_INT_VARIABLES = {"MST": E.MST, "AST": E.MST, "FAULT": E.FAULT, "FMASK": E.FMASK, "FDEF": E.FDEF, "MERR": E.MERR}
_WRITABLE = B.WRITABLE_AXIS_VARIABLES
# Settings the engine does not use, kept per axis: maximum velocity and acceleration (user units; the
# factory values of a card before its program writes the envelope) and the servo tuning and drive
# settings a controller's programs write (B.TUNING_AXIS_VARIABLES: stored and read back, no effect on
# the twin's servo).
TEMPERATURE_INPUT = 0      # the analog input (AIN) the twin's temperature sensor is wired to
_SETTINGS = {"XVEL": 1e4, "XACC": 1e6, **{name: 0.0 for name in B.TUNING_AXIS_VARIABLES}}
# Profile variables and the maximum that bounds each (JERK: XACC / JERK_RAMP_S, hexaband's choice).
_BOUNDED_BY = {"VEL": "XVEL", "ACC": "XACC", "DEC": "XACC", "KDEC": "XACC", "JERK": "XACC"}
PROFILE_POLICIES = ("refuse", "clip")


class WriteGuard:
    """Where variables are written, the twin refuses (?3103) what the network may not write.

    ``protected`` is empty unless a server runs with ``--protect``; ``network`` is true while a write
    arrives from the network: a terminal line or binary write of a network client (the server sets
    it around the command) or a line of a program loaded from the network (the program buffers set
    it for that buffer's turn). Every write to a controller variable passes :meth:`check`,
    whatever expression named it.
    """

    def __init__(self) -> None:
        self.protected: frozenset[str] = frozenset()
        self.network = False

    def check(self, name: str) -> None:
        if self.network and name in self.protected:
            raise ControllerRefused(PROTECTED, f"{name} is protected: the server runs with --protect and refuses "
                                    f"network writes to {', '.join(sorted(self.protected))}")


class VariablesAPI(TwinBase):
    """Controller variables and CONNECT of a controller with the engine's arrays and its formulas."""

    _settings: dict[tuple[str, int], float]
    enabled: NDArray[np.bool_]
    homed: bool
    #: A profile value above its maximum (VEL > XVEL; ACC, DEC, KDEC > XACC; JERK > XACC/JERK_RAMP_S):
    #: ``"refuse"`` the write (?2034, the default) or ``"clip"`` it to the maximum. Public sources do not
    #: settle which a SPiiPlus does: hexaband's choice, a setting. Either way a motion runs with
    #: at most the maxima in force when it starts.
    profile_policy: str = "refuse"

    @cached_property
    def write_guard(self) -> WriteGuard:
        """The :class:`WriteGuard` every variable write of this twin passes."""
        return WriteGuard()

    def profile_limit(self, name: str, axis: int) -> float:
        """The largest value profile variable ``name`` (VEL, ACC, DEC, KDEC, JERK) of ``axis`` may
        take now, user units: XVEL, XACC or XACC / JERK_RAMP_S."""
        maximum = self._settings.get((_BOUNDED_BY[name], axis), _SETTINGS[_BOUNDED_BY[name]])
        return float(jerk_bound(maximum)) if name == "JERK" else float(maximum)

    if TYPE_CHECKING:
        def axis_moving(self, axis: int) -> bool: ...

        def _counts(self) -> NDArray[np.int64]: ...

        def _stop(self, kind: int) -> None: ...

        @staticmethod
        def _axis_number(axis: int | str, what: str) -> int: ...

    # ----- controller variables -----------------------------------------------------------------
    def variable(self, name: str, axis: int | str) -> float:
        """Read a per-axis controller variable in user units (APOS, RPOS, FPOS, FVEL, PE, VEL, ACC, DEC,
        JERK, KDEC, SLLIMIT, SRLIMIT, CERRV, TARGRAD, EFAC) or bits (MST, FAULT, FMASK, MERR, MFLAGS)."""
        key, axis = self._variable_key(name, axis)
        motor = int(self.axi[axis, E.MOTOR])
        if key in ("EFAC", "E2FAC", "STEPF"):
            # mm per encoder count of a motor axis; 1 on an axis without encoder. STEPF: the same
            # (a client that scales by STEPF then counts encoder steps).
            return float(self.mot[motor, E.MPC] * 1e3) if motor >= 0 else 1.0
        if key == "PST":
            return float(self.programs.state_bits(axis))
        if key == "AIN":
            # Analog inputs: the temperature sensor on input 0, in °C as conditioned (the thermal
            # level's program reads HXTEMP from it); nothing wired to the others.
            return float(self.sensors[E.SENSOR_TEMPERATURE]) if axis == TEMPERATURE_INPUT else 0.0
        if key == "MFLAGS":
            # Bit 17 (#DEFCON) is 1 while RPOS simply follows APOS; bit 3 (#HOME) once homed.
            defcon = (1 << 17) if self.axi[axis, E.CONNECT_MODE] == E.CONNECT_NONE else 0
            return float(defcon | ((1 << 3) if self.homed else 0))
        if key == "E_TYPE":
            return 1.0 if motor >= 0 else 0.0       # hexaband: 1 = incremental encoder; 0 = none
        if key in ("E2_TYPE", "MFLAGSX", "F2POS", "ROFFS", "EOFFS", "E2OFFS", "E_AOFFS"):
            return 0.0                              # no second encoder, no offsets: FPOS = counts·EFAC
        if key == "EPOS":
            return float(self._counts()[motor]) if motor >= 0 else 0.0
        if key in _SETTINGS:
            return float(self._settings.get((key, axis), _SETTINGS[key]))
        if key in _INT_VARIABLES:
            return float(self.axi[axis, _INT_VARIABLES[key]])
        return float(self.axr[axis, _REAL_VARIABLES[key]])

    def set_variable(self, name: str, axis: int | str, value: float) -> None:
        """Write a per-axis setting: VEL, ACC, DEC, JERK, KDEC (> 0), SLLIMIT < SRLIMIT, CERRV and TARGRAD (> 0),
        FMASK (bits). Positions and states change only through motion and the controller itself."""
        key, axis = self._variable_key(name, axis)
        if key not in _WRITABLE:
            raise ArgumentRefused(f"{key}({axis}) is read-only here; writable: {', '.join(sorted(_WRITABLE))}",
                                  B.READ_ONLY)
        self.write_guard.check(key)
        value = float(value)
        if not np.isfinite(value):
            raise ArgumentRefused(f"{key}({axis}) = {value}: give a finite value")
        if key in _BOUNDED_BY and value > (limit := self.profile_limit(key, axis)):
            if self.profile_policy != "clip":
                bound = f"XACC({axis}) / {JERK_RAMP_S:g} s" if key == "JERK" else f"{_BOUNDED_BY[key]}({axis})"
                raise ArgumentRefused(f"{key}({axis}) = {value:g}: above its maximum {bound} = {limit:g}")
            value = limit
        if key in ("FMASK", "FDEF"):
            if not -2**63 <= value < 2**63:
                raise ArgumentRefused(f"{key}({axis}) = {value:g}: give a 64-bit integer")
            self.axi[axis, _INT_VARIABLES[key]] = int(value)
            return
        if key in B.TUNING_AXIS_VARIABLES:
            self._settings[(key, axis)] = value
            return
        if key in _SETTINGS:
            if value <= 0:
                raise ArgumentRefused(f"{key}({axis}) = {value}: must be > 0")
            self._settings[(key, axis)] = value
            return
        if key in ("VEL", "ACC", "DEC", "JERK", "KDEC", "CERRV", "TARGRAD") and value <= 0:
            raise ArgumentRefused(f"{key}({axis}) = {value}: must be > 0")
        if key == "SLLIMIT" and value >= self.axr[axis, E.SRLIMIT]:
            raise ArgumentRefused(f"SLLIMIT({axis}) = {value} must stay below SRLIMIT({axis}) = {self.axr[axis, E.SRLIMIT]}")
        if key == "SRLIMIT" and value <= self.axr[axis, E.SLLIMIT]:
            raise ArgumentRefused(f"SRLIMIT({axis}) = {value} must stay above SLLIMIT({axis}) = {self.axr[axis, E.SLLIMIT]}")
        self.axr[axis, _REAL_VARIABLES[key]] = value

    @classmethod
    def _variable_key(cls, name: str, axis: int) -> tuple[str, int]:
        key = name.upper()
        known = B.AXIS_VARIABLES
        if key not in known:
            raise InputError(f"variable {name!r} not known; known: {', '.join(sorted(known))}")
        try:
            return key, cls._axis_number(axis, f"{key} axis")
        except InputError:
            raise InputError(f"{key}({axis!r}): axis must be 0..7 or one of {B.AXIS_LETTERS}") from None

    # ----- CONNECT ------------------------------------------------------------------------------
    def set_connect(self, axis: int, formula: Callable[[NDArray[np.float64]], float] | None) -> None:
        """Plug a CONNECT formula into an axis: RPOS(axis) = formula(APOS of all 8 axes), user units.

        ``None`` restores the default: the band transmission for a motor axis, RPOS = APOS otherwise.
        As on the controller, the mapping cannot change while the axis's motor is enabled (?1078).
        """
        axis = self._axis_number(axis, "set_connect axis")
        if self.axi[axis, E.MST] & B.MST_ENABLE:
            raise ControllerError(B.MFLAGS_WHILE_ENABLED, f"MFLAGS({axis}) cannot change while the motor is enabled")
        if formula is None:
            self._formulas.pop(axis, None)
            self.axi[axis, E.CONNECT_MODE] = E.CONNECT_TRANSMISSION if self.axi[axis, E.MOTOR] >= 0 else E.CONNECT_NONE
        else:
            self._formulas[axis] = formula
            self.axi[axis, E.CONNECT_MODE] = E.CONNECT_EXTERNAL

    def connect_formula(self, axis: int, formula: Callable[[NDArray[np.float64]], float]) -> None:
        """ACSPL+ ``CONNECT RPOS(axis) = formula``: allowed once MFLAGS(axis).#DEFCON is 0, also while
        enabled (the program's formula replaces the default connect in the next cycle)."""
        axis = self._axis_number(axis, "CONNECT axis")
        if self.axi[axis, E.CONNECT_MODE] == E.CONNECT_NONE:
            raise ControllerError(B.CONNECT_DEFCON, f"CONNECT RPOS({axis}) refused: MFLAGS({axis}).#DEFCON is 1; "
                                  "clear it (with the motor disabled) first")
        self._formulas[axis] = formula
        self.axi[axis, E.CONNECT_MODE] = E.CONNECT_EXTERNAL

    def set_depends(self, axis: int, axes: Sequence[int]) -> None:
        """ACSPL+ ``DEPENDS axis, (axes)``: the axes whose motion the connected axis follows (its
        ``MST.#MOVE`` and ``PTP/e`` waits include them)."""
        axis = self._axis_number(axis, "DEPENDS axis")
        self._depends[axis] = [self._axis_number(a, "DEPENDS axis") for a in axes]

    def set_mflags_bit(self, axis: int, bit: int, value: float) -> None:
        """Write one MFLAGS bit: #DEFCON (17) as ``set_defcon``; any other bit only to the value it has
        (the twin models none of them: #HOME is set by homing), else ?3100."""
        axis = self._axis_number(axis, "MFLAGS axis")
        if bit == 17:
            self.set_defcon(axis, value)
            return
        present = (int(self.variable("MFLAGS", axis)) >> bit) & 1
        if int(bool(value)) != present:
            raise ControllerError(B.COMMAND_REFUSED, f"MFLAGS({axis}).{bit} = {int(bool(value))} refused: the twin "
                                  f"models MFLAGS bit {bit} as {present} (only #DEFCON, bit 17, can change)")

    def set_defcon(self, axis: int, value: float) -> None:
        """Write MFLAGS(axis).#DEFCON: 1 makes RPOS follow APOS, 0 lets CONNECT drive RPOS.

        Refused (?1078) while the axis's motor is enabled. With 0 and no CONNECT yet, a motor axis
        keeps the default band-transmission connect and other axes hold their RPOS.
        """
        axis = self._axis_number(axis, "MFLAGS axis")
        self.write_guard.check("MFLAGS")
        if self.axi[axis, E.MST] & B.MST_ENABLE:
            raise ControllerError(B.MFLAGS_WHILE_ENABLED, f"MFLAGS({axis}) cannot change while the motor is enabled")
        if value:
            self._formulas.pop(axis, None)
            self.axi[axis, E.CONNECT_MODE] = E.CONNECT_NONE
        elif self.axi[axis, E.CONNECT_MODE] == E.CONNECT_NONE:
            if self.axi[axis, E.MOTOR] >= 0:
                self.axi[axis, E.CONNECT_MODE] = E.CONNECT_TRANSMISSION
            else:
                self.axr[axis, E.EXT_RPOS] = self.axr[axis, E.RPOS]
                self.axi[axis, E.CONNECT_MODE] = E.CONNECT_EXTERNAL

    def set_position(self, name: str, axis: int, value: float) -> None:
        """ACSPL+ ``SET APOS(axis) = value``: redefine an idle axis's reference position (user units).

        Only APOS is supported in the twin, on an axis that is not moving and that no enabled motor
        follows through the default connect (that would make the platform jump).
        """
        axis = self._axis_number(axis, "SET axis")
        if name.upper() != "APOS":
            raise ControllerError(B.COMMAND_REFUSED, f"SET {name.upper()}({axis}) is not supported by the twin; "
                                  "SET APOS only")
        if not np.isfinite(value):
            raise InputError(f"SET APOS({axis}) = {value}: give a finite value")
        if self.axis_moving(axis):
            raise ControllerError(B.MOTION_IN_PROGRESS, f"SET APOS({axis}) refused: axis is moving")
        if axis in B.POSE_AXES and np.any(self.enabled):
            raise ControllerError(B.COMMAND_REFUSED, f"SET APOS({axis}) refused: the pose axes carry the "
                                  "platform pose while motors are enabled")
        self.axr[axis, E.APOS] = float(value)

    def _evaluate_formulas(self) -> None:
        """RPOS of every axis with a Python/ACSPL+ CONNECT formula, from this cycle's APOS.

        A formula that fails (a math domain error at this pose, an index out of range, ...) leaves
        its axis's RPOS where it was, latches the CONNECT fault (MERR 5103) and stops the robot as
        any fault does; ``connect_errors`` keeps the message, and a formula's ``failed(exc)``, if it
        has one (an ACSPL+ program's), is told.
        """
        apos, rpos = self.axr[:, E.APOS], self.axr[:, E.EXT_RPOS]
        for axis, formula in self._formulas.items():
            try:
                value = float(formula(apos))
                if not math.isfinite(value):      # math, not numpy: a scalar test each cycle per axis
                    raise ValueError(f"RPOS({axis}) = {value}")
            except Exception as exc:     # noqa: BLE001 - any failure of user code is a fault, not a crash
                self.connect_errors[axis] = f"CONNECT RPOS({axis}): {type(exc).__name__}: {exc}"
                failed = getattr(formula, "failed", None)     # a program's formula: its buffer stops too
                if failed is not None:
                    failed(exc)
                if not self.axi[axis, E.FAULT] & B.FAULT_CONNECT:
                    self.axi[axis, E.FAULT] |= B.FAULT_CONNECT
                    if self.axi[axis, E.MERR] == 0:
                        self.axi[axis, E.MERR] = B.MERR_CONNECT_FORMULA
                    self.glob[E.FAULT_DISABLE] = 1.0      # its default response disables the motors
                    self._stop(E.STOP_FAULT)
                continue
            rpos[axis] = value
