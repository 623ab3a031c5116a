"""The thermal level's ACSPL+ text: the elastic level on bands and drums expanded to a temperature.

In Python the thermal level is the elastic transmission of ``Robot.at_temperature(T)``; a generated
program cannot be regenerated per temperature, so its band constants become variables: every cycle
each band's core radius r0·(1 + α_drum·ΔT), thickness t·(1 + α_band·ΔT) and total length
L·(1 + α_band·ΔT), ΔT = HXTEMP − the file's reference temperature, and the elastic level's text
runs on them. ``HXTEMP`` (°C) is a global: the program sets it to the reference temperature at its
start, and a buffer that reads the temperature sensor (an analog input) keeps it current.
"""

from __future__ import annotations

from . import elastic, full
from .text import num

__all__ = ["Thermal"]


class _ExpandedFull(full.Full):
    """The full level's text on the expanded constants R0_, TK_, TL_ (m) instead of the file's numbers."""

    def acspl_constants(self, i: int) -> tuple[str, str, str]:
        a = int(self.robot.axes[i])
        return f"R0{a}", f"TK{a}", f"TL{a}"


class Thermal(elastic.Elastic):
    """Elastic level on the bands and drums at the temperature HXTEMP (°C)."""

    name = "thermal"
    acspl_note = "thermal: the elastic level on bands and drums expanded to HXTEMP (deg C, the temperature input)"

    def _full(self) -> full.Full:
        return _ExpandedFull(self.robot)

    def acspl_names(self, axis: int) -> list[str]:
        return super().acspl_names(axis) + [f"R0{axis}", f"TK{axis}", f"TL{axis}"]

    def acspl_declarations(self) -> list[str]:
        reference = self.robot.config.controller.reference_temperature
        return super().acspl_declarations() + [
            "! Thermal level: HXTEMP the temperature (deg C; set to the reference "
            f"{reference:g} deg C at start, write it from the",
            "! temperature input, e.g. HXTEMP = AIN(0) * gain + offset in a buffer of its own); per band R0_ TK_ TL_",
            "! the core radius, thickness and total length (m) expanded to it."]

    def acspl_globals(self) -> list[str]:
        return super().acspl_globals() + ["GLOBAL REAL HXTEMP"]

    def acspl_setup(self) -> list[str]:
        return ["!", "! ----- Temperature: the reference until the temperature input writes HXTEMP -----",
                f"HXTEMP = {num(self.robot.config.controller.reference_temperature)}"]

    def acspl_band(self, i: int) -> list[str]:
        robot = self.robot
        a = int(robot.axes[i])
        reference = num(robot.config.controller.reference_temperature)
        band, drum = num(float(robot.band_expansion[i])), num(float(robot.drum_expansion[i]))
        return [
            "  ! Constants at HXTEMP: core radius R0, thickness TK, total length TL (m)",
            f"  R0{a} = {num(robot.core_radius[i])} * (1 + {drum} * (HXTEMP - {reference}))",
            f"  TK{a} = {num(robot.thickness[i])} * (1 + {band} * (HXTEMP - {reference}))",
            f"  TL{a} = {num(robot.total_length[i])} * (1 + {band} * (HXTEMP - {reference}))",
        ] + super().acspl_band(i)
