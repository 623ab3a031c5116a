"""PNG plots of the workspace, mode and modal analyses (matplotlib Agg canvas, no pyplot state).

Each function writes one file and returns its path. Lengths are drawn in mm, angles in degrees.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..io.plots import legend_outside, new_figure, save_figure
from .modal import FrequencyResponse, ModalEstimate
from .workspace import WorkspaceMap

__all__ = ["plot_workspace_slice", "plot_frequency_map", "plot_mode_shapes", "plot_frf", "plot_psd"]


def _user(axis: str, values: NDArray[np.float64]) -> tuple[NDArray[np.float64], str]:
    if axis in ("x", "y", "z"):
        return values * 1e3, f"{axis} (mm)"
    return np.degrees(values), f"{axis} (deg)"


def plot_workspace_slice(ws: WorkspaceMap, across: str, value: float, path: str | Path) -> Path:
    """Reachable cells and the scaled condition number on the grid plane nearest ``value`` across ``across``."""
    names = list(ws.axes)
    k = names.index(across)
    index, ok = ws.slice(across, value)
    cond = np.take(ws.condition_number, index, axis=k)
    u, v = [n for n in names if n != across]
    uu, ulabel = _user(u, ws.axes[u])
    vv, vlabel = _user(v, ws.axes[v])
    at, at_label = _user(across, ws.axes[across][index:index + 1])
    fig = new_figure(11, 4.6)
    left, right = fig.subplots(1, 2)
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    # Two colours and a legend: a slice with no reachable pose reads as such, not as a pale green.
    colours = ("0.85", "tab:green")
    left.pcolormesh(uu, vv, ok.T.astype(float), cmap=ListedColormap(colours), vmin=0, vmax=1, shading="nearest")
    left.legend(handles=[Patch(color=colours[1], label="reachable"), Patch(color=colours[0], label="not reachable")],
                loc="upper right", fontsize="small", framealpha=0.9)
    at_unit = "mm" if across in ("x", "y", "z") else "deg"
    left.set_title(f"reachable: {ok.sum()} of {ok.size} grid poses at {across} = {at[0]:.4g} {at_unit}")
    from matplotlib.colors import LogNorm

    shown = np.where(np.isfinite(cond), cond, np.nan).T
    finite = shown[np.isfinite(shown)]
    norm = LogNorm(vmin=max(finite.min(), 1.0), vmax=max(finite.max(), 1.0 + 1e-9)) if len(finite) else None
    mesh = right.pcolormesh(uu, vv, shown, cmap="viridis", norm=norm, shading="nearest")
    fig.colorbar(mesh, ax=right, label="condition number (scaled Jacobian, log)")
    if ok.any() and not ok.all() and min(ok.shape) > 1:
        right.contour(uu, vv, ok.T.astype(float), levels=[0.5], colors="w", linewidths=1.0)
    right.set_title("conditioning / singularity map (white: reachable edge)")
    fig.suptitle(f"Workspace slice across {across} (green: reachable, grey: not)")
    for ax in (left, right):
        ax.set_xlabel(ulabel)
        ax.set_ylabel(vlabel)
        ax.set_aspect("auto")
    return save_figure(fig, path)


def plot_frequency_map(u_axis: str, u: NDArray, v_axis: str, v: NDArray, frequencies_hz: NDArray,
                       reachable: NDArray, path: str | Path, title: str = "first natural frequency") -> Path:
    """A map of one natural frequency (Hz) over a grid plane (u, v in m or rad), unreachable blank."""
    uu, ulabel = _user(u_axis, u)
    vv, vlabel = _user(v_axis, v)
    fig = new_figure(6.5, 5)
    ax = fig.subplots()
    mesh = ax.pcolormesh(uu, vv, np.where(reachable, frequencies_hz, np.nan).T, cmap="plasma", shading="nearest")
    fig.colorbar(mesh, ax=ax, label="natural frequency (Hz)")
    ax.set_xlabel(ulabel)
    ax.set_ylabel(vlabel)
    ax.set_title(title)
    return save_figure(fig, path)


def plot_mode_shapes(frequencies_hz: NDArray, shapes: NDArray, length_scale: float, path: str | Path) -> Path:
    """Bars of each mode's shape [x, y, z, a·L, b·L, c·L] (rotations scaled by a length, normalised)."""
    fig = new_figure(11, 5)
    axes = fig.subplots(2, 3, sharey=True).ravel()
    labels = ["x", "y", "z", "ωx·L", "ωy·L", "ωz·L"]
    for j, ax in enumerate(axes[:len(frequencies_hz)]):
        shape = np.real(shapes[:, j]).copy()
        shape[3:] *= length_scale
        shape /= np.max(np.abs(shape)) or 1.0
        ax.bar(labels, shape, color="C0")
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set_title(f"mode {j + 1}: {frequencies_hz[j]:.2f} Hz")
        ax.grid(alpha=0.3)
    for ax in axes[::3]:
        ax.set_ylabel("normalised amplitude (1)")
    for ax in axes[3:]:
        ax.set_xlabel("component (rotations × L)")
    fig.suptitle(f"Mode shapes: platform motion per mode, rotations scaled by L = {length_scale * 1e3:.0f} mm")
    return save_figure(fig, path)


