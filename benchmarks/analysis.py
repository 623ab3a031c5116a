"""Analysis benchmark: workspace poses evaluated per second, and the time to a modal identification.

Run ``python benchmarks/analysis.py``; it prints one JSON object to stdout (nothing else) and takes
well under a minute on one core. The robot is the packaged one.

What is measured (``REPEATS`` repeats each, best / median / worst):

``workspace``        ``constant_orientation_workspace`` on a GRID³ position grid around home with
                     every constraint of ``check`` plus conditioning (smallest singular value) and
                     dynamic force feasibility under ±2 m/s² along x, y, z: poses per second.
``workspace_static`` the same without accelerations.
``baseline``         in the same run: a plain Python loop of ``robot.check(pose)`` over single poses
                     (what a caller without the grid API writes), poses per second, and the
                     vectorised ``robot.check`` on the whole grid alone.
``modal_60s``        a 60 s twin recording (the servo running, motor 1's reference perturbed by a
                     2 µm rms random signal through a CONNECT formula, 1 kHz, accelerometer x y z),
                     written to HDF5 once; timed: ``read_recording`` + ``analyse_recording`` (PSD,
                     H1 FRF, half-power peaks, LSCF order 24 with the stabilisation check).
``twin_experiment``  ``run_twin_modal`` end to end (40 passes ≈ 74 s of records): wall time, for scale.
``sweep_workers``    the accuracy map (28 grid poses and their second approach, 56 independent twin
                     runs) serially and on a local pool of 2 processes (``ProcessExecutor``), wall time
                     (parallel work has no single CPU clock): ``speedup`` = serial / pool, the pool
                     warm (workers started, hexaband imported and its kernels loaded by a first small
                     map of two poses) and cold (the pool's start and that first map added); the
                     results must be identical. Run before the script pins itself to one core, and
                     with the load average beside it: other work on the machine takes cores away.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import json_ready, machine_info, pin_one_core, stats  # noqa: E402  (sets the thread variables)

import gc  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

import hexaband  # noqa: E402
from hexaband.analysis.accuracy import accuracy_map  # noqa: E402
from hexaband.analysis.executor import ProcessExecutor, default_workers  # noqa: E402
from hexaband.analysis.modal import analyse_recording  # noqa: E402
from hexaband.analysis.stiffness import OUTPUTS, run_twin_modal  # noqa: E402
from hexaband.analysis.workspace import centred_axis, constant_orientation_workspace, position_grid  # noqa: E402
from hexaband.control.codes import POSE_AXES  # noqa: E402
from hexaband.sim.recording import read_recording  # noqa: E402
from hexaband.units import pose_from_user  # noqa: E402

REPEATS = 3
GRID = 31                     # points per axis of the workspace grid
HALF_WIDTH = 0.25             # m
N_BASELINE = 400              # single-pose check calls
RECORD_S = 60.0
ACCELERATIONS = np.array([[s * 2.0 if k == j else 0.0 for k in range(6)] for j in range(3) for s in (1, -1)])


def best_of(run: Callable[[], Any]) -> list[float]:
    """Wall seconds of REPEATS calls."""
    times = []
    for _ in range(REPEATS):
        gc.collect()
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return times


def workspace_cases(robot) -> dict[str, Any]:
    h = robot.home_pose
    axes = [centred_axis(h[k], HALF_WIDTH, GRID) for k in range(3)]
    n = GRID ** 3
    constant_orientation_workspace(robot, *[a[:3] for a in axes])        # warm-up
    dynamic = best_of(lambda: constant_orientation_workspace(robot, *axes, accelerations=ACCELERATIONS))
    static = best_of(lambda: constant_orientation_workspace(robot, *axes))
    grid = position_grid(*axes).reshape(-1, 6)
    check_only = best_of(lambda: robot.check(grid))
    singles = grid[np.random.default_rng(0).choice(len(grid), N_BASELINE, replace=False)]

    def loop() -> None:
        for pose in singles:
            robot.check(pose)

    loop_s = best_of(loop)
    rate = lambda seconds, count: [count / s for s in seconds]  # noqa: E731
    ws = constant_orientation_workspace(robot, *axes, accelerations=ACCELERATIONS)
    return {
        "grid": [GRID] * 3, "poses": n, "half_width_mm": HALF_WIDTH * 1e3, "reachable_fraction": ws.fraction,
        "workspace": {"poses_per_s": stats(rate(dynamic, n)), "accelerations": len(ACCELERATIONS)},
        "workspace_static": {"poses_per_s": stats(rate(static, n))},
        "baseline": {"single_pose_check_loop_poses_per_s": stats(rate(loop_s, N_BASELINE)),
                     "vectorised_check_only_poses_per_s": stats(rate(check_only, n)),
                     "what": "robot.check(pose) called per pose in a Python loop; and robot.check on the whole grid"},
        "speedup_vs_single_pose_loop_median": float(np.median(rate(dynamic, n)) / np.median(rate(loop_s, N_BASELINE))),
    }


def twin_recording(path: Path) -> None:
    """60 s of the running twin with motor 1's reference perturbed (see the module notes), to HDF5."""
    robot = hexaband.load_robot()
    ctl = hexaband.connect("sim", robot=robot)
    tx = robot.transmission("full")
    n = int(RECORD_S / ctl.cycle_time)
    b, a = signal.butter(4, [2.0, 150.0], btype="band", fs=1.0 / ctl.cycle_time)
    w = signal.lfilter(b, a, np.random.default_rng(0).standard_normal(n + 3000))[3000:]
    w *= 2e-6 / np.std(w)
    state = {"k": 0}

    def formula(apos: np.ndarray) -> float:
        k = state["k"]
        state["k"] += 1
        return float(tx.motor_lengths(pose_from_user(apos[list(POSE_AXES)]))[0] * 1e3 + (w[k] * 1e3 if k < n else 0.0))

    ctl.set_connect(int(robot.axes[0]), formula)
    ctl.enable()
    rec = ctl.record(["time", f"RPOS({int(robot.axes[0])})", *OUTPUTS], path=str(path))
    ctl.sleep(RECORD_S)
    rec.stop()
    faults = ctl.state().faults
    ctl.close()
    if faults:   # a faulted twin records a robot at rest, whose identification means nothing
        raise RuntimeError(f"the twin faulted during the recording: {faults}; {dict(ctl.connect_errors)}")


