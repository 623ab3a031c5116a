"""The robot file: a TOML schema validated with pydantic, SI units throughout.

A robot file names the six bands' joints, drums and transmissions, the platform's inertia,
the joint limits and the home pose. ``[band_defaults]`` holds values shared by all bands;
each ``[[bands]]`` entry may override any of them. Errors name the field path
(``bands[2].thickness``), the value found and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    FiniteFloat,
    PositiveFloat,
    PositiveInt,
    ValidationError,
    model_validator,
)

from ..errors import ConfigError

__all__ = ["BandConfig", "PlatformConfig", "LimitsConfig", "ControllerConfig", "RobotConfig", "load_config", "parse_config"]

Vector3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]


def _nonzero(v: Vector3) -> Vector3:
    if math.hypot(*v) < 1e-12:
        raise ValueError(f"direction vector {list(v)} has zero length; give a non-zero vector")
    return v


Direction3 = Annotated[Vector3, AfterValidator(_nonzero)]


def _ordered(v: tuple[float, float]) -> tuple[float, float]:
    if not v[0] < v[1]:
        raise ValueError(f"range [{v[0]}, {v[1]}] must have min < max")
    return v


Range = Annotated[tuple[FiniteFloat, FiniteFloat], AfterValidator(_ordered)]


def _within(lo: float, hi: float, unit: str, what: str = "physical range"):
    """A validator keeping a value (or each of a range's ends) in [lo, hi]: what a real machine can have."""
    def check(v: Any) -> Any:
        values = v if isinstance(v, tuple) else (v,)
        if any(not lo <= x <= hi for x in values):
            shown = f"[{', '.join(f'{x:g}' for x in v)}]" if isinstance(v, tuple) else f"{v:g}"
            message = f"{shown} {unit} is outside the {what} {lo:g} … {hi:g} {unit}"
            raise ValueError(message.replace("  ", " ").strip())
        return v
    return AfterValidator(check)


# A machine's points lie within a kilometre of its origin and the gravity it stands in is at most
# ten g; beyond, the geometry's squares overflow before any check could name the field.
Point3 = Annotated[Vector3, _within(-1000.0, 1000.0, "m", "range of a machine's coordinates")]
Gravity3 = Annotated[Vector3, _within(-100.0, 100.0, "m/s²", "range of a gravity field (each component)")]
Axis3 = Annotated[Direction3, _within(-1e6, 1e6, "", "range of a direction's components")]


def _plausible_pose(v: tuple[float, ...]) -> tuple[float, ...]:
    if any(abs(x) > 1000.0 for x in v[:3]) or any(abs(x) > 2.0 * PI for x in v[3:]):
        raise ValueError(f"{list(v)}: give x, y, z within ±1000 m and a, b, c within ±2π rad")
    return v


Pose6 = Annotated[tuple[FiniteFloat, FiniteFloat, FiniteFloat, FiniteFloat, FiniteFloat, FiniteFloat],
                  AfterValidator(_plausible_pose)]
InertiaRow3 = Annotated[Vector3, _within(-1e12, 1e12, "kg·m²", "range of an inertia's entries")]


def _positive_range(v: tuple[float, float]) -> tuple[float, float]:
    if v[0] <= 0:
        raise ValueError(f"[{v[0]:g}, {v[1]:g}]: the minimum must be > 0 (a band carries tension only, and at "
                         "zero tension it goes slack)")
    return v


PI = math.pi
ELASTIC_STRAIN = 0.01   # bending strain t/(2·r0) a band takes elastically: spring steel's order (hexaband's bound)
ELASTIC_STRESS = 3e9    # Pa: or this stress (E·strain), for soft materials that stay elastic further
SCALE_FACTOR = 20.0     # joints further out than this many longest free lengths: the file is not in m


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class BandConfig(_Strict):
    """One band: its joints, hinge, drum, band material and transmission (SI units)."""

    base_joint: Point3 = Field(description="m, base frame: point on the hinge axis where the ideal band starts (b_i)")
    platform_joint: Point3 = Field(description="m, platform frame: centre of the ball joint (p_i)")
    hinge_axis: Axis3 | None = Field(
        None, description="unit vector, base frame: swivel axis of the motor seat (normalised on load); "
        "default: horizontal and perpendicular to the band at the home pose")
    swivel_reference: Axis3 | None = Field(
        None, description="vector, base frame: in-plane band direction at swivel angle 0 (made perpendicular "
        "to the hinge axis on load); default: the band direction at the home pose")
    ball_axis: Axis3 | None = Field(
        None, description="vector, platform frame: axis of the ball joint's cone; default: along the band "
        "towards the base at the home pose")
    drum_centre: tuple[FiniteFloat, FiniteFloat] | None = Field(
        None, description="m, seat frame [along the hinge axis, across it towards the band]: drum centre; "
        "the band leaves the drum on its +hinge side; default [-core_radius, 0]")
    core_radius: Annotated[PositiveFloat, _within(1e-3, 1.0, "m")] = Field(
        description="m: effective drum radius with no band wound (r0), 1 mm … 1 m")
    thickness: Annotated[PositiveFloat, _within(1e-6, 0.01, "m")] = Field(
        description="m: band thickness t, 1 µm … 10 mm and below the core radius; each drum turn adds t to the "
        "radius")
    width: Annotated[PositiveFloat, _within(1e-4, 0.5, "m")] = Field(description="m: band width, 0.1 mm … 0.5 m")
    youngs_modulus: Annotated[PositiveFloat, _within(1e8, 1.2e12, "Pa")] = Field(
        description="Pa: band Young's modulus E, 0.1 GPa (polymers) … 1200 GPa (diamond)")
    total_length: Annotated[PositiveFloat, _within(1e-3, 1000.0, "m")] = Field(
        description="m: band length from its anchor on the drum core to the ball joint, 1 mm … 1 km")
    zero_offset: FiniteFloat = Field(0.0, description="m: motor length (band at nominal radius) at encoder count 0")
    nominal_radius: PositiveFloat | None = Field(
        None, description="m: drum radius that converts motor angle to motor length; default: the wound radius "
        "at the home pose")
    free_length: Annotated[Range, AfterValidator(_positive_range)] = Field(
        description="m [min, max]: allowed free band length from drum to ball joint, min > 0")
    force: Annotated[Range, AfterValidator(_positive_range), _within(1e-3, 1e6, "N")] = Field(
        description="N [f_min, f_max]: allowed band tension, 0 < f_min < f_max ≤ 1 MN")
    axis: Annotated[int, Field(ge=0, le=7)] = Field(description="controller axis 0..7 (X Y Z T A B C D) of this motor")
    belt_ratio: Annotated[PositiveFloat, _within(0.01, 1000.0, "", "range a servo drive can work with")] = Field(
        description="motor revolutions per drum revolution, 0.01 … 1000")
    counts_per_rev: Annotated[PositiveInt, _within(16, 2 ** 32, "counts/rev", "range of real encoders")] = Field(
        description="encoder counts per motor revolution, 16 … 2³²")
    direction: Literal[1, -1] = Field(1, description="+1: counts increase as the band pays out; -1: the reverse")
    # Drive and band dynamics (digital twin).
    rotor_inertia: PositiveFloat = Field(3.0e-5, description="kg·m² at the motor shaft: rotor and motor pulley")
    drum_inertia: PositiveFloat = Field(8.0e-5, description="kg·m² at the drum shaft: drum, pulley, wound band")
    viscous_friction: Annotated[float, Field(ge=0.0)] = Field(
        2.0e-5, description="N·m·s/rad at the motor shaft")
    coulomb_friction: Annotated[float, Field(ge=0.0)] = Field(0.005, description="N·m at the motor shaft")
    torque_limit: Annotated[PositiveFloat, _within(1e-4, 1e4, "N·m")] = Field(
        1.3, description="N·m: peak motor torque, 0.1 mN·m … 10 kN·m")
    band_damping: Annotated[float, Field(ge=0.0)] = Field(30.0, description="N·s/m: axial damping of the free band")
    # Servo loop gains in motor-length units (m of band at the nominal radius); None: derived, see sim.servo.
    position_gain: PositiveFloat | None = Field(None, description="1/s: velocity command per position error")
    velocity_gain: PositiveFloat | None = Field(None, description="N·m per m/s: torque per velocity error")
    velocity_integrator: Annotated[float, Field(ge=0.0)] | None = Field(
        None, description="Hz: corner of the velocity loop's PI")
    acceleration_feedforward: Annotated[float, Field(ge=0.0)] | None = Field(
        None, description="N·m per m/s²: torque per commanded acceleration")
    critical_position_error: PositiveFloat = Field(
        0.002, description="m: |PE| above this is a critical position error fault (CERRV)")
    # Thermal expansion (optional: a file without them has no thermal model).
    thermal_expansion: Annotated[float, Field(ge=0.0, le=1e-4)] | None = Field(
        None, description="1/K: linear expansion coefficient of the band (steel ≈ 11.5e-6), 0 … 1e-4; "
        "None: the band does not expand")
    drum_thermal_expansion: Annotated[float, Field(ge=0.0, le=1e-4)] | None = Field(
        None, description="1/K: linear expansion coefficient of the drum core (aluminium ≈ 23e-6), 0 … 1e-4; "
        "None: the drum does not expand")

    @model_validator(mode="after")
    def _lengths_fit(self) -> "BandConfig":
        if self.total_length <= self.free_length[1]:
            raise ValueError(
                f"total_length {self.total_length} m must exceed the largest free length "
                f"{self.free_length[1]} m, or the drum runs empty inside the allowed range")
        if self.thickness >= self.core_radius:
            raise ValueError(f"thickness {self.thickness:g} m must be below core_radius {self.core_radius:g} m: "
                             "a band as thick as its drum's core cannot be wound on it")
        if abs(self.zero_offset) > self.total_length:
            raise ValueError(f"zero_offset {self.zero_offset:g} m must lie within the band, |zero_offset| ≤ "
                             f"total_length {self.total_length:g} m")
        if self.nominal_radius is not None and not self.core_radius <= self.nominal_radius \
                <= self.core_radius + self.thickness * self.total_length / (2 * PI * self.core_radius):
            raise ValueError(f"nominal_radius {self.nominal_radius:g} m must lie between the core radius "
                             f"{self.core_radius:g} m and the radius with the whole band wound")
        # Band stress at the largest force: beyond ~3 GPa even spring steel breaks.
        stress = self.force[1] / (self.width * self.thickness)
        if stress > 3e9:
            raise ValueError(f"force max {self.force[1]:g} N on a {self.width:g} m × {self.thickness:g} m band is "
                             f"{stress / 1e9:.3g} GPa of stress; at most 3 GPa (spring steel breaks beyond)")
        # Motor length per count: finer than 1 nm or coarser than 0.1 mm is no servo's working range.
        per_count = 2 * PI * (self.nominal_radius or self.core_radius) / (self.belt_ratio * self.counts_per_rev)
        if not 1e-9 <= per_count <= 1e-4:
            raise ValueError(f"belt_ratio {self.belt_ratio:g} and counts_per_rev {self.counts_per_rev} give "
                             f"{per_count:.3g} m of band per encoder count; a servo works with 1e-09 … 0.0001 m")
        return self

    @model_validator(mode="after")
    def _bending_elastic(self) -> "BandConfig":
        # Wound on its core the band bends to strain t/(2·r0); past the elastic limit it stays bent.
        strain = self.thickness / (2 * self.core_radius)
        limit = max(ELASTIC_STRAIN, ELASTIC_STRESS / self.youngs_modulus)
        if strain > limit:
            raise ValueError(f"thickness {self.thickness:g} m on core_radius {self.core_radius:g} m bends the band to "
                             f"{strain:.3g} strain (t/(2·r0)); its elastic limit is {limit:.3g} (the larger of "
                             f"{ELASTIC_STRAIN:g} and {ELASTIC_STRESS / 1e9:g} GPa / youngs_modulus): a larger core "
                             "or a thinner band")
        return self


class PlatformConfig(_Strict):
    """The moving platform as a rigid body."""

    mass: Annotated[PositiveFloat, _within(1e-3, 1e5, "kg")] = Field(
        description="kg: platform mass with its payload, 1 g … 100 t")
    centre_of_mass: Point3 = Field((0.0, 0.0, 0.0), description="m, platform frame")
    inertia: tuple[InertiaRow3, InertiaRow3, InertiaRow3] = Field(
        description="kg·m², platform axes, about the centre of mass: symmetric positive-definite 3×3")

    @model_validator(mode="after")
    def _inertia_valid(self) -> "PlatformConfig":
        inertia = np.array(self.inertia)
        if not np.allclose(inertia, inertia.T, rtol=1e-9, atol=1e-12):
            raise ValueError(f"inertia {inertia.tolist()} kg·m² must be symmetric")
        principal = np.linalg.eigvalsh(inertia)
        if principal.min() <= 0.0:
            raise ValueError(f"inertia {inertia.tolist()} kg·m² must be positive-definite "
                             f"(principal moments {principal.tolist()})")
        # A rigid body's principal moments obey I1 ≤ I2 + I3 (and its permutations).
        if principal[2] > (principal[0] + principal[1]) * (1 + 1e-9):
            raise ValueError(f"inertia principal moments {[float(f'{m:.6g}') for m in principal]} kg·m² break the "
                             f"triangle inequality: {principal[2]:.6g} > {principal[0]:.6g} + {principal[1]:.6g}; "
                             "no rigid body has them")
        return self


class LimitsConfig(_Strict):
    """Joint and workspace limits used by reachability checks."""

    hinge_range: Annotated[Range, _within(-PI, PI, "rad", "range of a swivel angle")] = Field(
        description="rad [min, max]: swivel angle of each motor seat about its hinge axis, within ±π")
    ball_cone_half_angle: Annotated[float, Field(gt=0.0, le=math.pi)] = Field(
        description="rad: largest angle between a band and its ball joint's axis")
    band_clearance: Annotated[float, Field(ge=0.0)] = Field(
        0.0, description="m: smallest allowed distance between any two free bands")
    condition_max: Annotated[float, Field(gt=1.0)] = Field(
        description="largest allowed condition number of the scaled Jacobian")
    characteristic_length: PositiveFloat | None = Field(
        None, description="m: scales the Jacobian's angular columns; default: the platform joints' mean radius")


class ControllerConfig(_Strict):
    """Timing and sensors of the controller and its digital twin."""

    cycle_time: Annotated[float, Field(gt=0.0, le=0.1)] = Field(0.001, description="s: controller cycle (CTIME)")
    servo_rate: Annotated[float, Field(ge=1000.0, le=100000.0)] = Field(
        20000.0, description="Hz: servo loop rate; a whole number of servo ticks per cycle")
    accelerometer: Point3 = Field((0.0, 0.0, 0.0), description="m, platform frame: accelerometer position")
    velocity_filter: PositiveFloat = Field(
        2000.0, description="Hz: bandwidth of the tracking observer that estimates FVEL from the encoder")

    model_feedforward: bool = Field(
        True, description="add inverse-dynamics torque feed-forward through the bands to each servo "
        "(hexaband's choice; off: per-axis acceleration feed-forward only)")
    compensation: Literal["ideal", "winding", "full", "elastic", "thermal"] | None = Field(
        None, description="compensation level of the built-in CONNECT this file is meant for (a calibration "
        "writes the level it was fitted at); None: the twin's default, full")
    reference_temperature: Annotated[float, Field(ge=-100.0, le=200.0)] = Field(
        20.0, description="°C: temperature at which the file's lengths and radii hold, -100 … 200")
    temperature_noise: Annotated[float, Field(ge=0.0, le=10.0)] = Field(
        0.005, description="K: standard deviation of the temperature channel's reading (the twin's sensor; "
        "hexaband's choice)")
    temperature_lag: Annotated[float, Field(ge=0.0, le=3600.0)] = Field(
        2.0, description="s: time constant of the temperature sensor's first-order lag (hexaband's choice)")

    @model_validator(mode="after")
    def _whole_ticks(self) -> "ControllerConfig":
        ticks = self.cycle_time * self.servo_rate
        if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
            raise ValueError(f"cycle_time {self.cycle_time} s × servo_rate {self.servo_rate} Hz = {ticks:g} servo "
                             "ticks per cycle; it must be a whole number ≥ 1")
        return self


class RobotConfig(_Strict):
    """A whole robot file."""

    name: str = Field(description="a name for people")
    description: str = Field("", description="free text")
    gravity: Gravity3 = Field((0.0, 0.0, -9.81), description="m/s², base frame")
    home_pose: Pose6 = Field(
        description="[x, y, z, a, b, c] in m and rad, R = Rz(a)·Ry(b)·Rx(c): pose at start and after homing")
    platform: PlatformConfig
    limits: LimitsConfig
    controller: ControllerConfig = Field(default_factory=ControllerConfig)
    band_defaults: dict[str, Any] = Field(default_factory=dict, description="values shared by all [[bands]]")
    bands: Annotated[list[BandConfig], Field(min_length=6, max_length=6)] = Field(
        description="exactly six bands, band 1 first")

    @model_validator(mode="after")
    def _distinct(self) -> "RobotConfig":
        axes = [b.axis for b in self.bands]
        if len(set(axes)) != 6:
            raise ValueError(f"bands[*].axis {axes} must name six different controller axes")
        for key in ("base_joint", "platform_joint"):
            points = np.array([getattr(b, key) for b in self.bands])
            for i in range(6):
                for j in range(i + 1, 6):
                    if np.linalg.norm(points[i] - points[j]) < 1e-6:
                        raise ValueError(
                            f"bands[{i}].{key} and bands[{j}].{key} coincide at {points[i].tolist()} m; "
                            "joints must be at least 1e-6 m apart")
        return self

    @model_validator(mode="after")
    def _wound_drums_apart(self) -> "RobotConfig":
        # Each drum, its whole band wound, reaches r = sqrt(r0² + t·L/π) from its axis; the drums sit at
        # their base joints (within a core radius), so two of them must stand further apart than their
        # two full radii.
        points = np.array([b.base_joint for b in self.bands])
        full = [math.sqrt(b.core_radius ** 2 + b.thickness * b.total_length / PI) for b in self.bands]
        for i in range(6):
            for j in range(i + 1, 6):
                gap = float(np.linalg.norm(points[i] - points[j]))
                if gap < full[i] + full[j]:
                    raise ValueError(f"bands[{i}] and bands[{j}]: fully wound drums of radius {full[i]:.3g} m and "
                                     f"{full[j]:.3g} m (sqrt(r0² + t·total_length/π)) overlap, their base joints "
                                     f"{gap:.3g} m apart; shorten the bands or move the drums apart")
        return self

    @model_validator(mode="after")
    def _metre_scale(self) -> "RobotConfig":
        # A file written in mm has joints a thousand times further out than its bands are long.
        reach = max(float(np.abs(np.array(getattr(b, key))).max()) for b in self.bands
                    for key in ("base_joint", "platform_joint"))
        reach = max(reach, float(np.abs(np.array(self.home_pose[:3])).max()))
        longest = max(b.free_length[1] for b in self.bands)
        if reach > SCALE_FACTOR * longest:
            raise ValueError(f"positions look like millimetres: a joint or the home position lies {reach:g} m out, "
                             f"{reach / longest:.0f} times the longest free_length {longest:g} m; robot files "
                             "are in m")
        return self


_BAND_FIELDS = set(BandConfig.model_fields)


def _path(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _allowed_keys(parent: tuple[Any, ...]) -> list[str]:
    """Field names of the table at ``parent`` (a pydantic error location without its last part)."""
    sections = {"platform": PlatformConfig, "limits": LimitsConfig, "controller": ControllerConfig}
    if not parent:
        model: type[BaseModel] = RobotConfig
    elif parent[0] == "bands":
        model = BandConfig
    else:
        model = sections.get(str(parent[0]), RobotConfig)
    return sorted(model.model_fields)


def parse_config(raw: dict[str, Any], source: str | None = None) -> RobotConfig:
    """Validate a robot file already read into a dict.

    Parameters
    ----------
    raw : dict
        The TOML document as a dict.
    source : str, optional
        Where it came from, for error messages.

    Raises
    ------
    ConfigError
        Naming every invalid field with its path, value and what is allowed.
    """
    raw = dict(raw)
    defaults = raw.get("band_defaults", {})
    problems: list[tuple[str, str]] = []
    if not isinstance(defaults, dict):
        raise ConfigError([("band_defaults", f"must be a table, got {defaults!r}")], source)
    for key in defaults:
        if key not in _BAND_FIELDS:
            problems.append((f"band_defaults.{key}", f"unknown key; allowed: {', '.join(sorted(_BAND_FIELDS))}"))
    # Unknown defaults are reported once, here, and left out of the bands so the rest still validates.
    defaults = {k: v for k, v in defaults.items() if k in _BAND_FIELDS}
    bands = raw.get("bands")
    if isinstance(bands, list):
        raw["bands"] = [{**defaults, **b} if isinstance(b, dict) else b for b in bands]
    try:
        config = RobotConfig.model_validate(raw)
    except ValidationError as exc:
        for err in exc.errors():
            loc = tuple(err["loc"])
            message = err["msg"].removeprefix("Value error, ")
            if err["type"] == "extra_forbidden":
                message = f"unknown key; allowed: {', '.join(_allowed_keys(loc[:-1]))}"
            elif "input" in err and not isinstance(err["input"], dict) and err["type"] != "value_error":
                message += f" (got {err['input']!r})"
            if len(loc) >= 3 and loc[0] == "bands" and isinstance(bands, list) and isinstance(loc[1], int):
                entry = bands[loc[1]] if loc[1] < len(bands) else {}
                if isinstance(entry, dict) and loc[2] in defaults and loc[2] not in entry:
                    message += " [value from band_defaults]"
            problems.append((_path(loc), message))
        raise ConfigError(problems, source) from None
    if problems:
        raise ConfigError(problems, source)
    return config


def load_config(path: str | Path) -> RobotConfig:
    """Read and validate a robot file (TOML).

    Raises
    ------
    ConfigError
        If the file cannot be read, is not TOML, or fails validation.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError([("", f"cannot read the file: {exc.strerror}")], str(path)) from None
    except UnicodeDecodeError as exc:
        raise ConfigError([("", f"not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start}); "
                                "a robot file is TOML text")], str(path)) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([("", f"not valid TOML: {exc}")], str(path)) from None
    return parse_config(raw, str(path))