def plot_frf(frf: FrequencyResponse, outputs: list[str], path: str | Path,
             estimates: list[ModalEstimate] = (), predicted_hz: NDArray | None = None,
             f_range: tuple[float, float] | None = None, unit: str = "((output unit)/(input unit))",
             title: str = "Frequency response function (H1)") -> Path:
    """|H| (log), phase and coherence of each output, with identified and predicted frequencies marked.

    ``unit`` is the unit of H in parentheses (output per input, e.g. "((m/s²)/N)"); coherence is left
    blank where the FRF came without it (NaN, e.g. FRFs read from a universal file).
    """
    f = frf.freq_hz
    sel = (f > 0) if f_range is None else (f >= f_range[0]) & (f <= f_range[1])
    fig = new_figure(10, 8)
    mag, phase, coh = fig.subplots(3, 1, sharex=True)
    for k, name in enumerate(outputs):
        mag.semilogy(f[sel], np.abs(frf.frf[k, sel]), lw=0.9, label=name)
        phase.plot(f[sel], np.degrees(np.angle(frf.frf[k, sel])), lw=0.8)
        coh.plot(f[sel], frf.coherence[k, sel], lw=0.8)
    for est, style in zip(estimates, ("-", ":")):
        for fn in est.natural_hz:
            mag.axvline(fn, color="k", ls=style, lw=0.8)
        if len(est.natural_hz):
            mag.plot([], [], color="k", ls=style, label=f"identified ({est.method})")
    if predicted_hz is not None:
        for fn in predicted_hz:
            if f[sel][0] <= fn <= f[sel][-1]:
                mag.axvline(fn, color="C3", ls="--", lw=0.8)
        mag.plot([], [], color="C3", ls="--", label="predicted")
    mag.set_ylabel(f"|H| {unit}")
    phase.set_ylabel("phase of H (deg)")
    coh.set_ylabel("coherence (1)")
    coh.set_xlabel("frequency (Hz)")
    coh.set_ylim(0, 1.05)
    legend_outside(mag)
    for ax in (mag, phase, coh):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)


def plot_psd(freq_hz: NDArray, psd: NDArray, outputs: list[str], path: str | Path,
             estimate: ModalEstimate | None = None, unit: str = "((channel unit)²/Hz)",
             title: str = "Power spectral density (Welch)") -> Path:
    """Welch PSD of each output (log), identified peaks marked.

    ``unit`` is the PSD's unit in parentheses, e.g. "((m/s²)²/Hz)".
    """
    fig = new_figure(10, 4.5)
    ax = fig.subplots()
    for k, name in enumerate(outputs):
        ax.semilogy(freq_hz[1:], psd[k, 1:], lw=0.9, label=name)
    if estimate is not None:
        for fn in estimate.natural_hz:
            ax.axvline(fn, color="k", ls=":", lw=0.8)
        if len(estimate.natural_hz):
            ax.plot([], [], color="k", ls=":", label=f"identified ({estimate.method})")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"PSD {unit}")
    ax.grid(alpha=0.3)
    legend_outside(ax)
    ax.set_title(title)
    return save_figure(fig, path)
