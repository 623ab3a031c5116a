"""`--workers N` and `--scheduler ADDRESS`: where a sweep's independent twin runs execute."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

if TYPE_CHECKING:      # the analysis package is imported when a sweep runs, not for --help
    from ..analysis.executor import Executor

__all__ = ["WorkersOption", "SchedulerOption", "executor_from_options"]

WorkersOption = Annotated[int | None, typer.Option(
    "--workers", help="Local processes for the independent runs (default: one per core; 1: in this process).")]
SchedulerOption = Annotated[str | None, typer.Option(
    "--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (needs hexaband[cluster]); "
                        "overrides --workers.")]


def executor_from_options(workers: int | None, scheduler: str | None) -> "Executor":
    """The executor the options ask for (close it when done: it is a context manager)."""
    from ..analysis.executor import make_executor

    return make_executor(workers, scheduler)
