"""The safety side of the twin's Controller API: HALT and KILL, fault injection, FCLEAR, latched faults.

:class:`SafetyAPI` is a base of ``SimController``. It needs from the controller the engine's arrays
(``axr``, ``axi``, ``glob``, ``tables``, ``mot``, ``sensors``), the plant and geometry records the stop
planner takes (``belief``: the controller's robot file), ``pose_axes``, ``robot``, the CONNECT formulas (``_formulas``)
and their messages (``connect_errors``).
"""

from __future__ import annotations

import numpy as np

from ..control.codes import merr_text
from ..control.state import Fault
from ..errors import InputError
from ..control import codes as B
from . import engine as E
from .refusal import ControllerError
from .twin_base import TwinBase

__all__ = ["SafetyAPI"]


class SafetyAPI(TwinBase):
    """Stops and faults of a controller with the engine's arrays, its plant and its CONNECT formulas."""


    def _refuse_if_faulted(self, what: str) -> None:
        """Refuse motion while a fault whose default response disables is latched; a limit fault
        (its response keeps the motors enabled) lets the axes move back inside."""
        faults = [f for f in self.faults if self.axi[f.axis, E.FAULT] & ~E.KILL_RESPONSE_BITS]
        if faults:
            raise ControllerError(B.MOTOR_DISABLED, f"{what} refused: faults latched, clear them first: "
                                  + "; ".join(str(f) for f in faults))

    def halt(self) -> None:
        """Stop all motion along the path with each axis's DEC; motors stay enabled."""
        self._stop(E.STOP_HALT)

    def kill(self) -> None:
        """Stop all motion along the path with each axis's KDEC; motors stay enabled."""
        self._stop(E.STOP_KILL)

    def _stop(self, kind: int) -> None:
        E.start_stop(self.axr, self.axi, self.tables, self.glob, kind, self.belief.geo, self.pose_axes, self.mot,
                     self.belief.record, self._work)

    # ----- faults -------------------------------------------------------------------------------
    def inject_fault(self, kind: str, band: int | None = None) -> None:
        """Inject a fault: ``drive``, ``encoder``, ``left_limit``, ``right_limit`` on a band (1..6), or ``estop``."""
        if kind == "estop":
            self.glob[E.ESTOP] = 1.0
            return
        if kind not in E.INJECT_BITS:
            raise InputError(f"inject_fault: kind {kind!r} not known; allowed: estop, {', '.join(E.INJECT_BITS)}")
        if band is None or not isinstance(band, (int, np.integer)) or not 1 <= int(band) <= 6:
            raise InputError(f"inject_fault: band {band!r}; give a band 1..6 for a {kind} fault")
        self.axi[self.robot.axes[int(band) - 1], E.INJECT] |= E.INJECT_BITS[kind]

    def clear_faults(self) -> None:
        """Remove injected causes and clear latched FAULT bits and MERR codes (motors stay disabled).

        Refused, changing nothing, while the cause of a latched fault is still present: a band's
        tension outside its limits (BAND_SLACK, BAND_OVERLOAD), a motor beyond its limit switch or
        software limit, a CONNECT formula that still fails. Cleared, such a fault would latch again
        a cycle later (or at the next ENABLE).

        Raises
        ------
        ControllerError
            ?3100 naming each fault whose cause persists, with the value and the limit.
        """
        causes = self._persisting_causes()
        if causes:
            raise ControllerError(B.COMMAND_REFUSED, "FCLEAR refused: the cause is still present: "
                                  + "; ".join(causes))
        self.glob[E.ESTOP] = 0.0
        self.axi[:, E.INJECT] = 0
        self.axi[:, E.FAULT] = 0
        self.axi[:, E.MERR] = 0
        self.connect_errors.clear()
        # A repaired encoder reads the motor again at once.
        self.axr[self.robot.axes, E.FPOS] = self.mot[:, E.FPOS_PREV] * 1e3

    def _persisting_causes(self) -> list[str]:
        """Latched faults whose cause is present once the injected ones are removed, one sentence each."""
        out = []
        force = self.sensors[E.SENSOR_FORCE:E.SENSOR_FORCE + 6]
        for i, a in enumerate(int(x) for x in self.robot.axes):
            bits = int(self.axi[a, E.FAULT])
            fpos = self.mot[i, E.FPOS_PREV] * 1e3      # mm: the motor's true encoder reading
            lo, hi = self.mot[i, E.FORCE_MIN], self.mot[i, E.FORCE_MAX]
            checks = [
                (B.FAULT_BAND_SLACK, force[i] < lo, f"band {i + 1} tension {force[i]:.3g} N below f_min {lo:g} N"),
                (B.FAULT_BAND_OVERLOAD, force[i] > hi, f"band {i + 1} tension {force[i]:.3g} N above f_max {hi:g} N"),
                (B.FAULT_RL, fpos > self.axr[a, E.RIGHT_SWITCH],
                 f"axis {a} FPOS {fpos:.3f} mm beyond its right limit switch at {self.axr[a, E.RIGHT_SWITCH]:.3f} mm"),
                (B.FAULT_LL, fpos < self.axr[a, E.LEFT_SWITCH],
                 f"axis {a} FPOS {fpos:.3f} mm beyond its left limit switch at {self.axr[a, E.LEFT_SWITCH]:.3f} mm"),
                (B.FAULT_SRL, fpos > self.axr[a, E.SRLIMIT],
                 f"axis {a} at {fpos:.3f} mm beyond SRLIMIT {self.axr[a, E.SRLIMIT]:.3f} mm"),
                (B.FAULT_SLL, fpos < self.axr[a, E.SLLIMIT],
                 f"axis {a} at {fpos:.3f} mm below SLLIMIT {self.axr[a, E.SLLIMIT]:.3f} mm"),
            ]
            out += [text for bit, present, text in checks if bits & bit and present]
        apos = self.axr[:, E.APOS]
        for axis, formula in self._formulas.items():
            if self.axi[axis, E.FAULT] & B.FAULT_CONNECT:
                try:
                    value = float(formula(apos))
                    if not np.isfinite(value):
                        raise ValueError(f"RPOS({axis}) = {value}")
                except Exception as exc:     # noqa: BLE001 - the formula is user code; its failure is the cause
                    out.append(f"CONNECT RPOS({axis}) still fails: {type(exc).__name__}: {exc}")
        return out

    @property
    def faults(self) -> list[Fault]:
        """Latched faults, one entry per faulted axis."""
        out = []
        for a in range(8):
            bits = int(self.axi[a, E.FAULT])
            if bits:
                code = int(self.axi[a, E.MERR])
                band = int(self.axi[a, E.MOTOR]) + 1 if self.axi[a, E.MOTOR] >= 0 else None
                out.append(Fault(a, band, B.fault_names(bits), code, merr_text(code)))
        return out
