"""Motion benchmark: planning time with the band-space check, and twin tracking of a fast circle per execution mode.

Run ``python benchmarks/motion.py``; it prints one JSON object to stdout (nothing else) and takes
about a minute. The robot is the packaged one; one core (as ``benchmarks/twin.py``).

What is measured (medians over ``TARGETS`` seeded reachable targets within ±30 mm and ±6° of home,
wall time of one call each):

``ptp``            ``plan_ptp`` home → target: ruckig (6 DOF, phase-synchronised), sampling at 1 kHz,
                   reachability, full band model, band speed/acceleration, motor speed/torque, band
                   forces by inverse dynamics at every sample.
``ptp_scaled``     the same with fast limits the bands cannot follow: the check, the bisection on the
                   time scaling and the re-plan that passes.
``path_segment``   ``plan_path`` through 5 waypoints with 5 mm blends (8 ruckig segments), per segment.
``curve``          ``plan_curve`` of a 30 mm circle.
``band_model``     the full band model over each PTP's samples, CPU time (``time.process_time``) per
                   sample: solved cold at every pose (``bands(poses)``) and along the trajectory, each
                   Newton started from the samples before (``bands(poses, along=True)``, what the
                   check uses); ``along_speedup`` is cold / along in the same run.

Baselines in the same run: ``ruckig_only`` — the same PTP planned and sampled without any check
(what the twin's ``move_to`` does), so ``check_overhead`` is what the band-space check costs;
``naive_check`` — the same samples checked one pose at a time in plain Python (full-model IK,
static forces and Jacobian per call), so ``vectorised_speedup`` is what batching buys.

Tracking: a 30 mm circle in the xy plane (``plan_curve`` at 0.3 m/s, 3 m/s², the band check passes),
run on the twin controller-side on the packaged robot (model feed-forward on) and, on a copy with
``model_feedforward = false`` (host-side streaming needs it, see ``execute``), controller-side and
host-side: the largest distance between the platform's true position and the planned one (mm),
the end-pose difference between the two modes, and the real-time factor.

Time-optimal motion (``time_optimal``; alone with ``--time-optimal``): the four paths of the default
robot from home at the default limits — a 20 mm circle and a 10° pivot rotation (``plan_curve``), five
waypoints with 5 mm blends (``plan_path``), a PTP of +60 mm x, +0.2 rad c (``plan_ptp``) — each
planned ``COST_REPEATS`` times (CPU time, median; ``planning_cost_share`` = cost / duration), checked
with the pose jerk, and run on the twin controller-side: the smallest band force during the run, any
fault, and the residual vibration in the ``SETTLE_S`` after the end (RMS of the accelerometer band-
passed around the platform's first mode, 0.6–1.6 × 31.4 Hz, and unfiltered). The reference is toppra
(seidel, ``TOPPRA_GRID`` points) solved in the same run on the same geometry with the planner's own
acceleration-level constraint rows (``timing.path_constraints``, no jerk): ``ratio_to_toppra``. With
``--before SRC`` the same four paths are planned and run by the hexaband in source tree SRC in a
subprocess (``before``), their durations compared with the same toppra times. ``now_shaped``: the
same time-optimal plans convolved with a ZV and a ZVD shaper at the twin's mode (``shape_plan``).
"""

from __future__ import annotations

import os
import sys

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402
from scipy.signal import butter, sosfiltfilt  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import json_ready, machine_info, pin_one_core  # noqa: E402

import hexaband  # noqa: E402
from hexaband.motion import (BandLimits, PoseLimits, check_motion, circle, execute, plan_curve, plan_path,  # noqa: E402
                             plan_ptp, pivot_rotation, shape_plan, shaper)
from hexaband.motion.ptp import ruckig_segment  # noqa: E402
from hexaband.robot import default_robot_path  # noqa: E402
from hexaband.robot.model import robot_from_dict  # noqa: E402
from hexaband.robot.reachability import static_band_forces  # noqa: E402

