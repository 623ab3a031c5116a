"""One PNG of chosen channels of a recording: one plot axis per unit, command against feedback.

Values are shown in the command line's units whatever the recording holds: mm and degrees for
positions and angles (the twin records axis variables in mm/deg and its sensors in SI), mm/s and
deg/s for rates, N and m/s² as they are. Command channels (APOS, RPOS) are drawn as wide pale solid
lines, feedback (FPOS, FVEL, the true pose and velocity sensors) as thin dashed ones in the same
colour, so that a command and the feedback that follows it read as a pair; following errors (PE)
and the motor side (RPOS, FPOS, FVEL: the motor lengths CONNECT sets) get axes of their own.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..control.channels import AXIS_CHANNELS, parse_channel
from ..control.codes import POSE_AXES
from ..errors import InputError
from .plots import legend_outside, new_figure, save_figure

__all__ = ["DISPLAY_UNITS", "select_channels", "display_series", "plot_channels"]

# recorded unit → (unit shown, factor)
DISPLAY_UNITS = {"m": ("mm", 1e3), "rad": ("deg", float(np.degrees(1.0))), "m/s": ("mm/s", 1e3),
                 "rad/s": ("deg/s", float(np.degrees(1.0))), "m/s^2": ("m/s²", 1.0)}
# Motor-side channels (motor lengths, their rates) and following errors get axes of their own: beside
# the pose in the same unit they would squash it (lengths near a metre, errors of micrometres).
SEPARATE = {"RPOS": "motor {}", "FPOS": "motor {}", "FVEL": "motor {}", "PE": "following error {}"}
COMMAND_FAMILIES = ("APOS", "RPOS")
NOT_PLOTTED = ("time", "MST", "FAULT")


def _family(name: str) -> str:
    try:
        return parse_channel(name)[0]
    except InputError:
        return name


def _pair_key(name: str) -> str:
    """What a command and its feedback share: the axis (the true pose's x..c are the pose axes X..C)."""
    try:
        family, index = parse_channel(name)
    except InputError:
        return name
    if family in ("pose", "velocity"):
        return f"axis {POSE_AXES[index]}"
    return f"axis {index}" if family in AXIS_CHANNELS else name


def select_channels(recorded: Sequence[str], wanted: Sequence[str] | None) -> list[str]:
    """The channels to plot: each wanted name exactly, or a family (``pose``, ``APOS``, ``band_force``)
    matching every channel of it; default every channel but time and status bits.

    Raises
    ------
    InputError
        Naming a wanted channel that matches nothing, with what the recording has.
    """
    if not wanted:
        chosen = [c for c in recorded if _family(c) not in NOT_PLOTTED]
    else:
        chosen = []
        for name in wanted:
            hits = [c for c in recorded if c == name or c.startswith(name + "(") or c.endswith("_" + name)
                    or _family(c) == name]
            if not hits:
                raise InputError(f"channel {name!r}: not in the recording; it has {', '.join(recorded)}")
            chosen += [c for c in hits if c not in chosen]
    if not chosen:
        raise InputError(f"nothing to plot: the recording has only {', '.join(recorded)}")
    return chosen


def display_series(values: NDArray[np.float64], unit: str) -> tuple[NDArray[np.float64], str]:
    """Samples in the unit shown (mm, deg, mm/s, deg/s; others unchanged) and that unit."""
    shown, factor = DISPLAY_UNITS.get(unit, (unit, 1.0))
    return np.asarray(values, dtype=np.float64) * factor, shown


def plot_channels(data: Mapping[str, NDArray[np.float64]], units: Mapping[str, str], channels: Sequence[str],
                  path: str | Path, title: str = "") -> Path:
    """Plot ``channels`` against ``data["time"]`` (s), one axis per shown unit; returns the PNG path.

    Parameters
    ----------
    data : channel → samples, as ``control.recording.read_recording`` gives them (a ``time`` channel, s).
    units : channel → unit as recorded ("mm", "deg", "m", "rad", "N", "m/s^2", ...).
    channels : the channels to draw (``select_channels``).
    """
    if "time" not in data:
        raise InputError(f"recording: no time channel to plot against; it has {', '.join(data)}")
    time = np.asarray(data["time"], dtype=np.float64)
    groups: dict[str, list[tuple[str, NDArray[np.float64]]]] = {}
    for name in channels:
        values, unit = display_series(np.asarray(data[name])[: len(time)], units.get(name, ""))
        kind = SEPARATE.get(_family(name), "{}")
        label = kind.format(f"({unit})" if unit else "(no unit)").strip()
        groups.setdefault(label, []).append((name, values))
    fig = new_figure(10.0, 2.2 + 2.0 * len(groups))
    axes = np.atleast_1d(fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0])
    colours: dict[str, str] = {}
    for ax, (label, series) in zip(axes, groups.items()):
        for name, values in series:
            colour = colours.setdefault(_pair_key(name), f"C{len(colours) % 10}")
            if _family(name) in COMMAND_FAMILIES:
                ax.plot(time, values, lw=3.0, alpha=0.45, color=colour, label=f"{name} (command)")
            else:
                ax.plot(time, values, lw=1.0, ls=(0, (4, 2)), color=colour, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        legend_outside(ax)
    axes[-1].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
