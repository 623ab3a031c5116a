"""The terminal vocabulary of the twin: one ACSPL+ line in, the controller's reply text out.

Plain ACSPL+ (queries ``?expr``, immediate commands) goes to the twin's interpreter; the forms an
outside SPiiPlus client sends (EPICS motorAcsMotion: ``?VR``, ``JOG/v``, ``HOME``, ``SET RPOS``,
``#VGV``, ``GETVAR``/``SETVAR``, the ``/w`` switch with ``GO``, timed ``POINT``\\ s streamed into
a PATH's 50 places, ``FILL``, ``GSFREE``) are understood here, each as docs/protocol.md describes it;
``DC/sw`` and ``STOPDC/s`` are the interpreter's (its ``GO`` here starts a held ``DC/sw``).
The twin's own terminal (``SimController.terminal``) and ``hexaband sim-server`` both use this one
vocabulary. The controller is duck-typed (the twin's API), so this module imports nothing of it.
"""

from __future__ import annotations

import math
import re
import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ControllerRefused
from . import codes

__all__ = ["Reply", "answer", "HOME_METHODS", "POINT_BUFFER"]

HOME_METHODS = {37: "current position"}     # the methods a band axis without switches or index can use
POINT_BUFFER = 50                           # points a PATH holds before GSFREE reports free slots (public: 50)
PEG_WORDS = ("PEG", "PEG_I", "PEG_R", "ASSIGNPEG", "ASSIGNPOUTS", "STARTPEG", "STOPPEG")
TAG_PREFIX = "TAG_"                         # GETVAR/SETVAR(tag) live in the global REAL TAG_<tag>

_AXES = r"(?:\(\s*[\d\s,]+\)|\d+)"
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_JOG = re.compile(rf"^JOG\s*/\s*V\s+({_AXES})\s*,\s*({_NUM})\s*(?:,\s*([+-]))?$", re.IGNORECASE)
_HOME = re.compile(r"^HOME\s+(\d+)\s*(?:,\s*(.*))?$", re.IGNORECASE)
_SET = re.compile(r"^SET\s+(RPOS|FPOS|APOS)\s*\(\s*(\d+)\s*\)\s*=\s*(.+)$", re.IGNORECASE)
_VGV = re.compile(r"^#\s*VGV\s+([A-Za-z_]\w*)$", re.IGNORECASE)
_GETVAR = re.compile(r"^\?\s*GETVAR\s*\(\s*(\d+)\s*\)$", re.IGNORECASE)
_SETVAR = re.compile(rf"^SETVAR\s*\(\s*({_NUM})\s*,\s*(\d+)\s*\)$", re.IGNORECASE)
_PTP = re.compile(rf"^PTP\s*/\s*([A-Za-z]+)\s+({_AXES})\s*,\s*(.+)$", re.IGNORECASE)
_PATH = re.compile(rf"^PATH\s*/\s*([A-Za-z]+)\s+({_AXES})\s*(?:,\s*({_NUM}))?$", re.IGNORECASE)
_POINT = re.compile(rf"^POINT\s+({_AXES})\s*,\s*(.+)$", re.IGNORECASE)
_ENDS = re.compile(rf"^ENDS\s+({_AXES})$", re.IGNORECASE)
_GO = re.compile(rf"^GO\s+({_AXES})$", re.IGNORECASE)
_GSFREE = re.compile(r"^\?\s*GSFREE\s*\(\s*(\d+)\s*\)$", re.IGNORECASE)
_FILL = re.compile(rf"^FILL\s*\(\s*({_NUM})\s*,\s*([A-Za-z_]\w*)\s*\)$", re.IGNORECASE)
_DECIMAL = re.compile(r"^\?\s*D\s*/\s*(.+)$", re.IGNORECASE)


@dataclass
class Reply:
    """The reply text of one line, and the axes whose motion end the sender waits for (``/e``)."""

    text: str
    wait_axes: list[int] = field(default_factory=list)


@dataclass
class _Path:
    """A timed PATH as the controller runs it: a queue of POINT_BUFFER places; motion starts at GO
    (/w) or at the first POINT, takes the queued points as they arrive, and ENDS closes it."""

    axes: list[int]
    interval_ms: float | None          # PATH/t with an interval; None: each POINT carries its time
    queued: list[tuple[list[float], float]] = field(default_factory=list)   # (point, ms) not yet handed on
    ends_at: list[float] = field(default_factory=list)   # controller time (s) each handed-on point is reached
    knot: list[float] | None = None    # the last point handed on (user units)
    ended: bool = False
    go: bool = False                   # the motion may run: GO came (/w) or no /w

    def occupied(self, now: float) -> int:
        """Places taken: points queued and points handed on that the motion has not reached."""
        return len(self.queued) + sum(1 for t in self.ends_at if t > now + 1e-9)


