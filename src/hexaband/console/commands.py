"""The console's commands as they arrive from the browser, validated before anything is sent.

Every message is ``{"id": ..., "cmd": NAME, ...arguments}``; arguments are in the operator's units
(mm, deg, mm/s, deg/s, %) and checked here for type (strictly: ``"1"`` is not a number, ``true`` is
not 1), finiteness and range, then by the console against the controller (profile velocities,
reachability) exactly as the Controller API checks them. Jog steps and speeds are positive: the
direction comes from the button (``direction`` ±1) alone. A refused command raises
:class:`CommandRefusedError` with the reason, and nothing is sent.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, field_validator

from ..errors import HexabandError

__all__ = ["CommandRefusedError", "parse_command", "Command", "MAX_JOG_STEP_MM", "MAX_JOG_STEP_DEG",
           "POSE_AXIS_NAMES", "MAX_PROGRAM_CHARS", "MAX_SCOPE_CHANNELS", "MAX_OVERRIDE_PERCENT", "BUFFER_COUNT"]

POSE_AXIS_NAMES = ("x", "y", "z", "a", "b", "c")
MAX_JOG_STEP_MM = 50.0       # mm: largest jog increment of x, y, z (a console setting)
MAX_JOG_STEP_DEG = 10.0      # deg: largest jog increment of a, b, c
MAX_PROGRAM_CHARS = 200_000  # characters of a motion program sent from the browser
MAX_SCOPE_CHANNELS = 12
MAX_OVERRIDE_PERCENT = 150.0  # %: the feed override's top
MAX_TERMINAL_CHARS = 2000    # characters of one terminal line
BUFFER_COUNT = 10            # program buffers shown by the editor (0..9)
TEACH_NAME = r"^[A-Za-z][A-Za-z0-9_.-]{0,39}$"


class CommandRefusedError(HexabandError):
    """A console command refused before (or by) the controller; ``reason`` says why, ``result``
    carries details for the page (a terminal's error code, a compile error's line and column)."""

    def __init__(self, reason: str, result: Any = None):
        self.reason = reason
        self.result = result
        super().__init__(reason)


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    id: int | Annotated[str, Field(max_length=64)] | None = None


class Simple(_Message):
    """enable, disable, home, halt, clear_faults, estop, jog_hold, jog_stop, record_start, record_stop."""

    cmd: Literal["enable", "disable", "home", "halt", "clear_faults", "estop", "jog_hold", "jog_stop",
                 "record_start", "record_stop", "program_stop", "buffer_list", "teach_list", "scope_disarm",
                 "scope_capture", "reference", "events"]


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError(f"{value} is not finite")
    return value


class Jog(_Message):
    """Jog one pose axis in ``direction`` ±1 (the button's sign): ``step`` (a positive increment, mm
    or deg) or ``continuous`` at ``speed`` while the operator holds the button (``jog_hold``
    messages from the same client keep it alive). ``frame``: ``base`` (the pose axes), ``pivot``
    (rotations about the pivot point) or ``work`` (translations along the work frame's axes,
    rotations about them through the pivot); the last two by steps only."""

    cmd: Literal["jog"]
    axis: Literal["x", "y", "z", "a", "b", "c"]
    mode: Literal["step", "continuous"] = "step"
    step: Annotated[float, Field(gt=0)] = 1.0
    direction: Literal[-1, 1] = 1
    speed: Annotated[float, Field(gt=0)] = 10.0
    frame: Literal["base", "pivot", "work"] = "base"

    _finite_step = field_validator("step", "speed")(_finite)

    @field_validator("direction", mode="before")
    @classmethod
    def _not_bool(cls, v: Any) -> Any:
        if isinstance(v, bool):       # true == 1 in Python, but a direction is a number
            raise ValueError(f"give -1 or 1, not {v!r}")
        return v

    @property
    def rotation(self) -> bool:
        return POSE_AXIS_NAMES.index(self.axis) >= 3

    @property
    def index(self) -> int:
        """0..5: x y z a b c."""
        return POSE_AXIS_NAMES.index(self.axis)

    def check_step(self) -> None:
        """Refuse a zero step or one above MAX_JOG_STEP_MM / MAX_JOG_STEP_DEG."""
        if self.mode != "step":
            return
        limit, unit = (MAX_JOG_STEP_DEG, "deg") if self.rotation else (MAX_JOG_STEP_MM, "mm")
        if self.step > limit:
            raise CommandRefusedError(f"jog {self.axis}: step {self.step:g} {unit} is outside 0 < step ≤ "
                                      f"{limit:g} {unit}")

    @property
    def signed_step(self) -> float:
        """The increment with the button's sign, mm or deg."""
        return self.direction * self.step


class Target(_Message):
    """``move_to`` / ``preview``: a pose [x y z mm, a b c deg] of the platform, absolute or an offset
    from home, or (``work``) of the tool frame at the pivot point in the work frame."""

    cmd: Literal["move_to", "preview"]
    pose_mm_deg: Annotated[list[float], Field(min_length=6, max_length=6)]
    frame: Literal["absolute", "home", "work"] = "home"

    @field_validator("pose_mm_deg")
    @classmethod
    def _finite_pose(cls, v: list[float]) -> list[float]:
        for x in v:
            _finite(x)
        return v