TARGETS = 30
REPEATS = 3                  # tracking runs per mode
FAST = PoseLimits(1.0, 30.0, 2000.0, 5.0, 100.0, 5000.0)
CIRCLE_RADIUS = 0.03         # m
CIRCLE_LIMITS = PoseLimits(0.3, 3.0, 60.0, 1.0, 10.0, 200.0)
TOPPRA_GRID = 2001           # grid points of the toppra reference


def targets(robot) -> np.ndarray:
    rng = np.random.default_rng(0)
    out = []
    while len(out) < TARGETS:
        t = robot.home_pose + rng.uniform(-1, 1, 6) * [0.03, 0.03, 0.03, 0.1, 0.1, 0.1]
        if robot.check(t).ok and plan_ptp(robot, robot.home_pose, t, on_violation="refuse").ok:
            out.append(t)
    return np.array(out)


def wall(fn: Callable[[], Any]) -> tuple[float, Any]:
    t0 = time.perf_counter()
    result = fn()
    return time.perf_counter() - t0, result


def summary(values: list[float], unit: str = "ms") -> dict[str, float]:
    v = np.asarray(values) * (1e3 if unit == "ms" else 1.0)
    return {"median": float(np.median(v)), "p90": float(np.percentile(v, 90)), "min": float(v.min()),
            "max": float(v.max()), "unit": unit}


def naive_check(robot, poses: np.ndarray, dt: float) -> None:
    """The baseline: per pose, full IK, band state, static forces and Jacobian, then differences."""
    tx = robot.transmission("full")
    lengths = []
    for pose in poses:
        state = tx.bands(pose)
        lengths.append(state.motor_length)
        static_band_forces(robot, pose, state.direction, state.joint)
        tx.jacobian(pose)
        robot.check(pose)
    m = np.array(lengths)
    np.diff(np.diff(m, axis=0), axis=0) / dt**2


def planning(robot) -> dict[str, Any]:
    home, dt = robot.home_pose, robot.config.controller.cycle_time
    goals = targets(robot)
    ptp_t, ruckig_t, naive_t, scaled_t, scales, samples = [], [], [], [], [], []
    cold_us, along_us = [], []
    full = robot.transmission("full")
    for g in goals:
        t, plan = wall(lambda: plan_ptp(robot, home, g))
        ptp_t.append(t)
        samples.append(len(plan.times))
        for along, out in ((False, cold_us), (True, along_us)):
            cpu = time.process_time()
            full.bands(plan.poses, along=along)
            out.append((time.process_time() - cpu) / len(plan.times) * 1e6)
        ruckig_t.append(wall(lambda: ruckig_segment(home, g, PoseLimits(), dt))[0])
        if len(naive_t) < 5:                      # slow: a few suffice
            naive_t.append(wall(lambda: naive_check(robot, plan.poses, dt))[0] + ruckig_t[-1])
        t, fast = wall(lambda: plan_ptp(robot, home, g, FAST))
        scaled_t.append(t)
        scales.append(fast.scale)
    path_t, segments = [], 8
    for g in goals[:10]:
        wp = np.array([home, home + (g - home) * [1, 0, 0, 0, 0, 0], g, home + (g - home) * [0, 1, 1, 1, 1, 1],
                       home])
        t, plan = wall(lambda: plan_path(robot, wp, blend=0.005))
        path_t.append(t / segments)
    curve_t = [wall(lambda: plan_curve(robot, circle(home, CIRCLE_RADIUS), CIRCLE_LIMITS))[0] for _ in range(10)]
    med = float(np.median(ptp_t))
    return {
        "ptp": {**summary(ptp_t), "samples_median": float(np.median(samples))},
        "ptp_scaled": {**summary(scaled_t), "scale_median": float(np.median(scales))},
        "path_segment": {**summary(path_t), "segments_per_path": segments},
        "curve": summary(curve_t),
        "band_model": {"cold_us_per_sample": summary(cold_us, "us"), "along_us_per_sample": summary(along_us, "us"),
                       "along_speedup": float(np.median(cold_us)) / float(np.median(along_us))},
        "baseline": {
            "ruckig_only": summary(ruckig_t),
            "check_overhead": med / float(np.median(ruckig_t)),
            "naive_check": summary(naive_t),
            "vectorised_speedup": float(np.median(naive_t)) / med,
        },
    }


