"""Helpers shared by the benchmark scripts: one thread, one core, machine facts, repeat statistics,
strict JSON. Importing it sets the thread-count variables before numpy and numba load."""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

__all__ = ["pin_one_core", "machine_info", "stats", "json_ready"]


def pin_one_core() -> list[int] | None:
    """Pin this process to one CPU (the lowest it may use); returns the affinity set or None."""
    try:
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return None


def machine_info(affinity: list[int] | None = None) -> dict[str, Any]:
    """CPU model, core count, the affinity set and the versions that matter."""
    import numba

    import hexaband

    info: dict[str, Any] = {"cpu_model": None, "cpu_count": os.cpu_count(), "affinity": affinity,
                            "platform": platform.platform(), "python": sys.version.split()[0],
                            "numpy": np.__version__, "numba": numba.__version__,
                            "hexaband": hexaband.__version__}
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    info["cpu_model"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return info


def stats(values: list[float], higher_is_better: bool = True) -> dict[str, float]:
    """best / median / worst of repeats."""
    v = np.asarray(values, dtype=float)
    best, worst = (v.max(), v.min()) if higher_is_better else (v.min(), v.max())
    return {"best": float(best), "median": float(np.median(v)), "worst": float(worst)}


def json_ready(obj: Any) -> Any:
    """Strict JSON: numpy scalars and booleans to Python, non-finite floats to strings."""
    if isinstance(obj, dict):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else str(v)
    return obj
