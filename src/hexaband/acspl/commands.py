"""ACSPL+ command statements, one entry each: how the statement is checked and what it does.

A command is ``NAME[/switches] axes[, value, ...]`` — ENABLE, DISABLE, PTP, JOG, HALT, KILL,
FCLEAR, PATH, POINT, ENDS. The parser reads every command the same way (switches, then axes as
``X``, ``(0, 1)``, ``ALL`` or ``XYZABC``, then values); its entry in ``COMMANDS`` then says

``check``
    what the values must be (called at parse time with the switches, the number of axes and the
    number of values; it returns an error (code, message) or None);
``execute``
    what the controller does: a function of a :class:`Machine` (the controller the program runs
    on), the axes (ints), the values (floats) and the switches; it returns the axes whose motion
    end the buffer waits for (``/e``), or None.

Adding a command statement is one entry here (docs/acspl.md, "Adding a statement"): the parser,
the BLOCK and terminal checks and the twin's program buffers all read this table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

from . import errors as codes

__all__ = ["Command", "COMMANDS", "Machine", "no_check"]


class Machine(Protocol):
    """What the command statements ask of the controller they run on (user units: mm, deg, s)."""

    cycle_time: float

    def enable(self, axes: Sequence[int] | None = None) -> None: ...
    def disable(self, axes: Sequence[int] | None = None, force: bool = False) -> None: ...
    def move_axes(self, axes: Sequence[int], positions: Sequence[float], relative: bool = False,
                  velocity: float | None = None) -> float: ...
    def jog(self, axes: Sequence[int], velocity: float | None = None) -> float: ...
    def variable(self, name: str, axis: int) -> float: ...
    def path_begin(self, axes: Sequence[int], interval: float) -> None: ...
    def path_point(self, axes: Sequence[int], values: Sequence[float]) -> None: ...
    def path_end(self, axes: Sequence[int]) -> float: ...
    def halt(self) -> None: ...
    def kill(self) -> None: ...
    def clear_faults(self) -> None: ...


Check = Callable[[str, int, int], "tuple[int, str] | None"]
Execute = Callable[[Machine, list[int], list[float], str], "list[int] | None"]


@dataclass(frozen=True)
class Command:
    """One command statement.

    Attributes
    ----------
    check : callable(switches, n_axes, n_values) -> (code, message) or None
    execute : callable(machine, axes, values, switches) -> wait axes or None
    all_axes_when_bare : bool
        The command alone on its line means every axis (FCLEAR).
    """

    check: Check
    execute: Execute
    all_axes_when_bare: bool = False


def _no_values(name: str) -> Check:
    def check(switches: str, n_axes: int, n_values: int) -> tuple[int, str] | None:
        return (codes.BAD_ARGUMENT, f"{name} takes the axes only") if n_values else None
    return check


def _ptp_check(switches: str, n_axes: int, n_values: int) -> tuple[int, str] | None:
    wanted = n_axes + (1 if "V" in switches else 0)
    if n_values == wanted:
        return None
    what = f"{n_axes} position(s)" + (" and a velocity" if "V" in switches else "")
    return (codes.ARGUMENT_MISSING if n_values < wanted else codes.BAD_ARGUMENT,
            f"PTP{'/' + switches.lower() if switches else ''} needs {what}, got {n_values} value(s)")


def _ptp(m: Machine, axes: list[int], values: list[float], switches: str) -> list[int] | None:
    velocity = values.pop() if "V" in switches else None
    m.move_axes(axes, values, relative="R" in switches, velocity=velocity)
    return axes if "E" in switches else None


def _jog_check(switches: str, n_axes: int, n_values: int) -> tuple[int, str] | None:
    return (codes.BAD_ARGUMENT, "JOG takes one velocity (with /v) or a direction") if n_values > 1 else None


def _jog(m: Machine, axes: list[int], values: list[float], switches: str) -> None:
    velocity = values[0] if values else None
    if "D" in switches:      # JOG X, -  : the axis's VEL in that direction (the parser's "D")
        velocity = values[0] * m.variable("VEL", axes[0])
    m.jog(axes, velocity)


def _point_check(switches: str, n_axes: int, n_values: int) -> tuple[int, str] | None:
    if n_values == n_axes:
        return None
    return (codes.ARGUMENT_MISSING if n_values < n_axes else codes.BAD_ARGUMENT,
            f"POINT needs {n_axes} position(s), got {n_values}")


def _path_check(switches: str, n_axes: int, n_values: int) -> tuple[int, str] | None:
    return (codes.BAD_ARGUMENT, "PATH takes one point interval in ms (PATH/t axes, ms)") if n_values > 1 else None


def no_check(switches: str, n_axes: int, n_values: int) -> None:
    """The check of a command that takes any values (or none)."""
    return None


def _on_axes(action: str) -> Execute:
    """A command that hands its axes to one machine method and waits for nothing."""
    def execute(m: Machine, axes: list[int], values: list[float], switches: str) -> None:
        getattr(m, action)(axes)
    return execute


def _on_machine(action: str) -> Execute:
    """A command of the whole machine (its axes only name what it applies to)."""
    def execute(m: Machine, axes: list[int], values: list[float], switches: str) -> None:
        getattr(m, action)()
    return execute


def _disable_now(m: Machine, axes: list[int], values: list[float], switches: str) -> None:
    # The controller's DISABLE acts at once, in motion or not (the API's disable() stops first).
    m.disable(axes, force=True)


def _path(m: Machine, axes: list[int], values: list[float], switches: str) -> None:
    # PATH/t axes, interval_ms: points follow at that interval (default: one per cycle).
    m.path_begin(axes, values[0] * 1e-3 if values else m.cycle_time)


def _point(m: Machine, axes: list[int], values: list[float], switches: str) -> None:
    m.path_point(axes, values)


COMMANDS: dict[str, Command] = {
    "ENABLE": Command(no_check, _on_axes("enable")),
    "DISABLE": Command(no_check, _disable_now),
    "PTP": Command(_ptp_check, _ptp),
    "JOG": Command(_jog_check, _jog),
    "PATH": Command(_path_check, _path),
    "POINT": Command(_point_check, _point),
    "ENDS": Command(_no_values("ENDS"), _on_axes("path_end")),
    "HALT": Command(no_check, _on_machine("halt")),
    "KILL": Command(no_check, _on_machine("kill")),
    # The twin's faults latch robot-wide (the robot stops as one), so FCLEAR of any axis clears
    # them all; the motors stay disabled until ENABLE.
    "FCLEAR": Command(no_check, _on_machine("clear_faults"), all_axes_when_bare=True),
}