def robot_without_feedforward():
    raw = tomllib.loads(default_robot_path().read_text(encoding="utf-8"))
    raw["controller"] = {"model_feedforward": False}
    return robot_from_dict(raw, "default, model_feedforward = false")


def tracking(robot, mode: str) -> dict[str, Any]:
    errors, ends, rtf, plan = [], [], [], None
    for _ in range(REPEATS):
        ctl = hexaband.connect("sim", robot=robot)
        ctl.enable()
        start = ctl.state().pose_command
        plan = plan_curve(robot, circle(start - [CIRCLE_RADIUS, 0, 0, 0, 0, 0], CIRCLE_RADIUS), CIRCLE_LIMITS)
        sim0, wall0 = ctl.time, time.perf_counter()
        done = execute(ctl, plan, mode, settle=0.2)
        rtf.append((ctl.time - sim0) / (time.perf_counter() - wall0))
        errors.append(done.max_tracking_error_m * 1e3)
        ends.append(done.final_pose)
        assert not ctl.faults
    peak = float(np.abs(plan.rates[:, :2]).max())
    return {"max_tracking_error_mm": float(np.median(errors)), "duration_s": plan.duration, "scale": plan.scale,
            "peak_axis_speed_mm_s": peak * 1e3, "realtime_factor_median": float(np.median(rtf)),
            "end_pose": np.median(ends, axis=0)}


# --- Time-optimal motion along the four paths -------------------------------------------------------

SETTLE_S = 0.5               # s recorded after each path's end for its residual vibration
MODE_HZ = 31.4               # the platform's first mode on the twin (docs/motion.md)
MODE_DAMPING = 0.12
COST_REPEATS = 5


def four_paths(robot) -> dict[str, Callable[[], Any]]:
    """The four paths of the time-optimal figures (default limits, default band limits, from home)."""
    home = np.asarray(robot.home_pose, dtype=float)
    waypoints = home + np.array([[0, 0, 0, 0, 0, 0], [0.03, 0, 0, 0, 0, 0], [0.03, 0.03, 0.01, 0.1, 0, 0],
                                 [0.0, 0.03, 0.02, 0.1, 0.05, 0], [-0.01, 0, 0, 0, 0, 0]])
    return {
        "circle": lambda: plan_curve(robot, circle(home - [0.02, 0, 0, 0, 0, 0], 0.02)),
        "pivot": lambda: plan_curve(robot, pivot_rotation(home, [0, 0, -0.10], [1, 0, 0], math.radians(10))),
        "path": lambda: plan_path(robot, waypoints, blend=0.005),
        "ptp": lambda: plan_ptp(robot, home, home + [0.06, 0, 0, 0, 0, 0.2]),
    }


def residual_after(robot, plan) -> dict[str, Any]:
    """Run a plan on a fresh twin (controller-side), recording the accelerometer and the band forces, and
    report the smallest band force during the run and the vibration in the SETTLE_S after the end."""
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    channels = ["time", "accel(x)", "accel(y)", "accel(z)"] + [f"band_force({i})" for i in range(1, 7)]
    recording = ctl.record(channels)
    error = ""
    try:
        execute(ctl, plan, "controller")
        ctl.sleep(SETTLE_S)
    except hexaband.HexabandError as exc:
        error = str(exc)[:120]
    recording.stop()
    faults = [str(f) for f in (ctl.state().faults or [])]
    ctl.close()
    d = recording.data
    t = d["time"] - d["time"][0]
    after = t > plan.duration + 0.002
    accel = np.stack([d[f"accel({c})"] for c in "xyz"], axis=1)
    # Around the platform's first mode (31.4 Hz on the twin), as tests/motion/test_vibration.py does.
    band = butter(2, [0.6 * MODE_HZ, 1.6 * MODE_HZ], btype="band", fs=1.0 / plan.cycle_time, output="sos")
    mode = sosfiltfilt(band, accel, axis=0)[after]
    rest = accel[after] - accel[after].mean(axis=0)
    forces = np.stack([d[f"band_force({i})"] for i in range(1, 7)], axis=1)
    return {"twin_min_band_force_N": float(forces.min()), "faults": faults, "error": error,
            "residual_mode_accel_rms_m_s2": float(np.sqrt(np.mean(np.sum(mode**2, axis=1)))),
            "residual_accel_rms_m_s2": float(np.sqrt(np.mean(np.sum(rest**2, axis=1))))}


