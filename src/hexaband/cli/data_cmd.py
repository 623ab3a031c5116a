"""`hexaband sample-data`: the packaged sample files (recording, UFF, DAQ CSV, measurements) into a directory."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import COMMAND, JsonOption, console, output_dir, print_json

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    app.command("sample-data", **COMMAND)(sample_data)


def sample_data(out: Annotated[Path, typer.Option("--out", "-o", help="Directory to put the files in (created).")]
                = Path("sample-data"),
                regenerate: Annotated[bool, typer.Option(
                    "--regenerate", help="Make the files again (the twin experiment and the seeded synthetic "
                                         "tests, seconds) instead of copying the packaged ones.")] = False,
                json: JsonOption = False) -> None:
    """Sample data for the docs' commands: run.h5 (a twin recording), lab.uff (FRFs, UFF 58), daq.csv (a
    shaker test), measured.csv (tracker measurements for `calibrate`) and move.prg (an ACSPL+ program)."""
    from ..data import copy_samples, generate_samples

    output_dir("--out", out)
    written = generate_samples(out) if regenerate else copy_samples(out)
    if json:
        print_json({"files": [str(p) for p in written], "bytes": [p.stat().st_size for p in written],
                    "regenerated": regenerate})
        return
    for path in written:
        console.print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)", highlight=False)
