"""ACSPL+ benchmark: cost per controller cycle of the paper's listing and of the generated program in the twin.

Run ``python benchmarks/acspl.py``; it prints one JSON object to stdout (nothing else) and takes
about a minute. The twin is the packaged robot (6 motors, 20 kHz servo, 1 kHz cycle), motors
disabled (the listing's planar formula is not the twin's band model, so its RPOS must not drive
the motors); each program runs in buffer 0 with the packaged robot's numbers.

Cases, each over ``REPEATS`` repeats on a fresh controller, interleaved, CPU time of ``sleep(SLEEP_S)``:

``baseline``        the twin without a program (the engine runs 100 cycles per call).
``stepped``         the twin alone per cycle: a program that only keeps it stepping cycle by cycle (an
                    armed autoroutine whose condition is never true). This is the same-run baseline of
                    the requirements: a running program makes the twin step cycle by cycle, and that
                    price is the twin's, not the program's.
``listing``         the paper's listing: per cycle one turn of ``while 1; block … end; end`` (31
                    assignments) and six CONNECT formulas.
``generated``       ``hexaband acspl``'s program for the packaged robot at the full level (per band the
                    swivel plane, tangent point and a Newton iteration on the stretch).
``elastic``         the same at the elastic level: the full level's text, then per cycle the statics of the
                    pose (6×6 Gaussian elimination with partial pivoting, written out) and a second Newton
                    per band on the stretched band.
``*_python``        the three programs with their BLOCKs' Python functions (no native code): the same-run
                    figures of the interpreter alone.

BLOCKs run natively (``hexaband.sim.programs.native``): each program's native functions are built in the
warm-up, in a fresh cache directory so that every run measures the build (``native_build_cpu_s``: the
child process's CPU time; ``native_load_cpu_s``: loading the machine code into the twin's process), and
the repeats' fresh twins find them in the process's cache. ``in_cycle_python_us`` times the same cycles
with the BLOCKs' Python functions (the reference path, and the figure before native BLOCKs).

``*_cost_us_per_cycle`` = (case − stepped) CPU time / cycles, paired by repeat;
``*_cost_best_of_repeats_us_per_cycle`` = fastest case − fastest stepped (load from other work only adds
time, so on a shared machine this is the steadiest figure): what the requirements bound (listing ≤ 10 µs,
generated ≤ 20 µs); ``*_over_chunked_twin_us_per_cycle`` = (case − baseline) adds the per-cycle stepping.
``in_cycle_us`` times the program's own work inside one cycle directly (the buffers' step and the CONNECT
formulas, ``N_INSIDE`` cycles). Single cycles (``sleep(0.001)`` each, wall clock, ``N_SINGLE``) give the
spread: median, p99 and max.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import gc  # noqa: E402
import json  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402

import hexaband  # noqa: E402
from hexaband.acspl.generator import generate_connect_program  # noqa: E402
from hexaband.acspl.paper import paper_program  # noqa: E402
from hexaband.sim.programs.native import compile_times  # noqa: E402
from common import json_ready, machine_info, pin_one_core, stats  # noqa: E402

REPEATS = 7
SLEEP_S = 2.0           # s simulated per repeat
N_SINGLE = 2000         # single cycles timed one by one
N_INSIDE = 5000         # cycles of the programs' own work timed directly
REQUIREMENT_US = {"listing": 10.0, "generated": 20.0, "elastic": 1000.0}   # elastic: the 1 ms cycle itself

STEPPED = "GLOBAL INT NEVER\nSTOP\nON NEVER = 1\nRET\n"
PROGRAMS = ("listing", "generated", "elastic")


def listing_program(robot) -> str:
    """The paper's program with the robot's planar joints (x, y) in mm as its constants."""
    return paper_program(robot.platform_joints[:, :2] * 1e3, robot.base_joints[:, :2] * 1e3)


def controller(robot, program: str | None, native: bool = True):
    """A fresh twin, motors disabled, with ``program`` running in buffer 0 past its set-up lines, its
    BLOCKs native (once built) or, ``native=False``, their Python functions."""
    ctl = hexaband.connect("sim", robot=robot)
    if program is not None:
        ctl.load_program(0, program)
        for block in ctl.programs.native_blocks(0):
            if not native:
                block.python_only()
        ctl.start(0)
    ctl.sleep(0.05)
    return ctl


def cpu(run: Callable[[], None]) -> float:
    gc.collect()
    t0 = time.process_time()
    run()
    return time.process_time() - t0


def in_cycle_us(robot, program: str, native: bool = True) -> float:
    """CPU µs per cycle of the program buffers' step and the CONNECT formulas, called directly, with
    the BLOCKs native or (``native=False``) their Python functions."""
    ctl = controller(robot, program, native)
    programs = ctl.programs
    assert all(block.native == native for block in programs.native_blocks(0))

    def cycles() -> None:
        for _ in range(N_INSIDE):
            programs.cycle()
            ctl._evaluate_formulas()
    seconds = cpu(cycles)
    assert ctl.program_status(0)["error"] is None
    ctl.close()
    return seconds / N_INSIDE * 1e6


def single_cycles_us(ctl) -> np.ndarray:
    out = np.empty(N_SINGLE)
    for k in range(N_SINGLE):
        t0 = time.perf_counter()
        ctl.sleep(0.001)
        out[k] = time.perf_counter() - t0
    return out * 1e6


def main() -> None:
    t_start = time.perf_counter()
    affinity = pin_one_core()
    robot = hexaband.load_robot()
    programs: dict[str, str | None] = {"baseline": None, "stepped": STEPPED, "listing": listing_program(robot),
                                       "generated": generate_connect_program(robot, "full"),
                                       "elastic": generate_connect_program(robot, "elastic")}
    os.environ["HEXABAND_CACHE_DIR"] = tempfile.mkdtemp(prefix="hexaband-acspl-bench-")   # a fresh build
    native: dict[str, dict[str, Any]] = {}
    for name, program in programs.items():       # warm-up: numba kernels, first compiles, native BLOCKs
        ctl = controller(robot, program)
        if program is not None and ctl.programs.native_blocks(0):
            t0 = time.perf_counter()
            assert ctl.programs.compile_native(0, timeout=600)
            times = [compile_times(b.source) for b in ctl.programs.native_blocks(0)]
            native[name] = {"blocks": len(times), "build_cpu_s": sum(t[0] or 0.0 for t in times),
                            "load_cpu_s": sum(t[1] for t in times), "wall_s": time.perf_counter() - t0}
        ctl.sleep(0.2)

    cycles = round(SLEEP_S / 1e-3)
    cases = {name: (program, True) for name, program in programs.items()}
    cases.update({f"{name}_python": (programs[name], False) for name in PROGRAMS})
    cpus: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(REPEATS):                     # interleaved, so that load changes hit all cases alike
        for name, (program, fast) in cases.items():
            ctl = controller(robot, program, fast)
            cpus[name].append(cpu(lambda: ctl.sleep(SLEEP_S)))
            if program not in (None, STEPPED):
                assert ctl.program_status(0)["running"] and ctl.program_status(0)["error"] is None
            ctl.close()
    per_cycle = {name: np.array(w) / cycles * 1e6 for name, w in cpus.items()}
    singles = {name: single_cycles_us(controller(robot, program)) for name, program in programs.items()}
    inside = {name: in_cycle_us(robot, programs[name]) for name in PROGRAMS}
    inside_python = {name: in_cycle_us(robot, programs[name], native=False) for name in PROGRAMS}

    def spread(us: np.ndarray) -> dict[str, float]:
        return {"median": float(np.median(us)), "p99": float(np.percentile(us, 99)), "max": float(us.max())}

    out: dict[str, Any] = {
        "benchmark": "hexaband ACSPL+: the paper's listing and the generated program in the twin",
        "robot": robot.config.name,
        "twin": {"motors": 6, "motors_enabled": False, "cycle_s": 1e-3, "simulated_s_per_repeat": SLEEP_S},
        "us_per_cycle": {name: stats(list(v), higher_is_better=False) for name, v in per_cycle.items()},
        "requirement_us_per_cycle": REQUIREMENT_US,
    }
    for name in [*PROGRAMS, *(f"{p}_python" for p in PROGRAMS)]:
        cost = per_cycle[name] - per_cycle["stepped"]          # paired by repeat
        out[f"{name}_cost_us_per_cycle"] = stats(list(cost), higher_is_better=False)
        out[f"{name}_cost_ratio_to_twin_per_cycle"] = float(np.median(cost) / np.median(per_cycle["stepped"]))
        out[f"{name}_over_chunked_twin_us_per_cycle"] = stats(list(per_cycle[name] - per_cycle["baseline"]),
                                                               higher_is_better=False)
        # Load from other work only adds time: the fastest repeat of each case is its least disturbed one.
        best = float(per_cycle[name].min() - per_cycle["stepped"].min())
        out[f"{name}_cost_best_of_repeats_us_per_cycle"] = best
        if name in REQUIREMENT_US:
            out[f"{name}_meets_requirement"] = bool(best <= REQUIREMENT_US[name])
    out["in_cycle_us"] = inside
    out["in_cycle_python_us"] = inside_python
    out["native_blocks"] = native
    out["single_cycle_us"] = {name: spread(v) for name, v in singles.items()}
    out["machine"] = machine_info(affinity)
    out["settings"] = {"repeats": REPEATS, "sleep_s": SLEEP_S, "single_cycles": N_SINGLE, "inside_cycles": N_INSIDE,
                       "timer": "time.process_time (single cycles: time.perf_counter)",
                       "summary": "best = lowest time; cost = case − stepped per repeat (interleaved runs)",
                       "threads": "NUMBA/OMP/OPENBLAS/MKL_NUM_THREADS=1 unless set"}
    out["settings"]["total_runtime_s"] = time.perf_counter() - t_start
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