@dataclass
class _Held:
    """Motion held by the /w switch until GO."""

    ptp: dict[tuple[int, ...], tuple[list[float], bool]] = field(default_factory=dict)
    path: _Path | None = None


_HELD: "weakref.WeakKeyDictionary[Any, _Held]" = weakref.WeakKeyDictionary()


def _held(ctl: Any) -> _Held:
    state = _HELD.get(ctl)
    if state is None:
        state = _HELD[ctl] = _Held()
    return state


def _axes(text: str) -> list[int]:
    values = [int(v) for v in text.strip("() ").split(",") if v.strip()]
    bad = [a for a in values if not 0 <= a <= 7]
    if not values or bad or len(set(values)) != len(values):
        raise ControllerRefused(codes.BAD_ARGUMENT, f"axes {text!r}: give distinct axes 0..7")
    return values


def _numbers(ctl: Any, text: str) -> list[float]:
    """Comma-separated ACSPL+ expressions, each evaluated by the twin's interpreter."""
    return [float(ctl.programs.read(part.strip())) for part in _split(text)]


def _split(text: str) -> list[str]:
    parts, depth, start = [], 0, 0
    for k, ch in enumerate(text):
        depth += ch == "("
        depth -= ch == ")"
        if ch == "," and depth == 0:
            parts.append(text[start:k])
            start = k + 1
    parts.append(text[start:])
    return [p for p in parts if p.strip()]


def answer(ctl: Any, line: str) -> Reply:
    """The reply to one terminal line on the twin ``ctl``; a refusal raises (the caller sends ``?NNNN``)."""
    text = line.strip()
    if not text.isascii() and any(ch.isdigit() for ch in text.split("!", 1)[0] if not ch.isascii()):
        # The handlers' patterns and int()/float() would read "٣" or "１２" as numbers; the controller does not.
        raise ControllerRefused(codes.SYNTAX, f"{text[:40]!r}: numbers are written with the ASCII digits 0-9")
    word_match = _WORD.match(text)
    word = word_match.group(1).upper() if word_match else ""
    if word == "VR" and text[:1] == "?" and text[1:].strip().upper() == "VR":
        return Reply(codes.FIRMWARE_VERSION)
    entry = _HANDLERS.get(word)
    if entry is not None:
        m = entry[0].match(text)
        if m:
            reply = entry[1](ctl, m)
            if reply is not None:
                return reply
    if word in PEG_WORDS:
        raise ControllerRefused(codes.NOT_SUPPORTED, f"{word}: position event generation (PEG) is not modelled "
                                "by the twin; the band robot has no PEG outputs")
    if text.startswith("?"):
        return Reply(ctl.programs.query(text[1:]))
    result = ctl.programs.immediate(text)
    return Reply("", list(result.wait_axes))


def _decimal(ctl: Any, m: re.Match) -> Reply:
    """``?D/expr``: the value as a decimal integer."""
    return Reply(str(int(float(ctl.programs.read(m.group(1))))))


def _jog(ctl: Any, m: re.Match) -> Reply:
    """``JOG/v axes, speed[, +|-]``: jog at |speed| in the given direction, or at the signed speed."""
    speed = float(m.group(2))
    if not math.isfinite(speed) or speed == 0:
        raise ControllerRefused(codes.BAD_ARGUMENT, f"JOG/v speed {m.group(2)}: give a finite, non-zero speed")
    # With a direction the speed's magnitude counts; without one (JOG/v ax, -20) its sign.
    velocity = speed if m.group(3) is None else (-abs(speed) if m.group(3) == "-" else abs(speed))
    ctl.jog(_axes(m.group(1)), velocity)
    return Reply("")


def _home(ctl: Any, m: re.Match) -> Reply:
    """``HOME axis, method, vel, [dist], offset[, curr]``: method 37 (current position) runs the twin's
    home (the platform to the robot's home pose; encoders are referenced from the start); methods that
    need limit switches, an index or a hard stop are refused (?3102)."""
    axis = _axes(m.group(1))[0]
    args = [a.strip() for a in (m.group(2) or "").split(",")]
    method = int(float(args[0])) if args and args[0] else 37
    if method not in HOME_METHODS:
        raise ControllerRefused(codes.HOME_METHOD_REFUSED, f"HOME {axis}, method {method}: a band axis has no limit "
                                f"switches, index or hard stop; allowed: "
                                + ", ".join(f"{k} ({v})" for k, v in HOME_METHODS.items()))
    ctl.start_home()
    return Reply("")


