"""PNG plots of an acceleration-range result: force limits per axis and residual maps over (a, j).

Each function writes one PNG (matplotlib Agg canvas, no pyplot state) and returns its path. The
axes are in the command line's units: mm for translations and degrees for rotations (the result is SI).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...io.plots import legend_outside, new_figure, save_figure
from ...robot.model import Robot
from .range import AXES, AccelRangeResult, axis_directions, move_residual
from .profile import scurve

__all__ = ["plot_force_limits", "plot_residual_map", "plot_accel_report", "user_unit"]


def user_unit(axis: str) -> tuple[str, float]:
    """(unit, factor from SI) of a pose axis at the command line: ("mm", 1000) or ("deg", 180/π)."""
    return ("mm", 1e3) if axis in "xyz" else ("deg", float(np.degrees(1.0)))


def plot_force_limits(result: AccelRangeResult, path: str | Path) -> Path:
    """Bars of the force-limited acceleration along +axis and −axis, with the chosen acceleration."""
    fig = new_figure(9.0, 3.6)
    groups = (("x", "y", "z"), ("a", "b", "c"))
    for panel, names in enumerate(groups):
        unit, k = user_unit(names[0])
        ax = fig.add_subplot(1, 2, panel + 1)
        rows = [r for r in result.axes if r.axis in names]
        x = np.arange(len(rows))
        ax.bar(x - 0.2, [min(r.force_limit_positive, 1e3) * k for r in rows], 0.4, label="force limit +")
        ax.bar(x + 0.2, [min(r.force_limit_negative, 1e3) * k for r in rows], 0.4, label="force limit −")
        ax.plot(x, [r.acceleration * k for r in rows], "k_", markersize=28, mew=2, label="chosen")
        ax.set_xticks(x, [r.axis for r in rows])
        ax.set_yscale("log")
        ax.set_xlabel("axis")
        ax.set_ylabel(f"acceleration ({unit}/s²)")
        ax.set_title("translations" if panel == 0 else "rotations", fontsize=9)
        ax.grid(True, alpha=0.3, which="both")
        if panel == 1:
            legend_outside(ax)
    fig.suptitle("Largest acceleration with band forces inside their limits")
    return save_figure(fig, path)


def plot_residual_map(robot: Robot, result: AccelRangeResult, axis: str, path: str | Path,
                      points: int = 60) -> Path:
    """Model residual (m/s²) over acceleration × jerk for no shaper and the chosen one, first pose.

    The threshold is drawn as a contour and the optimum as a star; the title gives its move time.
    """
    row = result.axis(axis)
    settings = result.settings
    pose = result.poses[0]
    modes = result.modes[0]
    direction = axis_directions(pose)[AXES.index(axis)]
    distance, velocity = settings.move(axis)
    a_top = max(min(row.force_limit_positive, row.force_limit_negative), row.acceleration, 1e-9)
    acc = np.geomspace(a_top * settings.acceleration_floor, a_top, points)
    ratio = np.geomspace(1.0, settings.jerk_span, points)
    A, Rj = np.meshgrid(acc, ratio)
    kinds = ["none"] + ([row.shaper] if row.shaper != "none" else [])
    fig = new_figure(5.0 * len(kinds) + 0.5, 4.0)
    unit, k = user_unit(axis)
    for panel, kind in enumerate(kinds):
        ax = fig.add_subplot(1, len(kinds), panel + 1)
        design = (row.shaper_frequency_hz, row.shaper_damping) if kind != "none" else None
        Z = move_residual(robot, pose, modes, direction, distance, velocity, A, A * Rj, kind, design,
                          settings.frequency_uncertainty)
        mesh = ax.pcolormesh(A * k, A * Rj * k, np.log10(np.maximum(Z, 1e-6)), shading="auto", cmap="viridis")
        ax.contour(A * k, A * Rj * k, Z, levels=[row.model_threshold], colors="w", linewidths=1.5)
        if kind == row.shaper:
            ax.plot(row.acceleration * k, row.jerk * k, "r*", markersize=12)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"acceleration ({unit}/s²)")
        ax.set_ylabel(f"jerk ({unit}/s³)")
        ax.set_title(f"{axis}: {kind}", fontsize=9)
        fig.colorbar(mesh, ax=ax, label="log10 of residual vibration (m/s²)")
    time = float(scurve(distance, velocity, row.acceleration, row.jerk).duration)
    fig.suptitle(f"Residual vibration after a {distance * k:.3g} {unit} move along {axis} (model limit "
                 f"{row.model_threshold:.3g} m/s²; optimum {row.move_time_s:.3f} s, profile {time:.3f} s)",
                 fontsize=9)
    return save_figure(fig, path)


def plot_accel_report(robot: Robot, result: AccelRangeResult, directory: str | Path) -> list[Path]:
    """The force-limit chart and one residual map per analysed axis into ``directory``."""
    directory = Path(directory)
    paths = [plot_force_limits(result, directory / "accel_force_limits.png")]
    paths += [plot_residual_map(robot, result, row.axis, directory / f"accel_residual_{row.axis}.png")
              for row in result.axes if row.acceleration > 0]
    return paths
