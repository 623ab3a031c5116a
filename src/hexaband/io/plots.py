"""PNG plots of a twin recording (matplotlib, Agg canvas: no display, no pyplot state).

Every function takes the recording's data dict (channel → samples, in the units the twin records:
mm and deg for axis variables, SI for sensors) and a file path, and returns the path written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from .recording import COMMAND_CHANNELS, TRUE_POSE_CHANNELS, pose_errors

__all__ = ["plot_pose", "plot_pose_error", "plot_motor_positions", "plot_band_forces", "plot_following_errors",
           "plot_recording", "new_figure", "save_figure", "legend_outside"]

Data = Mapping[str, NDArray[np.float64]]
DEFAULT_AXES = (0, 1, 2, 4, 5, 6)
DPI = 110


def new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def legend_outside(ax, **kwargs) -> None:
    """The axes' legend to the right of its plot area, never over the data (constrained layout makes room)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize="small", **kwargs)


def save_figure(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def _band_lines(ax, time: NDArray[np.float64], series: list[NDArray[np.float64]], motor_axes: Sequence[int]) -> None:
    for k, (values, axis) in enumerate(zip(series, motor_axes)):
        ax.plot(time, values, lw=0.9, label=f"band {k + 1} (axis {axis})")
    ax.grid(alpha=0.3)
    ax.set_xlabel("time (s)")
    legend_outside(ax)


def plot_pose(data: Data, path: str | Path) -> Path:
    """Commanded (APOS) and true platform pose: x y z in mm, a b c in deg, one subplot each."""
    time = np.asarray(data["time"])
    fig = new_figure(11, 7.5)
    axes = fig.subplots(3, 2, sharex=True)
    for k, (cmd, true) in enumerate(zip(COMMAND_CHANNELS, TRUE_POSE_CHANNELS)):
        ax = axes[k % 3, k // 3]
        scale = 1e3 if k < 3 else 180.0 / np.pi
        unit = "mm" if k < 3 else "deg"
        # Command: a wide pale solid band; true pose: a thin dark dashed line on top, so both stay
        # visible where they coincide and tell apart in grey-scale print.
        ax.plot(time, data[cmd], lw=3.0, color="0.75", ls="-", label="command (APOS)")
        ax.plot(time, np.asarray(data[true]) * scale, lw=0.9, ls=(0, (4, 2)), color="C0", label="true pose (sensors)")
        ax.set_ylabel(f"{'xyzabc'[k]} ({unit})")
        ax.set_title(f"{'position' if k < 3 else 'angle'} {'xyzabc'[k]}", fontsize="small")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize="small")
    fig.suptitle("Platform pose: command vs true (twin displacement sensors)")
    return save_figure(fig, path)


def plot_pose_error(data: Data, path: str | Path) -> Path:
    """True minus commanded pose: position components in µm, angles in millidegrees."""
    time = np.asarray(data["time"])
    position, angle = pose_errors(data)
    fig = new_figure(11, 5.5)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k in range(3):
        top.plot(time, position[:, k] * 1e3, lw=0.9, label="xyz"[k])
        bottom.plot(time, angle[:, k] * 1e3, lw=0.9, label="abc"[k])
    top.set_ylabel("position error (µm)")
    bottom.set_ylabel("angle error (mdeg)")
    bottom.set_xlabel("time (s)")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        legend_outside(ax)
    fig.suptitle("Pose tracking error: true − command")
    return save_figure(fig, path)


def plot_motor_positions(data: Data, path: str | Path, motor_axes: Sequence[int] = DEFAULT_AXES) -> Path:
    """Motor positions (FPOS of the six motor axes: band motor lengths from the encoders), mm."""
    return _motor_plot(data, path, motor_axes, "FPOS", 1.0, "motor position FPOS (mm)",
                       "Motor positions (band motor lengths from the encoders)")


def plot_band_forces(data: Data, path: str | Path, force_limits: ArrayLike | None = None) -> Path:
    """Band tensions in N, with the allowed range [f_min, f_max] as dashed lines.

    Parameters
    ----------
    force_limits : array-like (6, 2), optional
        N, per band [f_min, f_max] (``robot.force_limits``); limits shared by all bands are drawn once.
    """
    time = np.asarray(data["time"])
    fig = new_figure(11, 4.5)
    ax = fig.subplots()
    for k in range(6):
        ax.plot(time, data[f"band_force({k + 1})"], lw=0.9, label=f"band {k + 1}")
    if force_limits is not None:
        limits = np.asarray(force_limits, dtype=np.float64).reshape(-1, 2)
        for j, name in enumerate(("f_min", "f_max")):
            for k, value in enumerate(np.unique(limits[:, j])):
                ax.axhline(value, color="k" if j else "r", ls="--", lw=1.0,
                           label=f"{name} = {value:g} N" if k == 0 else None)
        # The upper limit is usually far above the working tensions: keep the curves readable.
        forces = np.concatenate([np.asarray(data[f"band_force({k + 1})"]) for k in range(6)])
        low = min(forces.min(), limits[:, 0].min())
        high = forces.max()
        margin = 0.1 * (high - low) + 1e-9
        if limits[:, 1].min() > high + 4 * margin:
            ax.set_ylim(low - margin, high + margin)
            ax.set_title(f"f_max = {limits[:, 1].min():g} N is above the plotted range", fontsize="small")
    ax.set_ylabel("band tension (N)")
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    legend_outside(ax)
    fig.suptitle("Band forces")
    return save_figure(fig, path)


def plot_following_errors(data: Data, path: str | Path, motor_axes: Sequence[int] = DEFAULT_AXES) -> Path:
    """Following errors (PE = RPOS − FPOS of the six motor axes), µm."""
    return _motor_plot(data, path, motor_axes, "PE", 1e3, "following error PE (µm)",
                       "Following errors of the motor axes")


def _motor_plot(data: Data, path: str | Path, motor_axes: Sequence[int], variable: str, scale: float,
                ylabel: str, title: str) -> Path:
    """One axis variable of each motor axis (recorded in mm) against time, times ``scale``."""
    time = np.asarray(data["time"])
    fig = new_figure(11, 4.5)
    ax = fig.subplots()
    _band_lines(ax, time, [np.asarray(data[f"{variable}({a})"]) * scale for a in motor_axes], motor_axes)
    ax.set_ylabel(ylabel)
    fig.suptitle(title)
    return save_figure(fig, path)


def plot_recording(data: Data, out_dir: str | Path, motor_axes: Sequence[int] = DEFAULT_AXES,
                   force_limits: ArrayLike | None = None) -> list[Path]:
    """All the plots above into ``out_dir`` (pose.png, pose_error.png, motor_positions.png,
    band_forces.png, following_errors.png); returns the paths written."""
    out = Path(out_dir)
    return [plot_pose(data, out / "pose.png"),
            plot_pose_error(data, out / "pose_error.png"),
            plot_motor_positions(data, out / "motor_positions.png", motor_axes),
            plot_band_forces(data, out / "band_forces.png", force_limits),
            plot_following_errors(data, out / "following_errors.png", motor_axes)]