def modal_cases() -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "modal60.h5"
        t0 = time.perf_counter()
        twin_recording(path)
        record_wall = time.perf_counter() - t0
        result: dict[str, Any] = {}

        def identify() -> None:
            data, _units, period = read_recording(path)
            result["r"] = analyse_recording(data, period, list(OUTPUTS), "RPOS(0)", (4.0, 120.0), nperseg=2048,
                                            order=24, input_scale=1e-3)
            result["n"] = len(data["time"])

        t_first = time.perf_counter()
        identify()                                   # first call: imports sdypy and pyFRF
        first = time.perf_counter() - t_first
        times = best_of(identify)
    r = result["r"]
    t_exp = time.perf_counter()
    exp = run_twin_modal()
    exp_wall = time.perf_counter() - t_exp
    return {
        "modal_60s": {"identification_s": stats(times, higher_is_better=False), "first_call_s": first,
                      "samples": result["n"],
                      "recording_s": result["n"] / r.rate_hz, "twin_recording_wall_s": record_wall,
                      "lscf_hz": r.lscf.natural_hz.tolist(), "lscf_damping_ratio": r.lscf.damping_ratio.tolist(),
                      "peak_hz": r.peak.natural_hz.tolist(),
                      "note": "no drift: the drums' Coulomb friction sticks and the first mode reads high "
                              "(see hexaband.analysis.stiffness.twin)"},
        "twin_experiment": {"wall_s": exp_wall, "passes": exp.settings["passes"],
                            "records_s": exp.settings["passes"] * exp.settings["record_s_per_pass"],
                            "predicted_hz": exp.predicted.natural_hz[:1].tolist(),
                            "identified_hz": exp.identified.natural_hz[:1].tolist(),
                            "first_mode_error_percent": 100 * exp.first_mode_error()},
    }


def sweep_cases(robot) -> dict[str, Any]:
    """The accuracy map serially and on 2 worker processes (wall time; see the module docstring)."""
    load_before = os.getloadavg()
    serial_wall, serial_cpu, pool_warm, pool_cold = [], [], [], []
    reference = None
    identical = True
    for _ in range(2):
        t0, c0 = time.perf_counter(), time.process_time()
        reference = accuracy_map(robot, settle=1.0)
        serial_wall.append(time.perf_counter() - t0)
        serial_cpu.append(time.process_time() - c0)
        with ProcessExecutor(2) as pool:
            t0 = time.perf_counter()
            # a first small map of the same runs: the workers start, import hexaband and load its kernels
            accuracy_map(robot, poses=reference.poses[:2], settle=0.1, executor=pool)
            started = time.perf_counter() - t0
            t0 = time.perf_counter()
            result = accuracy_map(robot, settle=1.0, executor=pool)
            pool_warm.append(time.perf_counter() - t0)
            pool_cold.append(pool_warm[-1] + started)
        identical &= all(np.array_equal(a, b, equal_nan=True) for a, b in (
            (result.levels["full"].true_poses, reference.levels["full"].true_poses),
            (result.hysteresis.true_poses, reference.hysteresis.true_poses)))
    runs = 2 * len(reference.poses)
    return {"sweep_workers": {
        "runs": runs, "workers": 2, "cores_available": default_workers(),
        "serial_wall_s": min(serial_wall), "serial_cpu_s": min(serial_cpu),
        "pool_warm_wall_s": min(pool_warm), "pool_cold_wall_s": min(pool_cold),
        "speedup": min(serial_wall) / min(pool_warm), "speedup_cold": min(serial_wall) / min(pool_cold),
        "identical_results": identical, "load_average_1_5_15_before": list(load_before),
        "load_average_1_5_15_after": list(os.getloadavg()), "goal_speedup": 1.7}}


def main() -> None:
    t_start = time.perf_counter()
    robot = hexaband.load_robot()
    sweeps = sweep_cases(robot)            # needs every core: before pinning to one
    affinity = pin_one_core()
    out = {"benchmark": "hexaband analysis", "robot": robot.config.name, **workspace_cases(robot), **modal_cases(),
           **sweeps,
           "machine": machine_info(affinity),
           "settings": {"repeats": REPEATS, "timer": "time.perf_counter", "summary": "best / median / worst",
                        "threads": "NUMBA/OMP/OPENBLAS/MKL_NUM_THREADS=1 unless set"}}
    out["settings"]["total_runtime_s"] = time.perf_counter() - t_start
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
