"""Digital-twin benchmark: real-time factor of ``hexaband.connect("sim")`` on one core.

Run ``python benchmarks/twin.py``; it prints one JSON object to stdout (nothing else) and takes
well under two minutes. The twin is the packaged robot: 6 motors, 20 kHz servo, 1 kHz cycle.

What is measured, each over ``REPEATS`` repeats on a fresh, enabled controller (best = highest
real-time factor, worst = lowest):

``idle``              ``sleep(IDLE_S)`` after enable: servo loops, plant and feedback, no motion.
``ptp``               ``move_to`` x +40 mm, a +10° and back (ruckig planning included), to rest.
``ptp_again``         the same two moves once more on the same controller, which runs the plans it
                      checked the first time (``sim.plan_cache``): the cycles and the per-move Python alone.
``circle``            ``move_along`` of the demo's 35 mm circle in the xy plane around home
                      (``plan_curve``, 80 mm/s, jerk-limited from and to rest); the path is built and the circle's
                      start reached outside the timing.
``ptp_recording``     the ``ptp`` case with the demo's 28 channels recorded every cycle in memory.
``ptp_recording_hdf5``  the same into an HDF5 file (written and flushed every 1000 samples, and at the end).

real-time factor = simulated seconds / CPU seconds (``time.process_time``) of the timed call(s).

``kernel``: the cycle engine alone (``engine.run_cycles`` in chunks of 100 cycles, CPU time, the
three configurations timed in turn over ``KERNEL_ROUNDS`` rounds, best of each) on an enabled twin at
rest at 20 kHz and 40 kHz servo, and during the PTP moves at 20 kHz: per servo tick = (cost at 40 kHz − cost at 20 kHz) / 20 ticks, fixed per controller cycle =
cost at 20 kHz − 20 ticks; against the goals (0.4 µs per tick, 2 µs fixed) and the same-run
baseline below.

``baseline``: the cost of one plain-Python call of ``robot.transmission("full").motor_lengths(pose)``
(one pose (6,), the transmission object built in the call, as written) per 1 ms cycle — what a naive
host-side loop would pay each cycle for inverse kinematics alone — and how many such calls fit into
the twin's CPU time per simulated cycle. Also the same call on a pre-built transmission.
"""

from __future__ import annotations

from common import json_ready, machine_info, pin_one_core, stats  # sets the thread variables first

import gc  # noqa: E402
import json  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402

import hexaband  # noqa: E402
from hexaband.cli.demo_session import CIRCLE_RADIUS, CIRCLE_SPEED, circle_path, demo_channels  # noqa: E402

REPEATS = 5
IDLE_S = 2.0                 # s simulated per idle repeat
PTP_OFFSET = np.array([0.04, 0.0, 0.0, np.radians(10.0), 0.0, 0.0])   # m, rad from home
N_BASELINE = 3000            # single IK calls timed


def fresh_controller():
    """An enabled, homed twin of the packaged robot."""
    ctl = hexaband.connect("sim")
    ctl.enable()
    ctl.home()
    return ctl


def timed(ctl, run: Callable[[], None]) -> tuple[float, float]:
    """(simulated s, CPU s) of ``run()`` on ``ctl``."""
    gc.collect()
    sim0, cpu0 = ctl.time, time.process_time()
    run()
    return ctl.time - sim0, time.process_time() - cpu0


def ptp(ctl) -> None:
    home = ctl.robot.home_pose
    ctl.move_to(home + PTP_OFFSET)
    ctl.wait()
    ctl.move_to(home)
    ctl.wait()


def case_idle(ctl) -> tuple[float, float]:
    return timed(ctl, lambda: ctl.sleep(IDLE_S))


def case_ptp(ctl) -> tuple[float, float]:
    return timed(ctl, lambda: ptp(ctl))


def case_ptp_again(ctl) -> tuple[float, float]:
    ptp(ctl)
    return timed(ctl, lambda: ptp(ctl))


def case_circle(ctl) -> tuple[float, float]:
    path = circle_path(ctl.robot, ctl.cycle_time)
    ctl.move_to(path[0])
    ctl.wait()

    def run() -> None:
        ctl.move_along(path)
        ctl.wait()

    result = timed(ctl, run)
    ctl.move_to(ctl.robot.home_pose)
    ctl.wait()
    return result