def measure_paths(robot) -> dict[str, Any]:
    """Per path: duration, planning CPU cost (median of COST_REPEATS, ``time.process_time``), the check
    with pose jerk, and the twin run (``residual_after``). Uses only the planners' public API, so the
    same function measures an older tree (``--paths-only``)."""
    out = {}
    for name, make in four_paths(robot).items():
        make()                                           # warm (first-call allocations)
        costs = []
        for _ in range(COST_REPEATS):
            t0 = time.process_time()
            plan = make()
            costs.append(time.process_time() - t0)
        verdict = check_motion(robot, plan.times, plan.poses, plan.rates, plan.accelerations, PoseLimits(),
                               BandLimits.from_robot(robot))
        cost = float(np.median(costs))
        out[name] = {"duration_s": plan.duration, "scale": plan.scale, "check_ok": bool(verdict.ok),
                     "planning_cpu_ms": cost * 1e3, "planning_cost_share": cost / plan.duration,
                     **residual_after(robot, plan)}
    return out


def toppra_times(robot) -> dict[str, float]:
    """The acceleration-level optimum of each path by toppra (seidel, the same grid), its constraints
    the planner's own rows (``timing.path_constraints``: pose and band accelerations, tensions with
    inertial and velocity terms, motor torques; pose, band and motor speed caps — no jerk)."""
    import toppra
    from toppra.constraint import DiscretizationType, LinearConstraint

    from hexaband.motion.pathplan import _metric
    from hexaband.motion.paths import blended, line
    from hexaband.motion.timing import path_constraints

    home = np.asarray(robot.home_pose, dtype=float)
    waypoints = home + np.array([[0, 0, 0, 0, 0, 0], [0.03, 0, 0, 0, 0, 0], [0.03, 0.03, 0.01, 0.1, 0, 0],
                                 [0.0, 0.03, 0.02, 0.1, 0.05, 0], [-0.01, 0, 0, 0, 0, 0]])
    curves = {"circle": circle(home - [0.02, 0, 0, 0, 0, 0], 0.02),
              "pivot": pivot_rotation(home, [0, 0, -0.10], [1, 0, 0], math.radians(10)),
              "path": blended(waypoints, 0.005, _metric(robot))[0],
              "ptp": line(home, home + [0.06, 0, 0, 0, 0, 0.2])}
    out = {}
    for name, curve in curves.items():
        c = path_constraints(robot, curve, PoseLimits(), BandLimits.from_robot(robot), grid=TOPPRA_GRID)

        class Rows(LinearConstraint):
            def __init__(self) -> None:
                super().__init__()
                self.discretization_type = DiscretizationType.Collocation

            def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
                k = c.a.shape[1]
                F = np.broadcast_to(np.vstack([np.eye(k), -np.eye(k)]), (len(c.u), 2 * k, k))
                return (c.a, c.b, np.zeros_like(c.a), F, np.hstack([c.hi, -c.lo]), None,
                        np.stack([np.zeros_like(c.cap), c.cap], axis=1))

        algorithm = toppra.algorithm.TOPPRA([Rows()], toppra.SplineInterpolator(c.u, curve.at(c.u)),
                                            gridpoints=c.u, solver_wrapper="seidel")
        sd = algorithm.compute_parameterization(0, 0)[1]
        out[name] = float(np.sum(2 * (c.u[1] - c.u[0]) / (sd[1:] + sd[:-1])))
    return out


