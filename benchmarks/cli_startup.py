"""Start-up of the command line: CPU time of `hexaband --help` and of one-pose commands against
`python -c "import numpy"` in the same run (the floor any numpy program pays), and `hexaband ik` with
the numba kernels for comparison. CPU time (user + system of the child) holds on a busy machine
better than wall time; each figure is the best of REPEATS runs."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys

from common import json_ready, machine_info

REPEATS = 7
POSE = ["0", "0", "-600", "0", "0", "0"]
ENTRY = [sys.executable, "-c", "import sys; from hexaband.cli import main; sys.argv[0] = 'hexaband'; main()"]


def cpu_seconds(args: list[str], env: dict[str, str] | None = None) -> float:
    """Best CPU time (s) of REPEATS runs of ``args``."""
    best = float("inf")
    for _ in range(REPEATS):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(args, capture_output=True, env=env, check=False)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        best = min(best, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
    return best


def main() -> None:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
    jit = {**env, "NUMBA_DISABLE_JIT": "0"}
    numpy_s = cpu_seconds([sys.executable, "-c", "import numpy"], env)
    cases = {
        "help": cpu_seconds(ENTRY + ["--help"], env),
        "ik": cpu_seconds(ENTRY + ["ik", *POSE], env),
        "fk_counts": cpu_seconds(ENTRY + ["fk", "12457148", "12457148", "12457098", "12456809", "12456809",
                                          "12457098", "--input", "counts"], env),
        "robot_validate": cpu_seconds(ENTRY + ["robot", "validate", "src/hexaband/robots/default.toml"], env),
        "ik_with_numba_kernels": cpu_seconds(ENTRY + ["ik", *POSE], jit),
    }
    out = {"benchmark": "cli_startup", "machine": machine_info(), "baseline_import_numpy_cpu_s": numpy_s,
           "cpu_s": cases, "ratio_to_import_numpy": {k: v / numpy_s for k, v in cases.items()},
           "goal_ratio": 3.0}
    print(json.dumps(json_ready(out), indent=2))


if __name__ == "__main__":
    main()
