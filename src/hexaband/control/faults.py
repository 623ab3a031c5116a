"""The fault classes of the controller, in one table: name, FAULT bit, MERR code, text, injection, detection.

Every other list of faults is generated from ``FAULTS``: the bit and code constants, the names of a
FAULT word (``fault_names``), the MERR texts, the kinds ``inject_fault`` accepts and the twin's
detectors (``hexaband.sim.engine`` compiles each ``detect`` rule into its per-cycle check). This
module is pure data: the link client and the controller codes read it without importing the twin.

Bit values are those of the SPiiPlus C library header (ACSC.h); the band bits, the CONNECT bit and
the codes marked "hexaband" have no controller counterpart and are this project's own. Each fault's
default response (``response``, run while its FDEF bit is set) is hexaband's reading of the
controller's: limit faults (switches, software limits, velocity and acceleration limits) kill the
motion and keep the motors enabled, the others disable them (docs/protocol.md).

A detection rule is ``"<value> <op> <limit>"`` evaluated for each motor axis every cycle, ``op`` one
of ``>``, ``<``; ``value`` is an axis variable (``RPOS``, ``FPOS``, ``|PE|``) or ``band_force``,
``limit`` an axis variable (``SRLIMIT``, ``CERRV``, ``RIGHT_SWITCH``, …) or a band limit
(``FORCE_MIN``, ``FORCE_MAX``); ``"injected"`` fires on the fault's injection alone and ``"estop"``
while the emergency stop is pressed. ``phase`` is ``reference`` (checked on the new RPOS before the
servo ticks) or ``feedback`` (after them); ``enabled_only`` limits the check to enabled motors.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FaultClass", "FAULTS", "BY_NAME", "FAULT_NAMES", "MERR_TEXT", "INJECTABLE", "MERR_KILLED",
           "fault_names", "bit", "code"]


@dataclass(frozen=True)
class FaultClass:
    """One fault class.

    Attributes
    ----------
    name : str
        Name of the FAULT bit (``CPE``).
    bit : int
        FAULT (and FMASK) bit.
    merr : int
        MERR code stored with it (0: the controller stores none).
    text : str
        What the code means.
    inject : str or None
        Kind accepted by ``inject_fault`` (``"drive"`` on one band; ``"estop"`` for the whole
        controller), or None.
    detect : str or None
        The twin's detection rule (see the module docstring), or None: not detected in the twin's
        cycle (raised elsewhere or not simulated).
    phase : str
        ``reference`` or ``feedback``.
    enabled_only : bool
        Detected only while the axis's motor is enabled.
    response : str
        Default response while the axis's FDEF bit is set: ``"kill"`` kills the motion and keeps the
        motors enabled, ``"disable"`` kills it and disables the motors once they are still. With the
        FDEF bit clear the fault latches and nothing else happens.
    """

    name: str
    bit: int
    merr: int
    text: str
    inject: str | None = None
    detect: str | None = None
    phase: str = "feedback"
    enabled_only: bool = False
    response: str = "disable"


# Detection order within a phase is table order; the first fault of an axis stores its MERR.
FAULTS: tuple[FaultClass, ...] = (
    FaultClass("RL", 0x1, 5010, "right limit switch", inject="right_limit", detect="FPOS > RIGHT_SWITCH",
               response="kill"),
    FaultClass("LL", 0x2, 5011, "left limit switch", inject="left_limit", detect="FPOS < LEFT_SWITCH",
               response="kill"),
    FaultClass("HOT", 0x10, 0, "motor overheat"),
    FaultClass("SRL", 0x20, 5015, "software right limit", detect="RPOS > SRLIMIT", phase="reference",
               enabled_only=True, response="kill"),
    FaultClass("SLL", 0x40, 5016, "software left limit", detect="RPOS < SLLIMIT", phase="reference",
               enabled_only=True, response="kill"),
    FaultClass("ENCNC", 0x80, 0, "encoder not connected"),
    FaultClass("DRIVE", 0x200, 5019, "drive fault", inject="drive", detect="injected"),          # hexaband code
    FaultClass("ENC", 0x400, 5018, "encoder fault", inject="encoder", detect="injected"),        # hexaband code
    FaultClass("PE", 0x1000, 0, "position error"),
    FaultClass("CPE", 0x2000, 5023, "critical position error", detect="|PE| > CERRV", enabled_only=True),
    FaultClass("VL", 0x4000, 0, "velocity limit", response="kill"),
    FaultClass("AL", 0x8000, 0, "acceleration limit", response="kill"),
    FaultClass("CL", 0x10000, 0, "current limit"),
    FaultClass("ES", 0x10000000, 5017, "emergency stop", inject="estop", detect="estop"),        # hexaband code
    # Slack is never silent: a band below f_min latches, drives enabled or not.
    FaultClass("BAND_SLACK", 0x100000, 5101, "band slack", detect="band_force < FORCE_MIN"),      # hexaband
    FaultClass("BAND_OVERLOAD", 0x200000, 5102, "band overload", detect="band_force > FORCE_MAX"),  # hexaband
    # Raised by the twin's Python side when a CONNECT formula fails to evaluate.
    FaultClass("CONNECT", 0x400000, 5103, "CONNECT formula error"),                              # hexaband
)

# A code without a FAULT bit: motion killed by command (hexaband, unverified).
MERR_KILLED = 5001

BY_NAME: dict[str, FaultClass] = {f.name: f for f in FAULTS}
FAULT_NAMES: dict[int, str] = {f.bit: f.name for f in FAULTS}
MERR_TEXT: dict[int, str] = {**{f.merr: f.text for f in FAULTS if f.merr}, MERR_KILLED: "killed"}
INJECTABLE: dict[str, FaultClass] = {f.inject: f for f in FAULTS if f.inject}


def fault_names(bits: int) -> list[str]:
    """Names of the FAULT bits set in ``bits``, in table order."""
    return [f.name for f in FAULTS if bits & f.bit]


def bit(name: str) -> int:
    """FAULT bit of a fault class by name."""
    return BY_NAME[name].bit


def code(name: str) -> int:
    """MERR code of a fault class by name."""
    return BY_NAME[name].merr
