"""Motion programs: a TOML file of steps, validated with pydantic, checked as a whole, then run.

A program is a list of ``[[steps]]``, each with a ``type``:

``move``     PTP to ``pose_mm_deg`` [X Y Z mm, A B C deg]; ``frame`` = ``home`` (offset from the home
             pose, default), ``absolute`` or ``relative`` (from where the previous step ended);
             optional ``shaper = {kind, freq_hz, damping}``
``path``     through ``poses_mm_deg`` (a list of poses, same ``frame`` rule; ``relative`` chains each on
             the previous), optional ``blend_mm`` and ``pass_fraction``
``circle``   ``radius_mm`` around ``centre_mm_deg`` (frame rule) in the plane square to ``normal``,
             ``turns``, ``start_angle_deg``; a PTP to the circle's start comes first if needed
``pivot``    rotate by ``angle_deg`` about ``axis`` through ``pivot_mm`` (platform frame, a tool tip)
``dwell``    ``seconds`` of controller time
``wait``     until the ACSPL+ expression ``condition`` is non-zero (a controller variable or global),
             at most ``timeout_s``; ``on_timeout`` = ``fail`` or ``continue``; without a condition
             it simply waits ``timeout_s``
``limits``   change the pose limits from here on (same keys as the top-level ``[limits]``)
``record``   ``action = "start"`` with ``channels`` (and optional ``path``, ``period_s``), or ``"stop"``

Top level: ``name``, ``mode`` (``controller`` | ``host``), ``on_violation`` (``scale`` | ``refuse``),
``[limits]`` in mm/s, mm/s², mm/s³, deg/s, deg/s², deg/s³ (key names carry the unit).

``check_program`` is the dry run: it plans every motion step from where the previous one ends,
with the limits in force there, and checks it (reachability, pose and band-space limits, forces);
a failing step makes the whole program refused (``ProgramRefusedError`` names each failing step)
before anything moves. ``run_program`` then runs the checked plans.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Callable, Literal, Union

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..control.channels import parse_channel
from ..errors import ConfigError, HexabandError
from ..robot import Robot
from .execution import execute, mode_problem
from .limits import BandLimits, PoseLimits
from .pathplan import plan_curve, plan_path
from .paths import circle, pivot_rotation
from .plan import Plan, shape_plan
from .ptp import plan_ptp
from .shaping import shaper

__all__ = ["Program", "load_program", "parse_program", "check_program", "run_program", "CheckedProgram",
           "CheckedStep", "StepResult", "ProgramResult", "ProgramRefusedError"]

# Load-time ranges (no real program needs more; non-finite numbers are refused everywhere).
MM = Annotated[float, Field(ge=-1e5, le=1e5)]               # ±100 m
DEG = Annotated[float, Field(ge=-3600.0, le=3600.0)]        # ±10 turns
SECONDS = Annotated[float, Field(ge=0, le=86400.0)]          # up to a day
Vec3 = tuple[float, float, float]
Point3 = tuple[MM, MM, MM]
Pose6 = tuple[MM, MM, MM, DEG, DEG, DEG]
Frame = Literal["home", "absolute", "relative"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class LimitsSpec(_Strict):
    """Pose limits in user units; unset keys keep their value."""

    translation_velocity_mm_s: Annotated[float, Field(gt=0, le=1e5)] | None = None
    translation_acceleration_mm_s2: Annotated[float, Field(gt=0, le=1e7)] | None = None
    translation_jerk_mm_s3: Annotated[float, Field(gt=0, le=1e10)] | None = None
    rotation_velocity_deg_s: Annotated[float, Field(gt=0, le=1e5)] | None = None
    rotation_acceleration_deg_s2: Annotated[float, Field(gt=0, le=1e7)] | None = None
    rotation_jerk_deg_s3: Annotated[float, Field(gt=0, le=1e10)] | None = None

    def apply(self, limits: PoseLimits) -> PoseLimits:
        changes = {}
        for key in LimitsSpec.model_fields:
            value = getattr(self, key)
            if value is None:
                continue
            name = key.rsplit("_", 2)[0]
            changes[name] = value * 1e-3 if key.startswith("translation") else math.radians(value)
        return limits.updated(**changes)


class ShaperSpec(_Strict):
    kind: Literal["zv", "zvd", "ei"]
    freq_hz: Annotated[float, Field(gt=0, le=1e4)]
    damping: Annotated[float, Field(ge=0, lt=1)] = 0.0


class MoveStep(_Strict):
    type: Literal["move"]
    name: str | None = None
    pose_mm_deg: Pose6
    frame: Frame = "home"
    shaper: ShaperSpec | None = None


class PathStep(_Strict):
    type: Literal["path"]
    name: str | None = None
    poses_mm_deg: Annotated[list[Pose6], Field(min_length=1)]
    frame: Frame = "home"
    blend_mm: Annotated[float, Field(ge=0, le=1e4)] = 0.0
    pass_fraction: Annotated[float, Field(ge=0, le=1)] | None = None


class CircleStep(_Strict):
    type: Literal["circle"]
    name: str | None = None
    centre_mm_deg: Pose6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    frame: Frame = "home"
    radius_mm: Annotated[float, Field(gt=0, le=1e4)]
    normal: Vec3 = (0.0, 0.0, 1.0)
    turns: Annotated[float, Field(ge=-1000, le=1000)] = 1.0
    start_angle_deg: DEG = 0.0

    @model_validator(mode="after")
    def _turns(self) -> "CircleStep":
        if self.turns == 0 or not math.isfinite(self.turns):
            raise ValueError(f"turns: {self.turns}; give a finite, non-zero number of turns")
        if np.linalg.norm(self.normal) < 1e-12:
            raise ValueError(f"normal: {list(self.normal)} has no direction")
        return self


class PivotStep(_Strict):
    type: Literal["pivot"]
    name: str | None = None
    pivot_mm: Point3
    axis: Vec3
    angle_deg: DEG

    @model_validator(mode="after")
    def _axis(self) -> "PivotStep":
        if np.linalg.norm(self.axis) < 1e-12:
            raise ValueError(f"axis: {list(self.axis)} has no direction")
        return self


class DwellStep(_Strict):
    type: Literal["dwell"]
    name: str | None = None
    seconds: SECONDS


class WaitStep(_Strict):
    type: Literal["wait"]
    name: str | None = None
    condition: str | None = None
    timeout_s: Annotated[float, Field(gt=0, le=86400.0)]
    on_timeout: Literal["fail", "continue"] = "fail"


class LimitsStep(LimitsSpec):
    type: Literal["limits"]
    name: str | None = None


class RecordStep(_Strict):
    type: Literal["record"]
    name: str | None = None
    action: Literal["start", "stop"]
    channels: list[str] | None = None
    path: str | None = None
    period_s: Annotated[float, Field(gt=0, le=60.0)] | None = None

    @model_validator(mode="after")
    def _channels(self) -> "RecordStep":
        if self.action == "start" and not self.channels:
            raise ValueError("record start needs channels, e.g. channels = [\"time\", \"pose(x)\"]")
        if self.action == "stop" and (self.channels or self.path):
            raise ValueError("record stop takes no channels or path")
        return self


Step = Annotated[Union[MoveStep, PathStep, CircleStep, PivotStep, DwellStep, WaitStep, LimitsStep, RecordStep],
                 Field(discriminator="type")]
MOTION_TYPES = ("move", "path", "circle", "pivot")


class Program(_Strict):
    """A motion program (see the module docstring)."""

    name: str = "program"
    mode: Literal["controller", "host"] = "controller"
    on_violation: Literal["scale", "refuse"] = "scale"
    limits: LimitsSpec = LimitsSpec()
    steps: Annotated[list[Step], Field(min_length=1)]


def _where(loc: tuple[Any, ...], raw: dict) -> str:
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
            if i > 0 and loc[i - 1] == "steps":
                steps = raw.get("steps") or []
                step = steps[part] if part < len(steps) and isinstance(steps[part], dict) else {}
                label = step.get("name") or step.get("type")
                if label:
                    out += f" ({label})"
        elif i >= 2 and isinstance(loc[i - 1], int) and loc[i - 2] == "steps":
            continue   # the discriminator's own level (the step type)
        else:
            out += ("." if out else "") + str(part)
    return out


def parse_program(raw: dict, source: str | None = None) -> Program:
    """Validate a program's contents; ConfigError names each bad field by step (``steps[2] (move).pose_mm_deg``)."""
    try:
        return Program.model_validate(raw)
    except ValidationError as exc:
        problems = [(_where(tuple(e["loc"]), raw), f"{e['msg']} (got {e.get('input')!r})") for e in exc.errors()]
        raise ConfigError(problems, source, "motion program") from None


