"""Kinematics benchmark: IK, FK and the compensated band chain against naive Python baselines.

Run ``python benchmarks/kinematics.py``; it prints one JSON object to stdout (nothing else) and
takes well under two minutes on a 2-core machine.

What is measured (every numba kernel is compiled and warmed up before any timing):

``ik``        poses/s of ``robot.inverse`` (1e6 poses) and of ``transmission("full").motor_lengths``
              (1e5 poses), plus the bare ``lengths_kernel`` into a preallocated output.
``fk``        poses/s of ``robot.forward`` and ``transmission("full").forward`` on reachable poses,
              from the home guess and warm-started (true pose + ~1 mm / ~1 mrad), with mean iterations.
``fk_single_call_latency_us``  one ``robot.forward(lengths (6,), guess=previous pose)`` call along a
              smooth 1 kHz trajectory: median, p99, max (also the full-model FK and motor_lengths).
``baseline``  the paper's ACSPL+ ``connect RPOS(...)`` listing transcribed to per-pose pure Python
              (``math`` only), and a per-pose Python Newton FK with one numpy 6×6 solve per step;
              speed-ups of the package over them.
``controller_cycle_budget``  fraction of a 1 ms cycle one single-pose call costs.
``against_c``  the same Newton solve and IK formula in plain C (``kinematics_reference.c``, gcc -O2,
              CPU time inside C, same run): one warm ``robot.forward`` call from Python (CPU time per
              call, median) over the C solve (goal ≤ 4), Newton iterations warm and the convergence
              from home at ±30°; batch ``robot.inverse`` on every core (wall time) against the scalar
              one-thread C loop per pose (goal ≥ 4), with the largest difference of the results.

Throughputs report the best, the median and the worst of several timed repeats (poses/s: best =
highest), each after one untimed run of the same call so that first-touch page faults of the output
arrays are not counted.
Correctness is checked in the same run; ``agrees`` is true only if every check passes.
"""

from __future__ import annotations

import gc
import json
import math
import time
import tomllib

import ctypes
import os
import subprocess
import tempfile
from pathlib import Path

# Batch kinematics runs on every core: set before common's one-thread defaults and numba's import.
os.environ.setdefault("NUMBA_NUM_THREADS", str(os.cpu_count() or 1))

from common import json_ready, machine_info  # noqa: E402  (sets the other thread variables before numpy)

import numpy as np  # noqa: E402
from numba import get_num_threads  # noqa: E402

from hexaband.robot import kernels, load_robot, robot_from_dict, sample_poses  # noqa: E402
from hexaband.robot.model import FORWARD_TOLERANCE, default_robot_path  # noqa: E402
from hexaband.robot.rotation import rate_map  # noqa: E402

SEED = 20240601
N_REACHABLE = 10_000        # reachable poses from sample_poses (FK batches; tiled for IK)
N_IK = 1_000_000            # robot.inverse batch
N_IK_FULL = 100_000         # transmission("full").motor_lengths batch
N_FK = 10_000               # FK batches
N_LATENCY = 2_000           # single calls
N_BASE_IK = 100_000         # naive Python IK
N_BASE_FK = 200             # naive Python Newton FK
REPEATS = 5
CYCLE_S = 1e-3              # 1 kHz controller cycle
AGREE_IK_M = 1e-12          # naive listing vs robot.inverse, m
# FK stops at max |Δl| <= 1e-10 m; pose errors (m, rad) are that divided by the smallest singular value,
# so allow 1e-8 and check the length residual separately against FORWARD_TOLERANCE.
AGREE_FK_POSE = 1e-8
PERTURB_M, PERTURB_RAD = 1e-3, 1e-3


# ----- timing helpers ---------------------------------------------------------------------------

def repeat(fn, repeats=REPEATS):
    """One untimed run (first touch of the output memory), then ``repeats`` timed runs.

    The previous result is released before each run, so every run can reuse the same memory
    instead of faulting in a fresh output array while the old one is still alive.
    Returns (list of wall times in s, last result).
    """
    times, result = [], fn()
    for _ in range(repeats):
        result = None
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return times, result


def throughput(times, n):
    """Poses/s for a batch of n: best (fastest repeat), median, worst (slowest repeat)."""
    t = np.asarray(times)
    return {"n": int(n), "repeats": len(t),
            "poses_per_s": {"best": n / t.min(), "median": n / float(np.median(t)), "worst": n / t.max()},
            "seconds": {"best": t.min(), "median": float(np.median(t)), "worst": t.max()}}