def _set(ctl: Any, m: re.Match) -> Reply:
    """``SET RPOS|FPOS|APOS(axis) = expr``: APOS as the twin's SET; RPOS and FPOS of an axis whose
    encoder is referenced to the band model accept only their present value (within one count)."""
    name, axis, value = m.group(1).upper(), int(m.group(2)), float(ctl.programs.read(m.group(3)))
    if name == "APOS":
        ctl.set_position("APOS", axis, value)
        return Reply("")
    present = float(ctl.variable(name, axis))
    tolerance = float(ctl.variable("EFAC", axis))
    if abs(value - present) > tolerance:
        raise ControllerRefused(codes.COMMAND_REFUSED, f"SET {name}({axis}) = {value:g}: the twin's encoders are "
                                f"referenced to the band model; only the present value {present:g} (±{tolerance:g}) "
                                "is accepted")
    return Reply("")


def _vgv(ctl: Any, m: re.Match) -> Reply:
    """``#VGV name``: delete a global variable (no error when it does not exist)."""
    ctl.programs.globals.pop(m.group(1), None)
    ctl.programs.global_symbols.pop(m.group(1), None)
    return Reply("")


def _tag(ctl: Any, tag: str) -> str:
    name = f"{TAG_PREFIX}{int(tag)}"
    if name not in ctl.programs.global_symbols:
        ctl.programs.immediate(f"GLOBAL REAL {name}")
    return name


def _getvar(ctl: Any, m: re.Match) -> Reply:
    """``?GETVAR(tag)``: the tagged global (0 until SETVAR writes it)."""
    return Reply(ctl.programs.query(_tag(ctl, m.group(1))))


def _setvar(ctl: Any, m: re.Match) -> Reply:
    """``SETVAR(value, tag)``."""
    ctl.programs.write(_tag(ctl, m.group(2)), float(m.group(1)))
    return Reply("")


def _ptp(ctl: Any, m: re.Match) -> Reply:
    """``PTP/switches``: r relative, v velocity, e wait, m (hexaband: a plain synchronised PTP), t (no
    time argument here: accepted), w hold until ``GO axes``."""
    switches = set(m.group(1).upper())
    unknown = switches - set("RVEMTW")
    if unknown:
        raise ControllerRefused(codes.BAD_ARGUMENT, f"PTP/{m.group(1)}: switch {''.join(sorted(unknown))} not known; "
                                "allowed: r, v, e, m, t, w")
    axes, values = _axes(m.group(2)), _numbers(ctl, m.group(3))
    velocity = values.pop() if "V" in switches and len(values) == len(axes) + 1 else None
    if len(values) != len(axes):
        raise ControllerRefused(codes.ARGUMENT_MISSING, f"PTP needs {len(axes)} position(s), got {len(values)}")
    if "W" in switches:
        _held(ctl).ptp[tuple(axes)] = (values, "R" in switches)
        return Reply("")
    ctl.move_axes(axes, values, relative="R" in switches, velocity=velocity)
    return Reply("", axes if "E" in switches else [])


def _path(ctl: Any, m: re.Match) -> Reply | None:
    """``PATH/tw[r] axes[, interval_ms]`` or ``PATH/t axes`` (no interval): a path whose POINTs carry
    their own time in ms (or the interval); with w it starts at ``GO``, otherwise at its first POINT.
    ``PATH/t axes, interval`` is the interpreter's own (points one interval apart)."""
    switches = set(m.group(1).upper())
    interval = float(m.group(3)) if m.group(3) else None
    if "W" not in switches and interval is not None:
        return None
    if "R" in switches:
        raise ControllerRefused(codes.NOT_SUPPORTED, "PATH/r (relative points) is not modelled by the twin")
    if "T" not in switches:
        raise ControllerRefused(codes.BAD_ARGUMENT, f"PATH/{m.group(1)}: the twin takes timed paths (PATH/t, PATH/tw)")
    _held(ctl).path = _Path(_axes(m.group(2)), interval, go="W" not in switches)
    return Reply("")


def _open_path(ctl: Any, axes_text: str) -> _Path | None:
    path = _held(ctl).path
    return path if path is not None and not path.ended and path.axes == _axes(axes_text) else None


def _point(ctl: Any, m: re.Match) -> Reply | None:
    """``POINT axes, positions[, time_ms]`` of a timed path (other POINTs go to the interpreter)."""
    path = _open_path(ctl, m.group(1))
    if path is None:
        return None
    axes = path.axes
    values = _numbers(ctl, m.group(2))
    if path.interval_ms is None and len(values) == len(axes) + 1:
        dt = values.pop()
    elif len(values) == len(axes) and path.interval_ms is not None:
        dt = path.interval_ms
    else:
        raise ControllerRefused(codes.ARGUMENT_MISSING, f"POINT needs {len(axes)} position(s)"
                                + (" and a time in ms" if path.interval_ms is None else ""))
    if not dt > 0:
        raise ControllerRefused(codes.BAD_ARGUMENT, f"POINT time {dt} ms: give a time > 0")
    if path.occupied(ctl.time) >= POINT_BUFFER:
        raise ControllerRefused(codes.BAD_ARGUMENT, f"POINT refused: the path's {POINT_BUFFER} places are "
                                "full (?GSFREE gives the free places)")
    path.queued.append((values, dt))
    if path.go:
        _feed(ctl, path)
    return Reply("")


