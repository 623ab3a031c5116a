"""Calibration parameters: named per-band quantities that map a vector onto a robot file.

Every calibration parameter is one entry of a band's field in the robot file, in its SI unit (a length
in metres, the Young's modulus in Pa):

========================  ==========  =========================================================
group                     per band    field
========================  ==========  =========================================================
``base_joint``            3 (x y z)   ``bands[i].base_joint``, base frame
``platform_joint``        3 (x y z)   ``bands[i].platform_joint``, platform frame
``zero_offset``           1           ``bands[i].zero_offset``
``core_radius``           1           ``bands[i].core_radius``
``thickness``             1           ``bands[i].thickness``
``total_length``          1           ``bands[i].total_length`` (not identifiable with the core radius: see
                                      ``hexaband.analysis.calibration``; offered to show it)
``youngs_modulus``        1           ``bands[i].youngs_modulus``, Pa: the band's effective stiffness
                                      E·width·thickness/l_f (fitted with the elastic model, see ``fit``)
========================  ==========  =========================================================

A ``ParameterSet`` reads the vector from a robot file's contents (a dict as ``RobotConfig.model_dump``
gives it) and writes a vector back into a copy; ``robot`` builds the Robot that a vector describes,
exactly as loading the written file would.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError
from ...robot.config import parse_config
from ...robot.model import Robot

__all__ = ["GROUPS", "DEFAULT_GROUPS", "GROUP_SCALES", "POSITIVE", "ParameterSet", "pinned_dict"]

# Components per band and a typical size (m) used to scale the fit and the perturbations.
GROUPS: dict[str, tuple[str, ...]] = {
    "base_joint": ("x", "y", "z"),
    "platform_joint": ("x", "y", "z"),
    "zero_offset": ("",),
    "core_radius": ("",),
    "thickness": ("",),
    "total_length": ("",),
    "youngs_modulus": ("",),
}
GROUP_SCALES: dict[str, float] = {
    "base_joint": 1e-3, "platform_joint": 1e-3, "zero_offset": 1e-3,
    "core_radius": 1e-4, "thickness": 1e-5, "total_length": 1e-3, "youngs_modulus": 1e10,
}
# Groups whose value must stay positive (the fit keeps them above a fifth of the nominal).
POSITIVE = ("core_radius", "thickness", "total_length", "youngs_modulus")
DEFAULT_GROUPS = ("base_joint", "platform_joint", "zero_offset", "core_radius", "thickness")


def pinned_dict(robot: Robot) -> dict[str, Any]:
    """The robot's file contents with each band's nominal radius written out.

    The nominal radius converts encoder counts to motor length (the controller's EFAC), a setting
    rather than a physical quantity. Left to its default it would follow the wound radius at home and
    so move with the core radius and thickness being identified; pinning it keeps the count scale fixed.
    """
    raw = robot.config.model_dump()
    raw["bands"] = [{**band, "nominal_radius": float(robot.nominal_radius[i])} for i, band in enumerate(raw["bands"])]
    return raw


@dataclass(frozen=True)
class ParameterSet:
    """Which band fields a calibration identifies, in a fixed order.

    Parameters
    ----------
    groups : tuple of str
        Group names from ``GROUPS``; each contributes its components for bands 1..6.
    """

    groups: tuple[str, ...] = DEFAULT_GROUPS

    def __post_init__(self) -> None:
        unknown = [g for g in self.groups if g not in GROUPS]
        if unknown or not self.groups or len(set(self.groups)) != len(self.groups):
            raise InputError(f"calibration groups {list(self.groups)}: give distinct names from "
                             f"{', '.join(GROUPS)}")

    @property
    def entries(self) -> list[tuple[str, int, int]]:
        """(group, band index, component index) of each parameter, in vector order."""
        return [(g, i, k) for g in self.groups for i in range(6) for k in range(len(GROUPS[g]))]

    @property
    def names(self) -> list[str]:
        """Parameter names as field paths, e.g. ``bands[2].base_joint[x]`` or ``bands[0].zero_offset``."""
        return [f"bands[{i}].{g}" + (f"[{GROUPS[g][k]}]" if GROUPS[g][k] else "") for g, i, k in self.entries]

    @property
    def scales(self) -> NDArray[np.float64]:
        """Typical size of each parameter in its unit (the fit works in these units)."""
        return np.array([GROUP_SCALES[g] for g, _, _ in self.entries])

    def __len__(self) -> int:
        return len(self.entries)

    def vector(self, raw: dict[str, Any]) -> NDArray[np.float64]:
        """Parameter values (SI) read from a robot file's contents."""
        out = []
        for g, i, k in self.entries:
            value = raw["bands"][i][g]
            out.append(float(value[k]) if len(GROUPS[g]) > 1 else float(value))
        return np.array(out)

    def apply(self, raw: dict[str, Any], values: NDArray[np.float64]) -> dict[str, Any]:
        """A copy of the robot file's contents with the parameters set to ``values`` (SI)."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape != (len(self),) or not np.all(np.isfinite(values)):
            raise InputError(f"parameter values: shape {values.shape}; give {len(self)} finite values (m, Pa)")
        out = copy.deepcopy(raw)
        bands = out["bands"]
        for (g, i, k), v in zip(self.entries, values):
            if len(GROUPS[g]) > 1:
                point = list(bands[i][g])
                point[k] = float(v)
                bands[i][g] = tuple(point)
            else:
                bands[i][g] = float(v)
        return out

    def robot(self, raw: dict[str, Any], values: NDArray[np.float64], source: str | None = None) -> Robot:
        """The Robot described by ``raw`` with the parameters set to ``values`` (validated as a file is).

        Raises
        ------
        ConfigError
            If the values make the robot file invalid (e.g. a non-positive thickness).
        """
        return Robot(parse_config(self.apply(raw, values), source), source)