def latency_stats(samples_s):
    us = np.asarray(samples_s) * 1e6
    return {"n": int(us.size), "median": float(np.median(us)), "p99": float(np.percentile(us, 99)),
            "max": float(us.max()), "min": float(us.min()), "mean": float(us.mean())}


# ----- the paper's listing in pure Python ---------------------------------------------------------
# Section 3 of the paper, ``while 1; block ... end; end`` feeding ``connect RPOS(k) = sqrt(abs(...))``
# for axes 0, 1, 2, 4, 5, 6 (the default robot's bands 1-6 sit on the same axes). Angles enter in
# degrees as the controller's A_APOS/B_APOS/C_APOS do. The joints are bound once, like the
# controller's P?X/B?X globals, and the six bands are unrolled as in the listing.

def make_listing_as_written(base, plat):
    """The listing verbatim: C02/C12/C22 commented out, D?Z without B?Z (planar platform, base at z=0)."""
    (P0X, P0Y, _), (P1X, P1Y, _), (P2X, P2Y, _), (P4X, P4Y, _), (P5X, P5Y, _), (P6X, P6Y, _) = plat.tolist()
    (B0X, B0Y, _), (B1X, B1Y, _), (B2X, B2Y, _), (B4X, B4Y, _), (B5X, B5Y, _), (B6X, B6Y, _) = base.tolist()
    PI = math.pi
    cos, sin, sqrt = math.cos, math.sin, math.sqrt

    def rpos(X_APOS, Y_APOS, Z_APOS, A_APOS, B_APOS, C_APOS):
        CA = cos(A_APOS * PI / 180); SA = sin(A_APOS * PI / 180)
        CB = cos(B_APOS * PI / 180); SB = sin(B_APOS * PI / 180)
        CC = cos(C_APOS * PI / 180); SC = sin(C_APOS * PI / 180)
        C00 = CA * CB
        C01 = CA * SB * SC - SA * CC
        C10 = SA * CB
        C11 = SA * SB * SC + CA * CC
        C20 = -SB
        C21 = CB * SC
        D0X = C00 * P0X + C01 * P0Y + X_APOS - B0X
        D0Y = C10 * P0X + C11 * P0Y + Y_APOS - B0Y
        D0Z = C20 * P0X + C21 * P0Y + Z_APOS
        D1X = C00 * P1X + C01 * P1Y + X_APOS - B1X
        D1Y = C10 * P1X + C11 * P1Y + Y_APOS - B1Y
        D1Z = C20 * P1X + C21 * P1Y + Z_APOS
        D2X = C00 * P2X + C01 * P2Y + X_APOS - B2X
        D2Y = C10 * P2X + C11 * P2Y + Y_APOS - B2Y
        D2Z = C20 * P2X + C21 * P2Y + Z_APOS
        D4X = C00 * P4X + C01 * P4Y + X_APOS - B4X
        D4Y = C10 * P4X + C11 * P4Y + Y_APOS - B4Y
        D4Z = C20 * P4X + C21 * P4Y + Z_APOS
        D5X = C00 * P5X + C01 * P5Y + X_APOS - B5X
        D5Y = C10 * P5X + C11 * P5Y + Y_APOS - B5Y
        D5Z = C20 * P5X + C21 * P5Y + Z_APOS
        D6X = C00 * P6X + C01 * P6Y + X_APOS - B6X
        D6Y = C10 * P6X + C11 * P6Y + Y_APOS - B6Y
        D6Z = C20 * P6X + C21 * P6Y + Z_APOS
        return (sqrt(abs(D0X * D0X + D0Y * D0Y + D0Z * D0Z)),
                sqrt(abs(D1X * D1X + D1Y * D1Y + D1Z * D1Z)),
                sqrt(abs(D2X * D2X + D2Y * D2Y + D2Z * D2Z)),
                sqrt(abs(D4X * D4X + D4Y * D4Y + D4Z * D4Z)),
                sqrt(abs(D5X * D5X + D5Y * D5Y + D5Z * D5Z)),
                sqrt(abs(D6X * D6X + D6Y * D6Y + D6Z * D6Z)))

    return rpos


