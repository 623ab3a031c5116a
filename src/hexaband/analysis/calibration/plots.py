"""PNG plots of a calibration: motor-length residuals before and after, and (synthetic data) the
parameter errors against their noise bounds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ...io.plots import new_figure, save_figure
from .fit import CalibrationResult

__all__ = ["plot_calibration"]


def plot_calibration(result: CalibrationResult, path: str | Path, truth: NDArray[np.float64] | None = None,
                     sigmas: float = 4.0) -> Path:
    """Residual histograms (µm) and, with ``truth``, |error| / bound per parameter.

    Parameters
    ----------
    result : CalibrationResult
    path : str or Path
        PNG to write.
    truth : ndarray (p,), optional
        True parameter values (synthetic data).
    sigmas : float
        The bound is ``sigmas``·std.
    """
    panels = 3 if truth is not None else 2
    fig = new_figure(4.2 * panels, 3.6)
    for k, (data, label) in enumerate(((result.residuals_before, "nominal robot"),
                                       (result.residuals_after, "calibrated"))):
        ax = fig.add_subplot(1, panels, k + 1)
        ax.hist(np.ravel(data) * 1e6, bins=40)
        ax.set_xlabel("motor-length residual (µm)")
        ax.set_ylabel("count (band × pose)")
        ax.set_title(f"{label}: rms {np.sqrt(np.mean(np.square(data))) * 1e6:.3g} µm", fontsize=9)
    if truth is not None:
        ax = fig.add_subplot(1, panels, 3)
        ratio = np.abs(result.estimate - truth) / result.bound(sigmas)
        ax.bar(np.arange(len(ratio)), ratio)
        ax.axhline(1.0, color="r", lw=1)
        ax.set_xlabel("parameter index (file order)")
        ax.set_ylabel(f"|error| / {sigmas:g}σ bound (1)")
        ax.set_title(f"recovery: worst {ratio.max():.2f} of the bound", fontsize=9)
    fig.suptitle("Calibration: motor-length residuals before and after")
    return save_figure(fig, path)