def _ends(ctl: Any, m: re.Match) -> Reply | None:
    """``ENDS axes`` of a timed path: no more points; the motion ends at the last one."""
    path = _open_path(ctl, m.group(1))
    if path is None:
        return None
    if not path.queued and not path.ends_at:
        _held(ctl).path = None
        raise ControllerRefused(codes.ARGUMENT_MISSING, "ENDS: the path has no POINT")
    path.ended = True
    return Reply("")


def _go(ctl: Any, m: re.Match) -> Reply:
    """``GO axes``: start what /w held for these axes: a PTP, a path (its queued points run and the
    points that follow join them), the DC/sw collections."""
    axes = _axes(m.group(1))
    held = _held(ctl)
    for key in [k for k in held.ptp if set(k) <= set(axes)]:
        values, relative = held.ptp.pop(key)
        ctl.move_axes(list(key), values, relative=relative)
    path = held.path
    if path is not None and set(path.axes) <= set(axes) and not path.go:
        path.go = True
        _feed(ctl, path)
    ctl.programs.release_dcs(axes)        # DC/sw of these axes starts at their GO
    return Reply("")


def _feed(ctl: Any, path: _Path) -> None:
    """Hand the queued points to the motion: linear between points at the controller cycle, appended
    to the running path, or a new one from the present command when the axes stand (the first
    points, or a stream that ran dry). A refusal drops the path and leaves the axes where they are."""
    if not path.queued:
        return
    points = np.array([p for p, _ in path.queued], dtype=float)
    times = np.cumsum([dt for _, dt in path.queued]) / 1000.0
    running = bool(path.ends_at) and all(ctl.axis_moving(a) for a in path.axes)
    start = path.knot if running else [float(ctl.variable("APOS", a)) for a in path.axes]
    cycle = ctl.cycle_time
    knots = np.vstack([start, points])
    knots_t = np.concatenate([[0.0], times])
    t = np.arange(1, max(int(round(knots_t[-1] / cycle)), 1) + 1) * cycle
    samples = np.column_stack([np.interp(t, knots_t, knots[:, k]) for k in range(len(path.axes))])
    try:
        if running:
            base = max(path.ends_at[-1], ctl.time)
            ctl.extend_axes_along(path.axes, samples)
        else:
            base = ctl.time
            ctl.move_axes_along(path.axes, samples if len(samples) > 1 else np.vstack([samples, samples]))
    except Exception:
        _held(ctl).path = None
        raise
    path.ends_at = [e for e in path.ends_at if e > ctl.time + 1e-9] + list(base + times)
    path.knot = list(points[-1])
    path.queued = []


def _gsfree(ctl: Any, m: re.Match) -> Reply:
    """``?GSFREE(axis)``: free places of the path's POINT_BUFFER: points queued or not yet reached
    by the motion occupy one each."""
    path = _held(ctl).path
    if path is None or int(m.group(1)) not in path.axes:
        return Reply(str(POINT_BUFFER))
    return Reply(str(max(POINT_BUFFER - path.occupied(ctl.time), 0)))


def _fill(ctl: Any, m: re.Match) -> Reply:
    """``FILL(value, array)``: every element of a global array."""
    name = m.group(2)
    if name not in ctl.programs.globals:
        raise ControllerRefused(codes.UNDEFINED_VARIABLE, f"FILL: {name} is not a global variable")
    target = ctl.programs.globals[name]
    if isinstance(target, np.ndarray):
        target[...] = float(m.group(1))
    else:
        ctl.programs.write(name, float(m.group(1)))
    return Reply("")


# The leading word of a line (after ? or #) picks the one form that may match it.
_WORD = re.compile(r"^[?#]?\s*([A-Za-z_]\w*)")
_HANDLERS = {"D": (_DECIMAL, _decimal), "JOG": (_JOG, _jog), "HOME": (_HOME, _home), "SET": (_SET, _set),
             "VGV": (_VGV, _vgv), "GETVAR": (_GETVAR, _getvar), "SETVAR": (_SETVAR, _setvar), "PTP": (_PTP, _ptp),
             "PATH": (_PATH, _path), "POINT": (_POINT, _point), "ENDS": (_ENDS, _ends), "GO": (_GO, _go),
             "GSFREE": (_GSFREE, _gsfree), "FILL": (_FILL, _fill)}