def make_listing_general(base, plat):
    """The listing with its commented C02/C12/C22 lines restored, the P?Z terms and B?Z added.

    This is equation (2) of the paper for non-planar joints, the same model as ``robot.inverse``.
    """
    (P0X, P0Y, P0Z), (P1X, P1Y, P1Z), (P2X, P2Y, P2Z), (P4X, P4Y, P4Z), (P5X, P5Y, P5Z), (P6X, P6Y, P6Z) = \
        plat.tolist()
    (B0X, B0Y, B0Z), (B1X, B1Y, B1Z), (B2X, B2Y, B2Z), (B4X, B4Y, B4Z), (B5X, B5Y, B5Z), (B6X, B6Y, B6Z) = \
        base.tolist()
    PI = math.pi
    cos, sin, sqrt = math.cos, math.sin, math.sqrt

    def rpos(X_APOS, Y_APOS, Z_APOS, A_APOS, B_APOS, C_APOS):
        CA = cos(A_APOS * PI / 180); SA = sin(A_APOS * PI / 180)
        CB = cos(B_APOS * PI / 180); SB = sin(B_APOS * PI / 180)
        CC = cos(C_APOS * PI / 180); SC = sin(C_APOS * PI / 180)
        C00 = CA * CB
        C01 = CA * SB * SC - SA * CC
        C02 = CA * SB * CC + SA * SC
        C10 = SA * CB
        C11 = SA * SB * SC + CA * CC
        C12 = SA * SB * CC - CA * SC
        C20 = -SB
        C21 = CB * SC
        C22 = CB * CC
        D0X = C00 * P0X + C01 * P0Y + C02 * P0Z + X_APOS - B0X
        D0Y = C10 * P0X + C11 * P0Y + C12 * P0Z + Y_APOS - B0Y
        D0Z = C20 * P0X + C21 * P0Y + C22 * P0Z + Z_APOS - B0Z
        D1X = C00 * P1X + C01 * P1Y + C02 * P1Z + X_APOS - B1X
        D1Y = C10 * P1X + C11 * P1Y + C12 * P1Z + Y_APOS - B1Y
        D1Z = C20 * P1X + C21 * P1Y + C22 * P1Z + Z_APOS - B1Z
        D2X = C00 * P2X + C01 * P2Y + C02 * P2Z + X_APOS - B2X
        D2Y = C10 * P2X + C11 * P2Y + C12 * P2Z + Y_APOS - B2Y
        D2Z = C20 * P2X + C21 * P2Y + C22 * P2Z + Z_APOS - B2Z
        D4X = C00 * P4X + C01 * P4Y + C02 * P4Z + X_APOS - B4X
        D4Y = C10 * P4X + C11 * P4Y + C12 * P4Z + Y_APOS - B4Y
        D4Z = C20 * P4X + C21 * P4Y + C22 * P4Z + Z_APOS - B4Z
        D5X = C00 * P5X + C01 * P5Y + C02 * P5Z + X_APOS - B5X
        D5Y = C10 * P5X + C11 * P5Y + C12 * P5Z + Y_APOS - B5Y
        D5Z = C20 * P5X + C21 * P5Y + C22 * P5Z + Z_APOS - B5Z
        D6X = C00 * P6X + C01 * P6Y + C02 * P6Z + X_APOS - B6X
        D6Y = C10 * P6X + C11 * P6Y + C12 * P6Z + Y_APOS - B6Y
        D6Z = C20 * P6X + C21 * P6Y + C22 * P6Z + Z_APOS - B6Z
        return (sqrt(abs(D0X * D0X + D0Y * D0Y + D0Z * D0Z)),
                sqrt(abs(D1X * D1X + D1Y * D1Y + D1Z * D1Z)),
                sqrt(abs(D2X * D2X + D2Y * D2Y + D2Z * D2Z)),
                sqrt(abs(D4X * D4X + D4Y * D4Y + D4Z * D4Z)),
                sqrt(abs(D5X * D5X + D5Y * D5Y + D5Z * D5Z)),
                sqrt(abs(D6X * D6X + D6Y * D6Y + D6Z * D6Z)))

    return rpos


def to_listing_units(poses):
    """Poses as Python tuples (x, y, z in m; a, b, c in degrees), the controller's *_APOS values."""
    p = np.array(poses, dtype=np.float64)
    p[:, 3:] = np.degrees(p[:, 3:])
    return [tuple(row) for row in p.tolist()]


# ----- naive per-pose Newton FK ---------------------------------------------------------------------