class Scope(_Message):
    """Choose the scope's channels (recording channel names or ACSPL+ variables)."""

    cmd: Literal["scope"]
    channels: Annotated[list[Annotated[str, Field(min_length=1, max_length=64)]],
                        Field(max_length=MAX_SCOPE_CHANNELS)]


class ProgramText(_Message):
    """``program_check`` (dry run) or ``program_run`` of a motion program's TOML text."""

    cmd: Literal["program_check", "program_run"]
    text: Annotated[str, Field(max_length=MAX_PROGRAM_CHARS)]
    name: Annotated[str, Field(max_length=200)] = "program.toml"


class Terminal(_Message):
    """One ACSPL+ line for the controller's terminal (``?expr`` queries, commands, assignments)."""

    cmd: Literal["terminal"]
    line: Annotated[str, Field(min_length=1, max_length=MAX_TERMINAL_CHARS, pattern=r"^[^\r\n]*$")]


class Buffer(_Message):
    """``buffer_start`` (optionally at ``label``) or ``buffer_stop`` of program buffer 0..9."""

    cmd: Literal["buffer_start", "buffer_stop"]
    buffer: Annotated[int, Field(ge=0, lt=BUFFER_COUNT)]
    label: Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]{0,31}$")] | None = None


class BufferLoad(_Message):
    """``buffer_load``: replace a buffer's ACSPL+ text and compile it."""

    cmd: Literal["buffer_load"]
    buffer: Annotated[int, Field(ge=0, lt=BUFFER_COUNT)]
    text: Annotated[str, Field(max_length=MAX_PROGRAM_CHARS)]


class Override(_Message):
    """``override``: the feed override, 0..150 % of the programmed speed (0 holds the feed)."""

    cmd: Literal["override"]
    percent: Annotated[float, Field(ge=0, le=MAX_OVERRIDE_PERCENT)]

    _finite_percent = field_validator("percent")(_finite)


class Teach(_Message):
    """``teach_store`` (the present pose command under ``name``), ``teach_goto``, ``teach_delete``."""

    cmd: Literal["teach_store", "teach_goto", "teach_delete"]
    name: Annotated[str, Field(pattern=TEACH_NAME)]


class TeachExport(_Message):
    """``teach_export``: the teach points (all, or ``names`` in that order) as a motion program's TOML."""

    cmd: Literal["teach_export"]
    names: Annotated[list[Annotated[str, Field(pattern=TEACH_NAME)]], Field(max_length=500)] | None = None
    program: Annotated[str, Field(min_length=1, max_length=200)] = "taught points"


class ScopeTrigger(_Message):
    """``scope_trigger``: arm a capture when ``channel`` crosses ``level`` on ``edge``, keeping
    ``pre_s`` before and ``post_s`` after the crossing (controller time, s)."""

    cmd: Literal["scope_trigger"]
    channel: Annotated[str, Field(min_length=1, max_length=64)]
    level: float
    edge: Literal["rising", "falling", "either"] = "rising"
    pre_s: Annotated[float, Field(ge=0, le=30)] = 0.5
    post_s: Annotated[float, Field(gt=0, le=60)] = 2.0

    _finite_level = field_validator("level")(_finite)


class Frames(_Message):
    """``set_frames``: the pivot point [x y z mm] in the platform frame and the work frame's pose
    [x y z mm, a b c deg] in the base frame."""

    cmd: Literal["set_frames"]
    pivot_mm: Annotated[list[float], Field(min_length=3, max_length=3)]
    work_mm_deg: Annotated[list[float], Field(min_length=6, max_length=6)]

    @field_validator("pivot_mm", "work_mm_deg")
    @classmethod
    def _finite_values(cls, v: list[float]) -> list[float]:
        for x in v:
            _finite(x)
        return v


Command = Annotated[Union[Simple, Jog, Target, Scope, ProgramText, Terminal, Buffer, BufferLoad, Override, Teach,
                          TeachExport, ScopeTrigger, Frames], Field(discriminator="cmd")]
_ADAPTER: TypeAdapter[Any] = TypeAdapter(Command)


def _describe(exc: ValidationError) -> str:
    parts = []
    for e in exc.errors():
        where = ".".join(str(p) for p in e["loc"][1:]) or "command"
        given = e.get("input")
        shown = "" if isinstance(given, dict) else f" (got {given!r})"
        parts.append(f"{where}: {e['msg']}{shown}")
    return "; ".join(parts)


def parse_command(message: Any) -> Any:
    """A validated command from a decoded JSON message.

    Raises
    ------
    CommandRefusedError
        Naming the field, what is wrong and the value given.
    """
    if not isinstance(message, dict) or not isinstance(message.get("cmd"), str):
        raise CommandRefusedError("a command is a JSON object with a 'cmd' key naming the command")
    try:
        return _ADAPTER.validate_python(message)
    except ValidationError as exc:
        raise CommandRefusedError(f"{message.get('cmd')!s}: {_describe(exc)}") from None
