"""Where the independent runs of a sweep execute: here, on a local process pool, or on a Dask cluster.

The twin-confirmed searches (the accel range over a region, the workspace's dynamic feasibility on
the twin, the calibration Monte-Carlo, the accuracy map) are made of runs that share nothing: each
builds its own twin from a robot and a seed. An ``Executor`` maps a module-level function over such
items and returns the results in item order, so a sweep gives the same answer on any executor for
the same seed — the runs are deterministic functions of their items, and no random state crosses
from one run to the next.

* ``SerialExecutor``: in this process, one after the other (the library's default).
* ``ProcessExecutor``: a local pool of ``workers`` processes (spawned, not forked: a twin's threads
  and numba's state are not copied; the numba cache makes each worker's start cheap).
* ``DaskExecutor``: the workers of a ``dask.distributed`` scheduler (``tcp://host:8786``); every
  worker needs hexaband importable. Install the optional extra: ``pip install hexaband[cluster]``.

``make_executor(workers, scheduler)`` picks one the way the CLI's ``--workers`` / ``--scheduler`` do.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Sequence, TypeVar

from ..errors import InputError

__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor", "run_map",
           "default_workers"]

T = TypeVar("T")


def default_workers() -> int:
    """Processes for a local pool when none is asked for: the cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:          # not on Linux
        return max(os.cpu_count() or 1, 1)


class Executor(ABC):
    """Maps a function over independent items; results come back in item order (an abstract base:
    ``SerialExecutor``, ``ProcessExecutor`` and ``DaskExecutor`` implement ``map``).

    Attributes
    ----------
    workers : int
        Runs that may execute at once (1 for serial).
    in_process : bool
        True when ``fn`` runs in this process (callbacks such as progress displays then work).
    """

    workers: int = 1
    in_process: bool = True

    @abstractmethod
    def map(self, fn: Callable[[Any], T], items: Sequence[Any]) -> list[T]:
        """``[fn(item) for item in items]``, perhaps elsewhere; ``fn`` must be picklable unless in-process."""

    def close(self) -> None:
        """Release workers (a no-op for the serial executor)."""

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def describe(self) -> dict[str, Any]:
        """What ran the sweep, for a report: kind and workers."""
        return {"kind": type(self).__name__.removesuffix("Executor").lower(), "workers": self.workers}


class SerialExecutor(Executor):
    """Every run in this process, in order."""

    def map(self, fn: Callable[[Any], T], items: Sequence[Any]) -> list[T]:
        return [fn(item) for item in items]


class ProcessExecutor(Executor):
    """A local pool of spawned worker processes, started on first use and kept until ``close``.

    Parameters
    ----------
    workers : int
        Processes, ≥ 1.
    """

    in_process = False

    def __init__(self, workers: int) -> None:
        if int(workers) < 1:
            raise InputError(f"workers {workers}: give 1 or more processes")
        self.workers = int(workers)
        self._pool: ProcessPoolExecutor | None = None

    def map(self, fn: Callable[[Any], T], items: Sequence[Any]) -> list[T]:
        items = list(items)
        if len(items) <= 1:           # a pool's start costs more than one run gains
            return [fn(item) for item in items]
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"))
        return list(self._pool.map(fn, items))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


class DaskExecutor(Executor):
    """The workers of a Dask distributed scheduler.

    Parameters
    ----------
    scheduler : str or distributed.Client
        Scheduler address (``tcp://host:8786``) or a connected client (e.g. of a ``LocalCluster``).
    """

    in_process = False

    def __init__(self, scheduler: Any) -> None:
        try:
            from distributed import Client
        except ImportError as exc:
            raise InputError("--scheduler needs dask.distributed: pip install 'hexaband[cluster]'") from exc
        if isinstance(scheduler, Client):
            self._client, self._own = scheduler, False
        else:
            if not isinstance(scheduler, str) or "://" not in scheduler:
                raise InputError(f"scheduler {scheduler!r}: give an address such as tcp://host:8786")
            try:
                self._client, self._own = Client(scheduler, timeout=10), True
            except (OSError, TimeoutError) as exc:
                raise InputError(f"scheduler {scheduler}: no Dask scheduler answers ({exc})") from exc
        self.workers = max(sum(w.get("nthreads", 1) for w in self._client.scheduler_info()["workers"].values()), 1)

    def map(self, fn: Callable[[Any], T], items: Sequence[Any]) -> list[T]:
        # pure=False: equal items are still separate runs (no result sharing by key).
        futures = self._client.map(fn, list(items), pure=False)
        return list(self._client.gather(futures))

    def close(self) -> None:
        if self._own:
            self._client.close()


def make_executor(workers: int | None = None, scheduler: Any = None) -> Executor:
    """The executor the CLI's ``--workers N`` / ``--scheduler ADDRESS`` ask for.

    Parameters
    ----------
    workers : int, optional
        Local processes; default ``default_workers()``; 1 runs serially in this process.
    scheduler : str or distributed.Client, optional
        A Dask scheduler; overrides ``workers``.
    """
    if scheduler is not None:
        return DaskExecutor(scheduler)
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise InputError(f"--workers {workers}: give 1 or more processes")
    return SerialExecutor() if n == 1 else ProcessExecutor(n)


def run_map(executor: Executor | None, fn: Callable[[Any], T], items: Sequence[Any]) -> list[T]:
    """``executor.map(fn, items)``, serially in this process when ``executor`` is None."""
    return (executor or SerialExecutor()).map(fn, items)
