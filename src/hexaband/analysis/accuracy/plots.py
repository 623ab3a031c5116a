"""PNG plots of an accuracy map: per level, the position and angle error at each pose of the grid."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...io.plots import new_figure, save_figure
from .map import AccuracyMap, LevelAccuracy

__all__ = ["plot_level", "plot_accuracy_map"]


def plot_level(acc: LevelAccuracy, path: str | Path, title: str | None = None) -> Path:
    """Two panels over the pose index: |Δp| (µm) and the rotation error (µrad), with max and rms.

    Parameters
    ----------
    acc : LevelAccuracy
    path : str or Path
        PNG to write.
    title : str, optional
        Figure title; default the level's name.
    """
    fig = new_figure(9.0, 3.4)
    figures = acc.figures()
    index = np.arange(len(acc.position_error))
    for k, (values, unit, key) in enumerate(((acc.position_error * 1e6, "µm", "position_um"),
                                             (acc.angle_error * 1e6, "µrad", "angle_urad"))):
        ax = fig.add_subplot(1, 2, k + 1)
        ax.bar(index, np.nan_to_num(values, nan=0.0), color=np.where(np.isfinite(values), "C0", "C3"))
        ax.axhline(figures[f"rms_{key}"], color="C1", lw=1, label="rms")
        ax.set_xlabel("pose of the grid")
        ax.set_ylabel(f"{key.split('_')[0]} error, {unit}")
        ax.set_title(f"max {figures[f'max_{key}']:.3g} {unit}", fontsize=9)
        ax.legend(fontsize=8)
    fig.suptitle(title or f"true − commanded pose after settling, compensation {acc.level!r}", fontsize=10)
    return save_figure(fig, path)


def plot_accuracy_map(result: AccuracyMap, directory: str | Path) -> list[Path]:
    """``accuracy_<level>.png`` per level (and ``accuracy_hysteresis.png``) in ``directory``."""
    directory = Path(directory)
    paths = [plot_level(acc, directory / f"accuracy_{name}.png") for name, acc in result.levels.items()]
    if result.hysteresis is not None:
        paths.append(plot_level(result.hysteresis, directory / "accuracy_hysteresis.png",
                                f"two approaches to each pose, compensation {result.hysteresis.level!r}: "
                                "what drum friction leaves"))
    return paths
