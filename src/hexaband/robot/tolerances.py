"""As-built robots: a robot file drawn from tolerances, as a machine built to it would turn out.

A tolerance file (TOML) has one table per field of the robot file, each a distribution (``uniform``
within ±half-width or ``normal`` with standard deviation σ) of an ``absolute`` deviation (the
field's SI unit; per component of a point) or a ``relative`` one (a fraction of the nominal value).
Band fields: ``base_joint``, ``platform_joint``, ``core_radius``, ``thickness``, ``zero_offset``,
``youngs_modulus``, ``total_length``, ``width``; platform fields: ``mass``, ``centre_of_mass``.
The packaged ``robots/tolerances.toml`` holds ordinary machining tolerances.

The drawn file keeps the nominal file's count scale (each band's nominal radius written out: it is a
controller setting, not a dimension of the machine), its wiring, limits and home pose.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, InputError

__all__ = ["Tolerance", "BAND_FIELDS", "PLATFORM_FIELDS", "default_tolerances_path", "load_tolerances",
           "perturb_raw"]

BAND_FIELDS = ("base_joint", "platform_joint", "core_radius", "thickness", "zero_offset", "youngs_modulus",
               "total_length", "width")
PLATFORM_FIELDS = ("mass", "centre_of_mass")
DISTRIBUTIONS = ("uniform", "normal")


@dataclass(frozen=True)
class Tolerance:
    """One field's distribution: ``kind`` uniform (±width) or normal (σ = width), ``width`` in the
    field's SI unit when ``relative`` is False, else a fraction of the nominal value."""

    kind: str
    width: float
    relative: bool

    def draw(self, nominal: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Values drawn around ``nominal`` (any shape), same unit."""
        unit = rng.uniform(-1.0, 1.0, nominal.shape) if self.kind == "uniform" else rng.normal(size=nominal.shape)
        scale = self.width * (np.abs(nominal) if self.relative else 1.0)
        return nominal + unit * scale


def default_tolerances_path() -> Path:
    """Path of the packaged tolerance file (ordinary machining tolerances)."""
    return Path(str(resources.files("hexaband") / "robots" / "tolerances.toml"))


def load_tolerances(path: str | Path | None = None) -> dict[str, Tolerance]:
    """Read a tolerance file (default the packaged one).

    Raises
    ------
    ConfigError
        Naming the table and key: unknown field, distribution or key, a width that is not a finite
        number ≥ 0, or both or neither of ``absolute`` and ``relative``.
    """
    path = default_tolerances_path() if path is None else Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError([("", f"cannot read the file: {exc.strerror}")], str(path)) from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError([("", f"not a TOML tolerance file: {exc}")], str(path)) from None
    problems: list[tuple[str, str]] = []
    out: dict[str, Tolerance] = {}
    allowed = BAND_FIELDS + PLATFORM_FIELDS
    for name, table in raw.items():
        if name not in allowed or not isinstance(table, dict):
            problems.append((name, f"not a tolerance table; allowed: {', '.join(allowed)}"))
            continue
        extra = sorted(set(table) - {"distribution", "absolute", "relative"})
        if extra:
            problems.append((f"{name}.{extra[0]}", "unknown key; allowed: distribution, absolute, relative"))
        kind = table.get("distribution", "uniform")
        if kind not in DISTRIBUTIONS:
            problems.append((f"{name}.distribution", f"{kind!r}; allowed: {', '.join(DISTRIBUTIONS)}"))
        given = [k for k in ("absolute", "relative") if k in table]
        if len(given) != 1:
            problems.append((name, "give exactly one of absolute (SI unit of the field) and relative (fraction)"))
            continue
        width = table[given[0]]
        if isinstance(width, bool) or not isinstance(width, (int, float)) or not np.isfinite(width) or width < 0:
            problems.append((f"{name}.{given[0]}", f"{width!r}; give a finite number ≥ 0"))
            continue
        out[name] = Tolerance(str(kind), float(width), given[0] == "relative")
    if problems:
        raise ConfigError(problems, str(path))
    return out


def perturb_raw(raw: dict[str, Any], tolerances: dict[str, Tolerance], seed: int) -> dict[str, Any]:
    """A robot file's contents (``calibration.params.pinned_dict`` form: nominal radii written out) with
    every toleranced field drawn once, seeded; fields in a fixed order so a seed names one machine."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed {seed!r}: give a whole number ≥ 0")
    rng = np.random.default_rng(int(seed))
    out = copy.deepcopy(raw)
    for name in BAND_FIELDS:
        if name not in tolerances:
            continue
        for band in out["bands"]:
            value = tolerances[name].draw(np.asarray(band[name], dtype=np.float64), rng)
            band[name] = tuple(float(v) for v in value) if value.ndim else float(value)
    for name in PLATFORM_FIELDS:
        if name in tolerances:
            value = tolerances[name].draw(np.asarray(out["platform"][name], dtype=np.float64), rng)
            out["platform"][name] = tuple(float(v) for v in value) if value.ndim else float(value)
    return out