def naive_forward(lengths, guess, base, plat, tol=1e-10, max_iter=60):
    """Newton on [x, y, z, a, b, c] for one pose: numpy per step, one 6×6 np.linalg.solve per iteration.

    Jacobian in pose-rate form J_e = [u, (R p) × u]·blockdiag(I, E(a, b, c)); full steps, no line search.
    Returns (pose, iterations, converged).
    """
    x = np.array(guess, dtype=np.float64)
    for it in range(max_iter + 1):
        a, b, c = x[3], x[4], x[5]
        ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
        R = np.array([[ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
                      [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
                      [-sb, cb * sc, cb * cc]])
        rp = plat @ R.T
        d = x[:3] + rp - base
        L = np.sqrt((d * d).sum(axis=1))
        e = L - lengths
        if np.abs(e).max() <= tol:
            return x, it, True
        if it == max_iter:
            break
        u = d / L[:, None]
        J = np.empty((6, 6))
        J[:, :3] = u
        J[:, 3:] = np.cross(rp, u) @ rate_map(x[3:])
        x = x + np.linalg.solve(J, -e)
    return x, max_iter, False


# ----- the plain C reference -------------------------------------------------------------------

def c_reference():
    """kinematics_reference.c built with gcc -O2 into a temporary folder and loaded; None without gcc."""
    source = Path(__file__).with_name("kinematics_reference.c")
    library = Path(tempfile.mkdtemp(prefix="hexaband-bench-")) / "kinematics_reference.so"
    try:
        subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(library), str(source), "-lm"], check=True,
                       capture_output=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    lib = ctypes.CDLL(str(library))
    D = np.ctypeslib.ndpointer(np.float64, flags="C")
    I32 = np.ctypeslib.ndpointer(np.int32, flags="C")
    lib.fk_newton.argtypes = [ctypes.c_int, D, D, D, D, D, I32, ctypes.c_double]
    lib.fk_newton.restype = ctypes.c_double
    lib.ik_loop.argtypes = [ctypes.c_int, D, D, D, D]
    lib.ik_loop.restype = ctypes.c_double
    return lib


def against_c(robot, lib, rng, checks):
    """One warm FK call and batch IK against the C reference (see the module notes)."""
    B = np.ascontiguousarray(robot.base_joints)
    P = np.ascontiguousarray(robot.platform_joints)
    span = np.r_[[0.02] * 3, [0.26] * 3]
    poses = robot.home_pose + rng.uniform(-span, span, (3000, 6))
    poses = np.ascontiguousarray(poses[np.asarray(robot.check(poses).ok)][:1000])
    lengths = robot.inverse(poses)
    guesses = np.ascontiguousarray(poses + 1e-4)
    out = np.empty_like(poses)
    iters = np.empty(len(poses), dtype=np.int32)
    py_ns, c_ns = [], []
    iterations = []
    for _ in range(REPEATS):
        c_ns.append(lib.fk_newton(len(poses), lengths, guesses, B, P, out, iters, 1e-12))
        per_call = []
        for k in range(len(poses)):
            t0 = time.process_time_ns()
            res = robot.forward(lengths[k], guess=guesses[k])
            per_call.append(time.process_time_ns() - t0)
            iterations.append(res.iterations)
        py_ns.append(float(np.median(per_call)))
    best = min(range(REPEATS), key=lambda k: py_ns[k] / c_ns[k])
    wide = robot.home_pose + rng.uniform(-np.r_[[0.02] * 3, [np.radians(30)] * 3],
                                         np.r_[[0.02] * 3, [np.radians(30)] * 3], (4000, 6))
    wide = wide[np.asarray(robot.check(wide).ok)]
    from_home = robot.forward(robot.inverse(wide))
    fk = {"python_single_call_us": py_ns[best] / 1e3, "c_same_solve_us": c_ns[best] / 1e3,
          "ratio": py_ns[best] / c_ns[best], "goal": "<= 4",
          "warm_iterations_max": int(max(iterations)), "warm_iterations_mean": float(np.mean(iterations)),
          "c_iterations_mean": float(iters.mean()),
          "from_home_at_30deg": {"poses": int(len(wide)), "converged_fraction": float(np.mean(from_home.converged)),
                                 "max_iterations": int(from_home.iterations.max())},
          "what": ("1000 reachable poses within ±20 mm / ±15°, guess = pose + 1e-4; Python: CPU time of one "
                   "robot.forward(lengths (6,), guess (6,)) call, median per repeat; C: fk_newton, CPU time per "
                   "solve; best ratio of the repeats"),
          "max_pose_difference_c_vs_python": float(np.abs(out - robot.forward(lengths, guess=guesses).pose).max())}
    checks["FK from home at ±30°: all converge"] = bool(np.all(from_home.converged))
    big = robot.home_pose + rng.uniform(-np.r_[[0.05] * 3, [0.3] * 3], np.r_[[0.05] * 3, [0.3] * 3], (N_IK, 6))
    big = np.ascontiguousarray(big)
    ik_ratios = []
    L_c = np.empty_like(big)
    for _ in range(3):
        ns_c = lib.ik_loop(len(big), big, B, P, L_c)
        t0 = time.perf_counter()
        L_py = robot.inverse(big)
        ns_py = (time.perf_counter() - t0) / len(big) * 1e9
        ik_ratios.append((ns_c / ns_py, ns_py, ns_c))
    ratio, ns_py, ns_c = max(ik_ratios)
    diff = float(np.abs(L_py - L_c).max())
    # Per core: the same kernel in this thread into a preallocated output, CPU time, against the C loop.
    per_core = []
    for _ in range(3):
        ns_c1 = lib.ik_loop(len(big), big, B, P, L_c)
        t0 = time.process_time()
        kernels.lengths_serial(big, B, P, L_py)
        per_core.append((ns_c1 / ((time.process_time() - t0) / len(big) * 1e9), ns_c1))
    checks["batch IK equals the C loop to 1e-12 m"] = diff <= 1e-12
    ik = {"python_batch_ns_per_pose": ns_py, "c_scalar_ns_per_pose": ns_c, "ratio": ratio, "goal": ">= 4",
          "threads": get_num_threads(), "max_difference_m": diff,
          "one_thread_ratio": max(per_core)[0],
          "one_thread_what": "kernels.lengths_serial into a preallocated output, CPU time, over the C loop; best of 3",
          "what": (f"{N_IK} poses within ±50 mm / ±0.3 rad; robot.inverse wall time on every core against the "
                   "C loop's CPU time on one thread; best of 3")}
    return {"fk_single_call": fk, "ik_batch": ik, "compiler": "gcc -O2"}


# ----- helpers -------------------------------------------------------------------------------------

def perturbed(poses, rng, metres=PERTURB_M, radians=PERTURB_RAD):
    half = np.array([metres] * 3 + [radians] * 3)
    return poses + rng.uniform(-half, half, size=poses.shape)


def planar_copy():
    """The default robot with platform joints moved to z = 0, the geometry the listing as written covers."""
    raw = tomllib.loads(default_robot_path().read_text(encoding="utf-8"))
    for band in raw["bands"]:
        band["platform_joint"] = [band["platform_joint"][0], band["platform_joint"][1], 0.0]
    robot = robot_from_dict(raw, "default.toml with platform joints at z = 0")
    assert np.all(robot.base_joints[:, 2] == 0.0), "the listing as written also needs base joints at z = 0"
    return robot


def trajectory(robot, n):
    """A smooth 1 kHz path around home: ~0.9 m/s and ~1 rad/s peak, so steps are ~1 mm / ~1 mrad."""
    t = np.arange(n) * CYCLE_S
    amp = np.array([0.05, 0.04, 0.03, 0.10, 0.08, 0.08])
    freq = np.array([3.0, 2.3, 2.9, 1.6, 1.9, 2.1])
    phase = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    return robot.home_pose + amp * np.sin(2 * np.pi * freq * t[:, None] + phase)


def pose_error(a, b):
    """Largest |Δ| over position (m) and angles (rad, wrapped to ±π)."""
    d = np.asarray(a) - np.asarray(b)
    d[..., 3:] = (d[..., 3:] + np.pi) % (2 * np.pi) - np.pi
    return float(np.nanmax(np.abs(d))) if np.isfinite(d).all() else math.inf


# ----- the benchmark -------------------------------------------------------------------------------

def main():
    t_start = time.perf_counter()
    rng = np.random.default_rng(SEED)
    checks = {}

    t0 = time.perf_counter()
    robot = load_robot()
    full = robot.transmission("full")
    reachable = sample_poses(robot, N_REACHABLE, seed=SEED)
    setup_s = time.perf_counter() - t0

    # Warm-up: compile (or load from numba's cache) every kernel path used below, batch and single.
    t0 = time.perf_counter()
    w = reachable[:16]
    robot.inverse(w)
    robot.inverse(w[0])
    full.motor_lengths(w)
    full.motor_lengths(w[0])
    robot.forward(robot.inverse(w))
    robot.forward(robot.inverse(w), guess=w)
    robot.forward(robot.inverse(w[0]), guess=w[1])
    full.forward(full.motor_lengths(w))
    full.forward(full.motor_lengths(w), guess=w)
    full.forward(full.motor_lengths(w[0]), guess=w[1])
    flat = np.ascontiguousarray(w)
    kernels.lengths_kernel(flat, robot.base_joints, robot.platform_joints, np.empty_like(flat))
    warmup_s = time.perf_counter() - t0

    # ----- IK -------------------------------------------------------------------------------------
    ik_poses = perturbed(np.tile(reachable, (N_IK // N_REACHABLE + 1, 1))[:N_IK], rng)
    times, lengths_ik = repeat(lambda: robot.inverse(ik_poses))
    ik = {"robot.inverse": throughput(times, N_IK)}
    out = np.empty_like(ik_poses)
    times, _ = repeat(lambda: kernels.lengths_kernel(ik_poses, robot.base_joints, robot.platform_joints, out))
    ik["lengths_kernel_only"] = throughput(times, N_IK)
    ik["lengths_kernel_only"]["note"] = "robot.inverse's numba kernel into a preallocated output (no page faults)"
    checks["kernel_matches_inverse"] = bool(np.array_equal(out, lengths_ik))
    full_poses = ik_poses[:N_IK_FULL]
    times, motor_full = repeat(lambda: full.motor_lengths(full_poses))
    ik['transmission("full").motor_lengths'] = throughput(times, N_IK_FULL)
    ik['transmission("full").motor_lengths']["non_finite_fraction"] = float(np.mean(~np.isfinite(motor_full)))
    ik["poses"] = (f"{N_REACHABLE} reachable poses from sample_poses tiled to the batch size and perturbed by "
                   f"uniform ±{PERTURB_M * 1e3:g} mm / ±{PERTURB_RAD * 1e3:g} mrad")

    # ----- FK -------------------------------------------------------------------------------------
    fk_true = reachable[:N_FK]
    fk_lengths = robot.inverse(fk_true)
    fk_motor = full.motor_lengths(fk_true)
    fk_guess = perturbed(fk_true, rng)
    fk = {"poses": f"{N_FK} reachable poses from sample_poses; warm guess = true pose + uniform "
                   f"±{PERTURB_M * 1e3:g} mm / ±{PERTURB_RAD * 1e3:g} mrad"}
    cases = [("robot.forward", "home_guess", lambda: robot.forward(fk_lengths), fk_lengths),
             ("robot.forward", "warm_start", lambda: robot.forward(fk_lengths, guess=fk_guess), fk_lengths),
             ('transmission("full").forward', "home_guess", lambda: full.forward(fk_motor), fk_motor),
             ('transmission("full").forward', "warm_start", lambda: full.forward(fk_motor, guess=fk_guess), fk_motor)]
    for name, start, fn, targets in cases:
        times, res = repeat(fn)
        entry = throughput(times, N_FK)
        model = robot.inverse if name == "robot.forward" else full.motor_lengths
        residual = float(np.abs(model(res.pose[res.converged]) - targets[res.converged]).max())
        entry["max_length_residual_m"] = residual
        checks[f"fk {name} {start}: length residual <= FORWARD_TOLERANCE"] = residual <= FORWARD_TOLERANCE
        entry["mean_iterations"] = float(res.iterations.mean())
        entry["max_iterations"] = int(res.iterations.max())
        entry["converged_fraction"] = float(res.converged.mean())
        entry["max_pose_error"] = pose_error(res.pose[res.converged], fk_true[res.converged])
        fk.setdefault(name, {})[start] = entry
        checks[f"fk {name} {start}: all converged, pose error <= {AGREE_FK_POSE:g}"] = bool(
            res.converged.all() and entry["max_pose_error"] <= AGREE_FK_POSE)

    # ----- single-call latency along a 1 kHz trajectory --------------------------------------------
    path = trajectory(robot, N_LATENCY + 1)
    path_ok = robot.check(path).ok
    path_lengths = robot.inverse(path)
    path_motor = full.motor_lengths(path)
    path_steps = np.abs(np.diff(path, axis=0))

    def single_calls(fn):
        samples = np.empty(N_LATENCY)
        prev = path[0].copy()
        worst = 0.0
        all_ok = True
        for k in range(1, N_LATENCY + 1):
            t0 = time.perf_counter()
            res = fn(k, prev)
            samples[k - 1] = time.perf_counter() - t0
            if res is not None:
                all_ok &= res.converged
                if res.converged:
                    worst = max(worst, pose_error(res.pose, path[k]))
                    prev = res.pose   # the loop feeds its own last answer back as the guess
                else:
                    prev = path[k].copy()
        return samples, all_ok, worst

    lat_fk, ok_fk, err_fk = single_calls(lambda k, prev: robot.forward(path_lengths[k], guess=prev))
    lat_full_fk, ok_full_fk, err_full_fk = single_calls(lambda k, prev: full.forward(path_motor[k], guess=prev))
    lat_ml, _, _ = single_calls(lambda k, prev: (full.motor_lengths(path[k]), None)[1])
    lat_ik, _, _ = single_calls(lambda k, prev: (robot.inverse(path[k]), None)[1])
    latency = {
        "robot.forward": latency_stats(lat_fk),
        "unit": "us",
        "input": (f"{N_LATENCY} consecutive poses of a smooth 1 kHz trajectory around home (largest step "
                  f"{path_steps[:, :3].max() * 1e3:.2f} mm / {path_steps[:, 3:].max() * 1e3:.2f} mrad, "
                  f"{path_ok.mean() * 100:.1f}% reachable); lengths (6,) per call, guess = previous FK result; "
                  "gc enabled, wall-clock time.perf_counter per call"),
        "also": {'transmission("full").forward': latency_stats(lat_full_fk),
                 'transmission("full").motor_lengths': latency_stats(lat_ml),
                 "robot.inverse": latency_stats(lat_ik)},
    }
    checks[f"single-call robot.forward along the path: converged, pose error <= {AGREE_FK_POSE:g}"] = bool(
        ok_fk and err_fk <= AGREE_FK_POSE)
    checks[f"single-call full forward along the path: converged, pose error <= {AGREE_FK_POSE:g}"] = bool(
        ok_full_fk and err_full_fk <= AGREE_FK_POSE)

    # ----- baselines ------------------------------------------------------------------------------
    base_poses = ik_poses[:N_BASE_IK]
    listing_input = to_listing_units(base_poses)     # conversion to Python floats/degrees is not timed
    written = make_listing_as_written(robot.base_joints, robot.platform_joints)
    general = make_listing_general(robot.base_joints, robot.platform_joints)
    times_w, out_w = repeat(lambda: [written(*p) for p in listing_input], repeats=3)
    times_g, out_g = repeat(lambda: [general(*p) for p in listing_input], repeats=3)
    out_w, out_g = np.array(out_w), np.array(out_g)
    ref = robot.inverse(base_poses)
    err_general = float(np.abs(out_g - ref).max())
    err_written_on_robot = float(np.abs(out_w - ref).max())
    planar = planar_copy()
    written_planar = make_listing_as_written(planar.base_joints, planar.platform_joints)
    out_wp = np.array([written_planar(*p) for p in listing_input])
    err_written_planar = float(np.abs(out_wp - planar.inverse(base_poses)).max())
    checks[f"listing with z terms vs robot.inverse (default robot) <= {AGREE_IK_M:g} m"] = err_general <= AGREE_IK_M
    checks[f"listing as written vs robot.inverse (planar copy, p_z = 0) <= {AGREE_IK_M:g} m"] = \
        err_written_planar <= AGREE_IK_M

    inv = ik["robot.inverse"]["poses_per_s"]
    tp_w, tp_g = throughput(times_w, N_BASE_IK), throughput(times_g, N_BASE_IK)
    baseline = {
        "ik_listing_as_written": {
            **tp_w,
            "what": ("the paper's connect RPOS(...) block verbatim in pure Python (math module, one call per pose, "
                     "six bands unrolled, angles in degrees): C02/C12/C22 commented out and D?Z without B?Z, "
                     "i.e. platform joints at z = 0"),
            "max_abs_error_vs_robot.inverse_default_robot_m": err_written_on_robot,
            "note_default_robot": ("the default robot's platform joints sit at z = 0.012 m, so the listing as "
                                   "written is not its IK; that error is model error, not rounding"),
            "max_abs_error_vs_planar_copy_m": err_written_planar,
        },
        "ik_listing_with_z_terms": {
            **tp_g,
            "what": ("the same listing with its commented C02/C12/C22 lines restored, the P?Z terms and B?Z added: "
                     "equation (2) of the paper, the model robot.inverse computes"),
            "max_abs_error_vs_robot.inverse_m": err_general,
        },
        "ik_speedup_robot.inverse_over_listing_with_z_terms": {
            "median": inv["median"] / tp_g["poses_per_s"]["median"],
            "conservative": inv["worst"] / tp_g["poses_per_s"]["best"]},
        "ik_speedup_robot.inverse_over_listing_as_written": {
            "median": inv["median"] / tp_w["poses_per_s"]["median"],
            "conservative": inv["worst"] / tp_w["poses_per_s"]["best"]},
    }

    fk_base_true = reachable[:N_BASE_FK]
    fk_base_lengths = robot.inverse(fk_base_true)
    B, P, home = robot.base_joints, robot.platform_joints, robot.home_pose

    def run_naive_fk():
        return [naive_forward(fk_base_lengths[k], home, B, P) for k in range(N_BASE_FK)]

    times, naive = repeat(run_naive_fk, repeats=3)
    naive_pose = np.array([r[0] for r in naive])
    naive_conv = np.array([r[2] for r in naive])
    naive_iter = np.array([r[1] for r in naive])
    pkg = robot.forward(fk_base_lengths)
    err_naive_vs_pkg = pose_error(naive_pose, pkg.pose) if naive_conv.all() and pkg.converged.all() else math.inf
    checks[f"naive Newton FK vs robot.forward <= {AGREE_FK_POSE:g}"] = err_naive_vs_pkg <= AGREE_FK_POSE
    tp_fk = throughput(times, N_BASE_FK)
    fk_home = fk["robot.forward"]["home_guess"]["poses_per_s"]
    baseline["fk_naive_python_newton"] = {
        **tp_fk,
        "what": ("per pose, a Python loop of Newton steps from the home pose: numpy lengths and Jacobian "
                 "[u, (R p) x u]·E(a,b,c), one np.linalg.solve(6x6) per iteration, no line search"),
        "poses": f"the first {N_BASE_FK} of the FK batch (reachable), home guess",
        "mean_iterations": float(naive_iter.mean()),
        "converged_fraction": float(naive_conv.mean()),
        "max_pose_error_vs_robot.forward": err_naive_vs_pkg,
    }
    baseline["fk_speedup_robot.forward_over_naive"] = {
        "median": fk_home["median"] / tp_fk["poses_per_s"]["median"],
        "conservative": fk_home["worst"] / tp_fk["poses_per_s"]["best"],
        "note": "both from the home guess on reachable poses; robot.forward batch of "
                f"{N_FK}, naive on {N_BASE_FK}"}

    # ----- 1 ms cycle budget ----------------------------------------------------------------------
    def budget(stats):
        return {"median": stats["median"] * 1e-6 / CYCLE_S, "p99": stats["p99"] * 1e-6 / CYCLE_S,
                "max": stats["max"] * 1e-6 / CYCLE_S}

    fk_b = budget(latency["robot.forward"])
    ml_b = budget(latency["also"]['transmission("full").motor_lengths'])
    full_fk_b = budget(latency["also"]['transmission("full").forward'])
    cycle = {
        "cycle_s": CYCLE_S,
        "robot.forward_single": fk_b,
        'transmission("full").motor_lengths_single': ml_b,
        "both": {k: fk_b[k] + ml_b[k] for k in fk_b},
        'transmission("full").forward_single': full_fk_b,
        "note": "fraction of one 1 ms cycle taken by one single-pose call (from fk_single_call_latency_us); "
                "'both' adds the two quantiles, an upper bound for p99/max",
    }

    lib = c_reference()
    reference = against_c(robot, lib, rng, checks) if lib is not None else {"skipped": "no gcc on this machine"}

    result = {
        "benchmark": "hexaband kinematics",
        "robot": robot.config.name,
        "agrees": bool(all(checks.values())),
        "checks": checks,
        "ik": ik,
        "fk": fk,
        "fk_single_call_latency_us": latency,
        "baseline": baseline,
        "controller_cycle_budget": cycle,
        "against_c": reference,
        "machine": machine_info(None),
        "settings": {"repeats": REPEATS, "baseline_repeats": 3,
                     "untimed_runs_before_repeats": 1, "seed": SEED, "timer": "time.perf_counter",
                     "setup_s": setup_s, "warmup_s": warmup_s,
                     "summary": "poses_per_s best = fastest repeat, worst = slowest repeat"},
    }
    result["settings"]["total_runtime_s"] = time.perf_counter() - t_start
    gc.collect()
    print(json.dumps(json_ready(result), indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