def time_optimal(robot, before: str | None) -> dict[str, Any]:
    """The four paths now, against toppra in the same run, and (``before``: a source tree) the same
    paths planned by that tree in a subprocess."""
    now = measure_paths(robot)
    reference = toppra_times(robot)
    for name, row in now.items():
        row["toppra_s"] = reference[name]
        row["ratio_to_toppra"] = row["duration_s"] / reference[name]
    shaped = {}
    for name, make in four_paths(robot).items():
        # The time-optimal plan convolved with a ZV / ZVD shaper at the twin's mode (shape_plan).
        for kind in ("zv", "zvd"):
            plan = shape_plan(robot, make(), *shaper(kind, MODE_HZ, MODE_DAMPING))
            shaped[f"{name}_{kind}"] = {"duration_s": plan.duration, "check_ok": bool(plan.ok),
                                        "ratio_to_toppra": plan.duration / reference[name],
                                        **residual_after(robot, plan)}
    out: dict[str, Any] = {"now": now, "now_shaped": shaped, "toppra_grid": TOPPRA_GRID}
    if before:
        env = {**os.environ, "PYTHONPATH": before}
        done = subprocess.run([sys.executable, __file__, "--paths-only"], env=env, capture_output=True, text=True,
                              check=True)
        then = json.loads(done.stdout)
        for name, row in then.items():
            row["ratio_to_toppra"] = row["duration_s"] / reference[name]
        out["before"] = then
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description="hexaband motion benchmark (JSON on stdout)")
    parser.add_argument("--time-optimal", action="store_true", help="only the four paths against toppra")
    parser.add_argument("--before", metavar="SRC", help="also plan the four paths with the hexaband in SRC")
    parser.add_argument("--paths-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    t_start = time.perf_counter()
    affinity = pin_one_core()
    robot = hexaband.load_robot()
    if args.paths_only:                      # the subprocess of --before: this tree's plans alone
        print(json.dumps(json_ready(measure_paths(robot)), allow_nan=False))
        return
    if args.time_optimal:
        out = {"benchmark": "hexaband time-optimal motion along four paths", "robot": robot.config.name,
               "time_optimal": time_optimal(robot, args.before), "machine": machine_info(affinity),
               "settings": {"cost_repeats": COST_REPEATS, "settle_s": SETTLE_S, "timer": "time.process_time",
                            "total_runtime_s": time.perf_counter() - t_start}}
        print(json.dumps(json_ready(out), indent=2, allow_nan=False))
        return
    no_ff = robot_without_feedforward()
    plan_ptp(robot, robot.home_pose, robot.home_pose + [0.01, 0, 0, 0, 0, 0])        # warm-up
    tracking(robot, "controller")
    plans = planning(robot)
    runs = {"controller_side_model_feedforward": tracking(robot, "controller"),
            "controller_side": tracking(no_ff, "controller"),
            "host_side": tracking(no_ff, "host")}
    gap = runs["controller_side"]["end_pose"] - runs["host_side"]["end_pose"]
    for run in runs.values():
        run.pop("end_pose")
    out = {
        "benchmark": "hexaband motion planning and execution",
        "robot": robot.config.name,
        "planning_wall": plans,
        "tracking_fast_circle": {
            **runs,
            "end_pose_difference_controller_vs_host": {"position_um": float(np.linalg.norm(gap[:3]) * 1e6),
                                                       "angle_urad": float(np.abs(gap[3:]).max() * 1e6)},
            "circle": {"radius_mm": CIRCLE_RADIUS * 1e3, "limits_mm_deg": CIRCLE_LIMITS.user_units()},
        },
        "machine": machine_info(affinity),
        "settings": {"targets": TARGETS, "tracking_repeats": REPEATS, "fast_limits_mm_deg": FAST.user_units(),
                     "timer": "time.perf_counter", "threads": "NUMBA/OMP/OPENBLAS/MKL_NUM_THREADS=1 unless set"},
    }
    out["time_optimal"] = time_optimal(robot, args.before)
    out["settings"]["total_runtime_s"] = time.perf_counter() - t_start
    print(json.dumps(json_ready(out), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