def load_program(path: str | Path) -> Program:
    """Read and validate a program file (TOML)."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError([("", f"cannot read {path}: {exc.strerror}")], str(path), "motion program") from None
    except UnicodeDecodeError as exc:
        raise ConfigError([("", f"not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start}); "
                                "a program is TOML text")], str(path), "motion program") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([("", f"not valid TOML: {exc}")], str(path), "motion program") from None
    return parse_program(raw, str(path))


# ----- the dry run ------------------------------------------------------------------------------
class ProgramRefusedError(HexabandError):
    """The dry run found steps that cannot run; ``failures`` lists (step label, reasons)."""

    def __init__(self, program: str, failures: list[tuple[str, list[str]]]):
        self.failures = failures
        lines = [f"  {label}:" + "".join(f"\n    - {reason}" for reason in reasons) for label, reasons in failures]
        super().__init__(f"program {program!r} refused, nothing moved:\n" + "\n".join(lines))


@dataclass
class CheckedStep:
    """One step after the dry run: its label, the plans it will run (approach first) and any problems."""

    index: int
    step: Any
    label: str
    plans: list[Plan] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    limits: PoseLimits | None = None

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def duration(self) -> float:
        """s the step is planned to take (a wait: at most its timeout)."""
        extra = getattr(self.step, "seconds", 0.0) + getattr(self.step, "timeout_s", 0.0)
        return sum(p.duration for p in self.plans) + extra


@dataclass
class CheckedProgram:
    program: Program
    steps: list[CheckedStep]
    start: NDArray[np.float64]

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.steps)


def _si(pose_mm_deg: Any) -> NDArray[np.float64]:
    p = np.asarray(pose_mm_deg, dtype=np.float64)
    return np.concatenate([p[:3] * 1e-3, np.radians(p[3:])])


def _resolve(pose: Any, frame: str, robot: Robot, previous: NDArray[np.float64]) -> NDArray[np.float64]:
    offset = _si(pose)
    return {"home": robot.home_pose + offset, "absolute": offset, "relative": previous + offset}[frame]


def _label(index: int, step: Any) -> str:
    return f"steps[{index}] ({step.name or step.type})"


def _motion_plans(robot: Robot, step: Any, here: NDArray[np.float64], limits: PoseLimits, band: BandLimits,
                  how: str) -> list[Plan]:
    """The plans of one motion step starting at ``here``."""
    if step.type == "move":
        target = _resolve(step.pose_mm_deg, step.frame, robot, here)
        plan = plan_ptp(robot, here, target, limits, band, how)
        if step.shaper is not None and plan.ok:
            plan = shape_plan(robot, plan, *shaper(step.shaper.kind, step.shaper.freq_hz, step.shaper.damping), band)
        return [plan]
    if step.type == "path":
        points, last = [here], here
        for pose in step.poses_mm_deg:
            last = _resolve(pose, step.frame, robot, last)
            if np.max(np.abs(last - points[-1])) > 1e-12:      # a waypoint where the platform already is
                points.append(last)
        if len(points) == 1:
            return [plan_ptp(robot, here, here, limits, band, how)]
        return [plan_path(robot, np.array(points), limits, step.blend_mm * 1e-3, step.pass_fraction, band, how)]
    if step.type == "circle":
        centre = _resolve(step.centre_mm_deg, step.frame, robot, here)
        curve = circle(centre, step.radius_mm * 1e-3, step.normal, math.radians(step.start_angle_deg), step.turns)
    else:
        curve = pivot_rotation(here, np.asarray(step.pivot_mm) * 1e-3, step.axis, math.radians(step.angle_deg))
    plans = []
    if np.max(np.abs(curve.start - here)) > 1e-9:
        plans.append(plan_ptp(robot, here, curve.start, limits, band, how))
    return plans + [plan_curve(robot, curve, limits, band, how)]


def check_program(robot: Robot, program: Program, start: NDArray[np.float64] | None = None,
                  band_limits: BandLimits | None = None, controller: Any = None) -> CheckedProgram:
    """The dry run: plan and check every step from where the previous one ends; nothing moves.

    Parameters
    ----------
    robot : Robot
    program : Program
    start : ndarray (6,), optional
        Pose the program starts from (m, rad): the controller's pose command; default home.
    band_limits : BandLimits, optional
    controller : Controller, optional
        The controller the program will run on: what it cannot do is refused too, from its
        ``capabilities`` (channels a record step asks for) and the program's mode. None: not
        checked.

    Raises
    ------
    ProgramRefusedError
        Naming every step that would fail, with the reasons (limit, value, time in the step).
    """
    here = robot.home_pose.copy() if start is None else np.asarray(start, dtype=np.float64)
    limits = program.limits.apply(PoseLimits())
    band = band_limits or BandLimits.from_robot(robot)
    recording = False
    checked: list[CheckedStep] = []
    for index, step in enumerate(program.steps):
        item = CheckedStep(index, step, _label(index, step), limits=limits)
        checked.append(item)
        try:
            if step.type in MOTION_TYPES:
                item.plans = _motion_plans(robot, step, here, limits, band, program.on_violation)
                if controller is not None:
                    item.problems += sorted({problem for p in item.plans
                                             if (problem := mode_problem(controller, program.mode, p.kind))})
                for plan in item.plans:
                    item.problems += [str(v) for v in plan.violations] if not plan.ok else []
                if item.ok:
                    here = item.plans[-1].end.copy()
            elif step.type == "limits":
                limits = step.apply(limits)
                item.limits = limits
            elif step.type == "record":
                if step.action == "start":
                    if recording:
                        item.problems.append("a recording is already running; stop it first")
                    for channel in step.channels:
                        parse_channel(channel)
                    problem = None if controller is None else \
                        controller.capabilities.recording_problem(step.channels)
                    if problem is not None:
                        item.problems.append(problem)
                    recording = True
                else:
                    if not recording:
                        item.problems.append("no recording is running")
                    recording = False
            elif step.type == "wait" and step.condition is not None:
                from ..acspl.parser import parse_expression

                parse_expression(step.condition)
        except HexabandError as exc:
            item.problems.append(str(exc).replace("\n", " "))
    failures = [(s.label, s.problems) for s in checked if s.problems]
    if failures:
        raise ProgramRefusedError(program.name, failures)
    return CheckedProgram(program, checked, robot.home_pose.copy() if start is None else np.asarray(start))


# ----- running ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class StepResult:
    """What one step did: label, ``ok``, controller seconds, time scaling of its motion (1 = as asked),
    the largest tracking error (mm, NaN if not measured) and a message."""

    index: int
    type: str
    label: str
    ok: bool
    duration_s: float
    scale: float
    max_tracking_error_mm: float
    message: str = ""


@dataclass(frozen=True)
class ProgramResult:
    ok: bool
    steps: list[StepResult]
    max_tracking_error_mm: float


def _recorded(recording: Any) -> str:
    """What a stopped recording kept: the file it wrote and how many samples."""
    samples = len(next(iter(recording.data.values()), []))
    return f"wrote {recording.path} ({samples} samples)" if recording.path else f"kept {samples} samples in memory"


def _condition(ctl: Any, expression: str) -> bool:
    return float(ctl.read(expression)) != 0.0


def run_program(ctl: Any, checked: CheckedProgram,
                on_progress: Callable[[CheckedStep, float], None] | None = None) -> ProgramResult:
    """Run a checked program on an enabled controller whose pose command is the dry run's start.

    Steps run in order; a failing step (a fault, a wait that timed out with ``on_timeout = "fail"``)
    stops the program and is the last entry of ``steps``.
    """
    mode = checked.program.mode
    results: list[StepResult] = []
    recording = None
    tracking: list[float] = []
    try:
        for item in checked.steps:
            step, started = item.step, ctl.time

            def report(fraction: float, item: CheckedStep = item) -> None:
                if on_progress is not None:
                    on_progress(item, fraction)

            ok, message, errors, scale = True, "", [], 1.0
            try:
                if step.type in MOTION_TYPES:
                    for k, plan in enumerate(item.plans):
                        done = execute(ctl, plan, mode,
                                       progress=lambda f, k=k: report((k + f) / len(item.plans)))
                        errors.append(done.max_tracking_error_m * 1e3)
                        scale = min(scale, plan.scale)
                elif step.type == "dwell":
                    ctl.sleep(step.seconds)
                elif step.type == "wait":
                    end = ctl.time + step.timeout_s
                    met = False
                    while ctl.time < end - 1e-9:
                        if step.condition is not None and _condition(ctl, step.condition):
                            met = True
                            break
                        ctl.sleep(min(0.01, end - ctl.time))
                        report(1.0 - (end - ctl.time) / step.timeout_s)
                    if step.condition is not None and not met:
                        met = _condition(ctl, step.condition)
                        if not met:
                            message = f"{step.condition!r} still false after {step.timeout_s} s"
                            ok = step.on_timeout == "continue"
                elif step.type == "record":
                    if step.action == "start":
                        recording = ctl.record(step.channels, period=step.period_s, path=step.path)
                        where = f"to {recording.path}" if recording.path else "in memory (no path: not kept)"
                        message = f"recording {len(step.channels)} channel(s) {where}"
                    elif recording is not None:
                        recording.stop()
                        message = _recorded(recording)
                        recording = None
            except HexabandError as exc:
                ok, message = False, str(exc)
            finite = [e for e in errors if math.isfinite(e)]
            error = max(finite) if finite else math.nan
            tracking += finite
            report(1.0)
            results.append(StepResult(item.index, step.type, item.label, ok, ctl.time - started, scale, error, message))
            if not ok:
                break
    finally:
        if recording is not None:
            recording.stop()
    worst = max(tracking) if tracking else math.nan
    return ProgramResult(all(r.ok for r in results) and len(results) == len(checked.steps), results, worst)
