"""`hexaband plot FILE.h5 [CHANNEL ...]`: a recording's channels as one PNG, one axis per unit."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import InputError
from .common import COMMAND, JsonOption, console, output_file, print_json, readable_file

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    app.command(**COMMAND)(plot)


def plot(recording: Annotated[Path, typer.Argument(help="A hexaband HDF5 recording (.h5).", show_default=False)],
         channels: Annotated[list[str] | None, typer.Argument(
             help="Channels to plot: names (X_APOS, FPOS(0), pose(x), band_force(2)) or families (APOS, FPOS, pose, "
                  "band_force, accel); default: every channel but time and status bits.", show_default=False)] = None,
         out: Annotated[Path | None, typer.Option(
             "--out", "-o", help="PNG to write (its directory is created); default: out/plot/NAME.png, NAME the "
                                 "recording's.", show_default=False)] = None,
         json: JsonOption = False) -> None:
    """Plot a recording: command (APOS, RPOS) against feedback (FPOS, the true pose), in mm and degrees,
    one axis per unit (mm, deg, N, m/s², following errors apart)."""
    from ..control.recording import read_recording
    from ..io.channel_plot import plot_channels, select_channels

    readable_file("FILE", recording)
    target = output_file("--out", out if out is not None else Path("out/plot") / f"{recording.stem}.png")
    try:
        data, units, period = read_recording(recording)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"FILE {recording}: cannot read it as a hexaband HDF5 recording ({exc})") from None
    chosen = select_channels(list(data), channels)
    written = plot_channels(data, units, chosen, target, title=f"{recording.name}: {len(data['time'])} samples "
                                                               f"every {period * 1e3:g} ms")
    if json:
        print_json({"recording": str(recording), "channels": chosen, "plot": str(written),
                    "samples": len(data.get("time", [])), "period_s": period})
        return
    console.print(f"wrote {written} ({len(chosen)} channels: {', '.join(chosen)})", highlight=False)