def case_recording(ctl, hdf5: bool) -> tuple[float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.h5" if hdf5 else None
        channels = demo_channels(ctl.robot.axes)

        def run() -> None:
            recording = ctl.record(channels, path=path)
            ptp(ctl)
            recording.stop()

        return timed(ctl, run)


CASES: dict[str, Callable] = {
    "idle": case_idle,
    "ptp": case_ptp,
    "ptp_again": case_ptp_again,
    "circle": case_circle,
    "ptp_recording": lambda ctl: case_recording(ctl, hdf5=False),
    "ptp_recording_hdf5": lambda ctl: case_recording(ctl, hdf5=True),
}


def baseline(robot) -> dict[str, Any]:
    """Single-pose full-model IK calls along the circle, µs per call."""
    path = circle_path(robot, 1e-3)
    poses = [path[k % len(path)].copy() for k in range(N_BASELINE)]
    tx = robot.transmission("full")
    for pose in poses[:50]:
        robot.transmission("full").motor_lengths(pose)

    def per_call(fn: Callable[[np.ndarray], Any]) -> np.ndarray:
        out = np.empty(N_BASELINE)
        for k, pose in enumerate(poses):
            t0 = time.perf_counter()
            fn(pose)
            out[k] = time.perf_counter() - t0
        return out * 1e6

    as_written = per_call(lambda pose: robot.transmission("full").motor_lengths(pose))
    prebuilt = per_call(tx.motor_lengths)

    def summary(us: np.ndarray) -> dict[str, float]:
        return {"median": float(np.median(us)), "p99": float(np.percentile(us, 99)), "min": float(us.min()),
                "max": float(us.max())}

    return {"call": 'robot.transmission("full").motor_lengths(pose), pose (6,)', "unit": "us", "n": N_BASELINE,
            "as_written": summary(as_written), "prebuilt_transmission": summary(prebuilt)}


KERNEL_CYCLES = 2000         # cycles per kernel timing
KERNEL_ROUNDS = 20           # rounds of the three kernel configurations in turn
TICK_GOAL_US, CYCLE_GOAL_US = 0.4, 2.0


def kernel_us_per_cycle(ctl, cycles: int, moving: bool) -> float:
    """CPU µs per controller cycle of ``engine.run_cycles`` alone, at rest or through PTP moves."""
    from hexaband.sim import engine as E

    home = ctl.robot.home_pose
    done, spent, k = 0, 0.0, 0
    while done < cycles:
        if moving and not ctl.moving:
            ctl.move_to(home + PTP_OFFSET if k % 2 == 0 else home)
            k += 1
        t0 = time.process_time()
        done += E.run_cycles(100, False, False, ctl.axr, ctl.axi, ctl.tables, ctl.mot, ctl.glob, ctl.theta,
                             ctl.theta_dot, ctl.brake, ctl.body, ctl.machine.geo, ctl.pose_axes, ctl.machine.record,
                             ctl._work, ctl.sensors, ctl.dc_spec, ctl.dc_buf, ctl.belief.geo, ctl.belief.record)
        spent += time.process_time() - t0
    return spent / done * 1e6


def kernel_costs() -> dict[str, Any]:
    """Per-tick and fixed per-cycle cost of the cycle engine, µs: the three configurations measured in
    turn, KERNEL_ROUNDS rounds, best of each (this machine's speed drifts from minute to minute, so a
    difference of figures taken minutes apart would measure the drift)."""
    configs = {"rest_20k": (20000.0, False), "rest_40k": (40000.0, False), "ptp_20k": (20000.0, True)}
    controllers = {}
    for key, (rate, moving) in configs.items():
        ctl = hexaband.connect("sim", servo_rate=rate)
        ctl.enable()
        ctl.home()
        kernel_us_per_cycle(ctl, 200, moving)
        controllers[key] = ctl
    best = {key: float("inf") for key in configs}
    for _ in range(KERNEL_ROUNDS):
        for key, (_, moving) in configs.items():
            best[key] = min(best[key], kernel_us_per_cycle(controllers[key], KERNEL_CYCLES // 4, moving))
    for ctl in controllers.values():
        ctl.close()
    tick = (best["rest_40k"] - best["rest_20k"]) / 20.0
    fixed = best["rest_20k"] - 20.0 * tick
    return {"unit": "us CPU", "cycle_us_at_rest_20khz": best["rest_20k"], "cycle_us_at_rest_40khz": best["rest_40k"],
            "cycle_us_moving_20khz": best["ptp_20k"], "per_servo_tick_us": tick, "fixed_per_cycle_us": fixed,
            "moving_extra_per_cycle_us": best["ptp_20k"] - best["rest_20k"],
            "per_servo_tick_over_goal": tick / TICK_GOAL_US, "fixed_per_cycle_over_goal": fixed / CYCLE_GOAL_US,
            "goals_us": {"per_servo_tick": TICK_GOAL_US, "fixed_per_cycle": CYCLE_GOAL_US}}


def main() -> None:
    t_start = time.perf_counter()
    affinity = pin_one_core()
    # Warm-up: load the cached numba kernels and touch every path once (not timed).
    ctl = fresh_controller()
    for case in CASES.values():
        case(ctl)
    ctl.close()
    warmup_s = time.perf_counter() - t_start

    runs: dict[str, list[tuple[float, float]]] = {name: [] for name in CASES}
    for _ in range(REPEATS):
        for name, case in CASES.items():
            ctl = fresh_controller()
            runs[name].append(case(ctl))
            ctl.close()
    robot = ctl.robot
    kernel = kernel_costs()
    base = baseline(robot)
    kernel["per_servo_tick_over_ik_call"] = kernel["per_servo_tick_us"] / base["prebuilt_transmission"]["median"]
    kernel["fixed_per_cycle_over_ik_call"] = kernel["fixed_per_cycle_us"] / base["prebuilt_transmission"]["median"]
    ik_us = base["as_written"]["median"]
    ik_pre_us = base["prebuilt_transmission"]["median"]
    cycle_s = ctl.cycle_time

    results: dict[str, Any] = {}
    for name, samples in runs.items():
        rtf = [sim / cpu for sim, cpu in samples]
        per_cycle_us = [cpu / (sim / cycle_s) * 1e6 for sim, cpu in samples]
        med_cycle = float(np.median(per_cycle_us))
        results[name] = {
            "realtime_factor": stats(rtf),
            "cpu_us_per_cycle": stats(per_cycle_us, higher_is_better=False),
            "cpu_us_per_servo_tick_median": med_cycle / (ctl.servo_rate * cycle_s),
            "simulated_s_per_repeat": float(np.median([s for s, _ in samples])),
            "ik_calls_per_twin_cycle_median": med_cycle / ik_us,
            "ik_calls_prebuilt_per_twin_cycle_median": med_cycle / ik_pre_us,
        }
    out = {
        "benchmark": "hexaband digital twin",
        "robot": robot.config.name,
        "twin": {"motors": 6, "servo_rate_hz": ctl.servo_rate, "cycle_s": cycle_s,
                 "servo_ticks_per_cycle": int(round(ctl.servo_rate * cycle_s))},
        "cases": results,
        "kernel": kernel,
        "baseline": {
            **base,
            "what": ("one plain-Python call per 1 ms cycle of the full band-model IK, what a naive host-side "
                     "loop pays per cycle for IK alone; ik_calls_per_twin_cycle = the twin's wall time per "
                     "simulated cycle / one such call"),
            "ik_only_loop_realtime_factor_bound": cycle_s / (ik_us * 1e-6),
            "ik_call_fraction_of_cycle": ik_us * 1e-6 / cycle_s,
        },
        "machine": machine_info(affinity),
        "settings": {"repeats": REPEATS, "kernel_rounds": KERNEL_ROUNDS, "idle_s": IDLE_S, "ptp_offset_mm_deg": [40.0, 0, 0, 10.0, 0, 0],
                     "circle_radius_mm": CIRCLE_RADIUS * 1e3, "circle_peak_axis_speed_mm_s": CIRCLE_SPEED * 1e3,
                     "timer": "time.process_time (cases and kernel), time.perf_counter (baseline calls)", "summary": "best = highest real-time factor / lowest time",
                     "warmup_s": warmup_s, "threads": "NUMBA/OMP/OPENBLAS/MKL_NUM_THREADS=1 unless set"},
    }
    out["settings"]["total_runtime_s"] = time.perf_counter() - t_start
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
