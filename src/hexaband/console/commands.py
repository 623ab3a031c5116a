"""The console's commands as they arrive from the browser, validated before anything is sent.

Every message is ``{"id": ..., "cmd": NAME, ...arguments}``; arguments are in the operator's units
(mm, deg, mm/s, deg/s) and checked here for type, finiteness and range, then by the console against
the controller (profile velocities, reachability) exactly as the Controller API checks them. A
refused command raises :class:`CommandRefusedError` with the reason, and nothing is sent.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, field_validator

from ..errors import HexabandError

__all__ = ["CommandRefusedError", "parse_command", "Command", "MAX_JOG_STEP_MM", "MAX_JOG_STEP_DEG",
           "POSE_AXIS_NAMES", "MAX_PROGRAM_CHARS", "MAX_SCOPE_CHANNELS"]

POSE_AXIS_NAMES = ("x", "y", "z", "a", "b", "c")
MAX_JOG_STEP_MM = 50.0       # mm: largest jog increment of x, y, z (a console setting)
MAX_JOG_STEP_DEG = 10.0      # deg: largest jog increment of a, b, c
MAX_PROGRAM_CHARS = 200_000  # characters of a motion program sent from the browser
MAX_SCOPE_CHANNELS = 12


class CommandRefusedError(HexabandError):
    """A console command refused before (or by) the controller; ``reason`` says why."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(reason)


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    id: int | str | None = None


class Simple(_Message):
    """enable, disable, home, halt, clear_faults, estop, jog_hold, jog_stop, record_start, record_stop."""

    cmd: Literal["enable", "disable", "home", "halt", "clear_faults", "estop", "jog_hold", "jog_stop",
                 "record_start", "record_stop", "program_stop"]


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError(f"{value} is not finite")
    return value


class Jog(_Message):
    """Jog one pose axis: ``step`` (signed increment, mm or deg) or ``continuous`` (``direction``
    ±1 at ``speed``) while the operator holds the button (``jog_hold`` messages keep it alive)."""

    cmd: Literal["jog"]
    axis: Literal["x", "y", "z", "a", "b", "c"]
    mode: Literal["step", "continuous"] = "step"
    step: float = 1.0
    direction: Literal[-1, 1] = 1
    speed: Annotated[float, Field(gt=0)] = 10.0

    _finite_step = field_validator("step", "speed")(_finite)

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
        if self.step == 0 or abs(self.step) > limit:
            raise CommandRefusedError(f"jog {self.axis}: step {self.step:g} {unit} is outside 0 < |step| ≤ "
                                      f"{limit:g} {unit}")


class Target(_Message):
    """``move_to`` / ``preview``: a pose [x y z mm, a b c deg], absolute or an offset from home."""

    cmd: Literal["move_to", "preview"]
    pose_mm_deg: Annotated[list[float], Field(min_length=6, max_length=6)]
    frame: Literal["absolute", "home"] = "home"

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


Command = Annotated[Union[Simple, Jog, Target, Scope, ProgramText], Field(discriminator="cmd")]
_ADAPTER: TypeAdapter[Any] = TypeAdapter(Command)


def _describe(exc: ValidationError) -> str:
    parts = []
    for e in exc.errors():
        where = ".".join(str(p) for p in e["loc"][1:]) or "command"
        given = e.get("input")
        shown = "" if isinstance(given, dict) else f" (got {given!r})"
        parts.append(f"{where}: {e['msg']}{shown}")
    return "; ".join(parts)


def parse_command(message: Any) -> Simple | Jog | Target | Scope | ProgramText:
    """A validated command from a decoded JSON message.

    Raises
    ------
    CommandRefusedError
        Naming the field, what is wrong and the value given.
    """
    if not isinstance(message, dict) or "cmd" not in message:
        raise CommandRefusedError("a command is a JSON object with a 'cmd' key")
    try:
        return _ADAPTER.validate_python(message)
    except ValidationError as exc:
        raise CommandRefusedError(f"{message.get('cmd')!s}: {_describe(exc)}") from None
