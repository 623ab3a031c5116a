"""The first hour's first run: `hexaband warm` on a cold numba cache, then the first and a second
`hexaband demo`, each a fresh process, timed by the wall clock.

The cold cache is a fresh NUMBA_CACHE_DIR (nothing of the checkout's cache is touched), so this is
what `make demo` does after installing. Reference, same run: the second demo on the same warm cache
(what every later run costs); the figure of interest is the first demo's wall time after the warm
step (the issue asks ≤ 60 s on the 2-core benchmark machine). Takes minutes (the compile).

    python benchmarks/first_run.py            # prints JSON
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import json_ready, machine_info


def _timed(args: list[str], env: dict[str, str], cwd: Path) -> tuple[float, str]:
    started = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", "from hexaband.cli import main; main()", *args], env=env, cwd=cwd,
                         capture_output=True, text=True, timeout=3600)
    if out.returncode != 0:
        raise SystemExit(f"hexaband {' '.join(args)} failed ({out.returncode}): {out.stderr[-800:]}")
    return time.perf_counter() - started, out.stdout + out.stderr


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="hexaband-first-run-") as scratch:
        root = Path(scratch)
        env = {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba-cache")}
        env.pop("NUMBA_DISABLE_JIT", None)
        warm_s, _ = _timed(["warm", "--quiet"], env, root)
        first_s, first_out = _timed(["demo", "--out", "out/demo1"], env, root)
        second_s, _ = _timed(["demo", "--out", "out/demo2"], env, root)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    print(json.dumps(json_ready({
        "benchmark": "first_run", "machine": machine_info(), "load_average_1min": load,
        "warm_cold_cache_s": warm_s, "first_demo_s": first_s, "second_demo_s": second_s,
        "reference": {"what": "second demo, same warm cache", "s": second_s},
        "first_demo_over_reference": first_s / second_s,
        "first_demo_says_first_run": "first run" in first_out.lower(),
    }), indent=2))


if __name__ == "__main__":
    main()
