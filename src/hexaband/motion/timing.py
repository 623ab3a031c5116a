"""Time-optimal, jerk-limited timing of a geometric path under every limit the planner checks.

A path p(u), u ∈ [0, 1] (a ``Curve``), is given a timing u(t) from rest to rest in three steps:

1. **Constraints along the path.** On a grid of ``GRID`` points, the pose derivatives p', p'', p'''
   (central differences) and the band model (motor lengths m and their derivatives m', m''; static
   tensions f₀; the inertial tension per unit ü, A; per unit u̇², B) turn every limit into either a
   cap on x = u̇² or a pair of bounds linear in (ü, x): pose acceleration p'·ü + p''·x, band
   acceleration m'·ü + m''·x, tension f₀ + A·ü + B·x ∈ [f_min, f_max], motor torque (drum inertia and
   tension through the belt; its viscous and Coulomb friction, which are not linear in x, taken at
   their worst under the speed cap). Pose, band and motor speeds cap x, and so does the pose jerk's
   geometric part p'''·u̇³ (``GEOMETRIC_JERK_SHARE`` of the jerk limit).
2. **Acceleration-level optimum.** Reachability analysis on the grid (TOPP-RA's scheme, solved in
   closed form per stage since every bound is linear in x: ``_topp_kernel``): backward, the largest
   x at each point from which the end can still be reached at rest; forward, the largest
   acceleration that stays inside those sets. The result is the fastest x(u) with ü piecewise
   constant, exact for the acceleration-level problem on the grid. It is solved twice, the second
   time with the pose jerk's geometric part 3p''·u̇·ü + p'''·u̇³ bounded too (braking into a bend),
   linear in (ü, x) with u̇ taken from the first solution, which the second can only lower.
3. **Jerk.** The profile u(t) is averaged over a moving window of T seconds (a box filter): its
   velocity and acceleration are averages of the optimum's, its jerk is the acceleration's change
   over the window divided by T. T is the smallest window that keeps every pose axis's jerk — the
   filtered part p'·Δü/T plus the geometric part 3p''u̇ü + p'''u̇³ — within its limit; rest to rest
   along a straight line this is exactly the jerk-limited optimum (ruckig's profile). T is also at
   least ``SETTLE_WINDOW`` and long enough for the tensions (``TENSION_LAG``). Averaging can
   let a sample sit a little above a limit where the optimum runs along it; ``time_curve`` checks
   every cycle (``check_motion``) and lowers the speed cap only around the samples that fail, then
   solves again.

Cost: the grid solves are O(GRID · rows²), a fraction of a millisecond; the check of the sampled
result dominates (see docs/benchmarks.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..robot import Robot
from ..robot import kernels as K
from ..robot.jit import njit
from .dynamics import drive_of, tensions_along
from .feasibility import Feasibility, check_motion
from .limits import BandLimits, PoseLimits
from .paths import Curve
from .plan import Plan, Samples, check_on_violation, resolve

__all__ = ["GRID", "GEOMETRIC_JERK_SHARE", "SETTLE_WINDOW", "TENSION_LAG", "TENSION_ALLOWANCE", "PathConstraints",
           "path_constraints", "optimal_profile", "Profile", "sample_profile", "time_curve", "Timing", "plan_timed"]

GRID = 501                    # points on u at which the constraints are evaluated
GEOMETRIC_JERK_SHARE = 0.5    # share of each pose jerk limit the geometric term p'''·u̇³ may use
# s: the shortest filter window. A box of this width has a zero at 1/SETTLE_WINDOW Hz, here the
# platform's first mode on the twin of the packaged robot (31.4 Hz, the bands' sway; docs/motion.md),
# so the optimum's acceleration steps do not ring it even where the jerk limits would allow a
# shorter window (hexaband's choice; a setting).
SETTLE_WINDOW = 1.0 / 31.4
# The twin's tensions follow a fast change of the planned ones late: a brisk circle (0.3 m/s, 3 m/s²,
# 60 m/s³) whose tension falls 7 N within 50 ms of the start to 0.2 N above the margin undershot by
# 1.5 N without the model feed-forward (measured), slackening a band. So the window is also long
# enough that TENSION_LAG s times the rate of a tension moving towards a force limit stays within
# the clearance it ends with plus TENSION_ALLOWANCE N of the planner's margin; with these values that
# circle keeps every band ≥ 1.2 N on the twin in both execution modes, with and without the model
# feed-forward (hexaband's choices; settings).
TENSION_LAG = 0.005
TENSION_ALLOWANCE = 0.5
_TENSIONS = slice(12, 18)     # the tension rows of PathConstraints
_RETRIES = 6                  # local slow-downs tried after a failed check
_INSIDE = 1e-4                # a local slow-down lands this share inside the limit (re-sampling moves peaks)


@dataclass(frozen=True)
class PathConstraints:
    """Every limit along a path's grid: lo ≤ a·ü + b·x ≤ hi per row, and x ≤ cap (x = u̇², 1/s²).

    Attributes
    ----------
    u : ndarray (N,)
        Grid, the path parameter.
    a, b, lo, hi : ndarray (N, rows)
        Row k at point i: lo ≤ a·ü + b·x ≤ hi in the row's unit (m/s², rad/s², N, N·m).
    cap : ndarray (N,)
        1/s²: the largest x the speed limits allow (pose, band and motor speed).
    top : ndarray (N,)
        1/s²: ``cap`` and the geometric jerk's cap (p'''·u̇³ within ``jerk_room``), the x the timing
        solves under.
    d1, d2, d3 : ndarray (N, 6)
        p', p'', p''' (m and rad per unit u, u², u³).
    jerk_room : ndarray (6,)
        m/s³, rad/s³: the share of each pose jerk limit the geometric part may use.
    """

    u: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    cap: NDArray[np.float64]
    top: NDArray[np.float64]
    d1: NDArray[np.float64]
    d2: NDArray[np.float64]
    d3: NDArray[np.float64]
    jerk_room: NDArray[np.float64]


def path_constraints(robot: Robot, curve: Curve, limits: PoseLimits, band_limits: BandLimits,
                     grid: int = GRID) -> PathConstraints:
    """The constraints of step 1 of the module docstring along ``curve`` (rows: 6 pose accelerations,
    6 band accelerations, 6 tensions, 6 motor torques)."""
    h = 1.0 / (grid - 1)
    p = curve.at(h * np.arange(-3, grid + 3))
    c = p[3:-3]
    d1 = (p[4:-2] - p[2:-4]) / (2 * h)
    d2 = (p[4:-2] - 2 * c + p[2:-4]) / h**2
    d3 = (p[5:-1] - 2 * p[4:-2] + 2 * p[2:-4] - p[1:-5]) / (2 * h**3)
    if not np.all(np.isfinite(d1)) or np.max(np.abs(d1)) <= 0:
        raise InputError(f"{curve.name}: the curve does not move (zero length); nothing to plan")
    m, _, aux = robot.transmission("full").evaluate(c, along=True, jacobian=False)
    radius = aux[..., K.AUX_RADIUS]
    directions, joints = aux[..., K.AUX_DIRECTION:K.AUX_DIRECTION + 3], aux[..., K.AUX_JOINT:K.AUX_JOINT + 3]
    still = np.zeros_like(c)
    static, inertial = tensions_along(robot, c, still, d1, directions, joints)     # A: per unit ü
    _, velocity = tensions_along(robot, c, d1, d2, directions, joints)             # B: per unit u̇²
    m1 = np.gradient(m, h, axis=0, edge_order=2)
    m2 = np.gradient(m1, h, axis=0, edge_order=2)

    vel, acc, jerk = limits.arrays()
    tiny = 1e-12          # m or rad per unit u: a coordinate that does not move has no cap
    drive = drive_of(robot)
    lever = robot.nominal_radius / drive.belt           # m of band per rad of motor
    cap = np.min(np.concatenate([
        (vel / np.maximum(np.abs(d1), tiny)) ** 2,
        (band_limits.band_speed / np.maximum(np.abs(m1), tiny)) ** 2,
        (band_limits.motor_speed * lever / np.maximum(np.abs(m1), tiny)) ** 2], axis=1), axis=1)
    jerk_cap = np.min((GEOMETRIC_JERK_SHARE * jerk / np.maximum(np.abs(d3), tiny)) ** (2.0 / 3.0), axis=1)

    rn, belt = drive.nominal_radius, drive.belt
    # τ·N = −J·m̈/r_n + r·f + friction; m̈ = m'·ü + m''·x, f = f₀ + A·ü + B·x.
    t_a = (-drive.inertia * m1 / rn + radius * inertial) / belt
    t_b = (-drive.inertia * m2 / rn + radius * velocity) / belt
    friction = (drive.viscous * np.abs(m1) * np.sqrt(cap)[:, None] / rn + np.abs(drive.coulomb)) / belt
    torque_static = radius * static / belt
    a = np.concatenate([d1, m1, inertial, t_a], axis=1)
    b = np.concatenate([d2, m2, velocity, t_b], axis=1)
    hi = np.concatenate([np.broadcast_to(acc, d1.shape), np.broadcast_to(band_limits.band_acceleration, m1.shape),
                         band_limits.force_max - static, band_limits.motor_torque - friction - torque_static], axis=1)
    lo = np.concatenate([-np.broadcast_to(acc, d1.shape), -np.broadcast_to(band_limits.band_acceleration, m1.shape),
                         band_limits.force_min - static, -band_limits.motor_torque + friction - torque_static], axis=1)
    # A row broken at rest (a pose slowing down cannot fix, or no band model there) is left to the
    # check of the samples, which refuses the motion naming it.
    broken = ~(np.isfinite(a) & np.isfinite(b) & np.isfinite(lo) & np.isfinite(hi) & (lo <= 0) & (hi >= 0))
    a[broken], b[broken], lo[broken], hi[broken] = 0.0, 0.0, -1.0, 1.0
    cap = np.where(np.isfinite(cap), cap, 0.0)
    return PathConstraints(h * np.arange(grid), a, b, lo, hi, cap, np.minimum(cap, jerk_cap), d1, d2, d3,
                           GEOMETRIC_JERK_SHARE * jerk)


@njit(cache=True)
def _bounds(a, b, lo, hi, lower0, lower1, upper0, upper1):
    """Per row with a ≠ 0: ü ≥ lower0 + lower1·x and ü ≤ upper0 + upper1·x; returns how many; rows
    with a = 0 bound x alone and are returned as a cap (inf if none)."""
    count = 0
    cap = math.inf
    for k in range(a.shape[0]):
        if abs(a[k]) > 1e-300:
            first, second = (lo[k], hi[k]) if a[k] > 0 else (hi[k], lo[k])
            lower0[count], lower1[count] = first / a[k], -b[k] / a[k]
            upper0[count], upper1[count] = second / a[k], -b[k] / a[k]
            count += 1
        elif b[k] > 0:
            cap = min(cap, hi[k] / b[k])
        elif b[k] < 0:
            cap = min(cap, lo[k] / b[k])
    return count, cap


@njit(cache=True)
def _topp_kernel(a, b, lo, hi, cap, delta, x, acc, controllable):
    """Rest-to-rest acceleration-level optimum on the grid (step 2): x (N,) = u̇² at each point,
    acc (N,) the constant ü from each point to the next, controllable (N,) the backward sets' tops."""
    n, rows = a.shape
    l0, l1, u0, u1 = np.empty(rows), np.empty(rows), np.empty(rows), np.empty(rows)
    two = 2.0 * delta
    controllable[n - 1] = 0.0
    for i in range(n - 2, -1, -1):
        count, top = _bounds(a[i], b[i], lo[i], hi[i], l0, l1, u0, u1)
        top = min(top, cap[i])
        for k in range(count):          # ü's bounds must meet: l(x) ≤ u(x) for every pair
            for j in range(count):
                slope = l1[k] - u1[j]
                if slope > 0.0:
                    top = min(top, (u0[j] - l0[k]) / slope)
        target = controllable[i + 1]
        for k in range(count):          # braking as hard as allowed must reach the next set
            slope = 1.0 + two * l1[k]
            if slope > 0.0:
                top = min(top, (target - two * l0[k]) / slope)
            slope = 1.0 + two * u1[k]   # and the hardest acceleration may not need x < 0
            if slope < 0.0:
                top = min(top, -two * u0[k] / slope)
        controllable[i] = max(top, 0.0)
    x[0] = 0.0
    for i in range(n - 1):
        count, _ = _bounds(a[i], b[i], lo[i], hi[i], l0, l1, u0, u1)
        highest, lowest = (controllable[i + 1] - x[i]) / two, -math.inf
        for k in range(count):
            highest = min(highest, u0[k] + u1[k] * x[i])
            lowest = max(lowest, l0[k] + l1[k] * x[i])
        x[i + 1] = max(x[i] + two * max(highest, lowest), 0.0)
    x[n - 1] = 0.0                      # at rest at the end (the backward sets say it is reachable)
    for i in range(n - 1):
        acc[i] = (x[i + 1] - x[i]) / two
    acc[n - 1] = acc[n - 2]


@dataclass(frozen=True)
class Profile:
    """The acceleration-level optimum on the grid: u (N,), x = u̇² (N,) 1/s², ü (N,) 1/s² (from each
    point to the next), times (N,) s at each point."""

    u: NDArray[np.float64]
    x: NDArray[np.float64]
    acc: NDArray[np.float64]
    times: NDArray[np.float64]


def optimal_profile(constraints: PathConstraints, cap: NDArray[np.float64] | None = None) -> Profile:
    """Step 2 of the module docstring (``cap``: a lower speed cap than the constraints', 1/s²)."""
    c = constraints
    n = len(c.u)
    x, acc, controllable = np.empty(n), np.empty(n), np.empty(n)
    top = c.top if cap is None else np.minimum(cap, c.top)
    delta = float(c.u[1] - c.u[0])
    _topp_kernel(c.a, c.b, c.lo, c.hi, top, delta, x, acc, controllable)
    # The pose jerk's geometric part 3p''·u̇·ü + p'''·u̇³ (braking into a bend) bounded too: linear in
    # (ü, x) with u̇ taken from the first solve, which the second can only lower (so the bound holds).
    speed = np.sqrt(x)[:, None]
    room = np.broadcast_to(c.jerk_room, c.d2.shape)
    _topp_kernel(np.concatenate([c.a, 3.0 * c.d2 * speed], axis=1), np.concatenate([c.b, c.d3 * speed], axis=1),
                 np.concatenate([c.lo, -room], axis=1), np.concatenate([c.hi, room], axis=1), top, delta,
                 x, acc, controllable)
    speed = np.sqrt(x)
    pair = speed[1:] + speed[:-1]
    if np.any(pair <= 0):
        k = int(np.flatnonzero(pair <= 0)[0])
        raise InputError(f"the path cannot move on at u = {c.u[k]:.4f}: a limit holds it at rest there")
    times = np.concatenate([[0.0], np.cumsum(2.0 * (c.u[1] - c.u[0]) / pair)])
    return Profile(c.u, x, acc, times)


def _unfiltered(profile: Profile, cycle_time: float, stretch: float
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """u, u̇, ü of the optimum (run ``stretch`` times slower) at every cycle, the last sample at u = 1."""
    times = profile.times * stretch
    cycles = max(int(math.ceil(times[-1] / cycle_time - 1e-9)), 1)
    t = np.minimum(np.arange(cycles + 1) * cycle_time, times[-1])
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    tau = t - times[k]
    speed, acc = np.sqrt(profile.x[k]) / stretch, profile.acc[k] / stretch**2
    u = np.minimum(profile.u[k] + speed * tau + 0.5 * acc * tau**2, 1.0)
    u[-1] = 1.0
    return u, speed + acc * tau, np.where(t < times[-1], acc, 0.0)


def _window(constraints: PathConstraints, limits: PoseLimits, u: NDArray[np.float64], rate: NDArray[np.float64],
            acc: NDArray[np.float64], cycle_time: float) -> int:
    """Cycles of the box filter: the smallest window T that keeps p'·Δü/T + 3p''u̇ü + p'''u̇³ within
    every pose jerk limit (a fixed point in T, since Δü over the window grows with T), keeps the
    tensions' rate within what ``TENSION_LAG`` allows, and is at least ``SETTLE_WINDOW``."""
    jerk = limits.arrays()[2]
    g = constraints.u
    d = [np.stack([np.interp(u, g, dk[:, j]) for j in range(6)], axis=1) for dk in
         (constraints.d1, constraints.d2, constraints.d3)]
    geometric = 3 * d[1] * (rate * acc)[:, None] + d[2] * (rate**3)[:, None]
    rows = [np.stack([np.interp(u, g, r[:, j]) for j in range(_TENSIONS.start, _TENSIONS.stop)], axis=1)
            for r in (constraints.a, constraints.b, constraints.lo, constraints.hi)]
    tension = rows[0] * acc[:, None] + rows[1] * (rate**2)[:, None]     # N, the motion's part
    above, below = tension - rows[2] + TENSION_ALLOWANCE, rows[3] - tension + TENSION_ALLOWANCE
    n = max(int(round(SETTLE_WINDOW / cycle_time)), 1)
    for _ in range(8):
        if n >= len(acc):
            break
        mid = np.minimum(np.arange(len(acc) - n) + n // 2, len(u) - 1)
        filtered = d[0][mid] * (acc[n:] - acc[:-n])[:, None]       # × 1/T: the filter's share of the jerk
        # The geometric part takes room where it has the filtered part's sign and gives room where not.
        room = np.maximum(jerk - np.sign(filtered) * geometric[mid], 0.25 * jerk)
        # A tension moving by Δf towards a force limit over the window, followed TENSION_LAG late,
        # may overshoot by only the clearance it ends with plus TENSION_ALLOWANCE of the margin.
        change = tension[n:] - tension[:-n]
        lagging = TENSION_LAG * np.maximum(np.maximum(-change, 0.0) / np.maximum(above[n:], 1e-9),
                                           np.maximum(change, 0.0) / np.maximum(below[n:], 1e-9))
        needed = max(np.max(np.abs(filtered) / room), np.max(lagging)) / cycle_time
        wanted = max(int(math.ceil(needed - 1e-9)), 1)
        if wanted <= n:
            break
        n = wanted
    return n


def sample_profile(constraints: PathConstraints, profile: Profile, limits: PoseLimits, cycle_time: float,
                   stretch: float = 1.0) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Step 3: u(t) at every cycle after the box filter (ends at rest, 0 and 1), the unfiltered u at
    every cycle, and the window in cycles."""
    u, rate, acc = _unfiltered(profile, cycle_time, stretch)
    n = _window(constraints, limits, u, rate, acc, cycle_time)
    # The window's integral by the trapezoidal rule (a plain running mean of n samples would start
    # with an acceleration step of ü/2n, a jerk spike at the first cycle).
    padded = np.concatenate([np.zeros(n), u, np.ones(n)])
    running = np.concatenate([[0.0], np.cumsum(padded)])
    filtered = (running[n + 1:] - running[:-n - 1] - 0.5 * (padded[n:] + padded[:-n])) / n
    filtered[0], filtered[-1] = 0.0, 1.0
    return np.clip(filtered, 0.0, 1.0), u, n


def _samples(curve: Curve, u: NDArray[np.float64], cycle_time: float) -> Samples:
    samples = Samples.from_poses(curve.at(u), cycle_time)
    samples.rates[[0, -1]] = 0.0          # at rest at both ends (the filter says so exactly)
    samples.accelerations[[0, -1]] = 0.0
    return samples


def _pose_failing(samples: Samples, limits: PoseLimits) -> tuple[NDArray[np.bool_], float]:
    """Samples (n,) breaking a pose limit as ``check_motion`` reads them, and the largest scale that
    would mend them all (velocity as s, acceleration as s², jerk as s³; 1 if none breaks)."""
    vel, acc, jerk = limits.arrays()
    jerks = np.gradient(samples.accelerations, samples.times, axis=0)
    ratios = np.stack([np.max(np.abs(samples.rates) / vel, axis=1),
                       np.sqrt(np.max(np.abs(samples.accelerations) / acc, axis=1)),
                       np.cbrt(np.max(np.abs(jerks) / (jerk * 1.02), axis=1))], axis=1)
    worst = ratios.max(axis=1)
    bad = worst > 1.0 + 1e-6
    return bad, float(1.0 / worst.max()) * (1.0 - 1e-9) if bad.any() else 1.0


def _band_failing(feasibility: Feasibility, band_limits: BandLimits) -> NDArray[np.bool_]:
    """Samples (n,) at which a band-space constraint of ``check_motion`` breaks (its arrays re-read)."""
    f = feasibility
    return (np.any(np.abs(f.band_speed) > band_limits.band_speed * (1 + 1e-6), axis=1)
            | np.any(np.abs(f.band_acceleration) > band_limits.band_acceleration * (1 + 1e-6), axis=1)
            | np.any(np.abs(f.motor_speed) > band_limits.motor_speed * (1 + 1e-6), axis=1)
            | np.any(np.abs(f.motor_torque) > band_limits.motor_torque + 1e-9, axis=1)
            | np.any((f.band_force < band_limits.force_min - 1e-9) | (f.band_force > band_limits.force_max + 1e-9),
                     axis=1))


@dataclass(frozen=True)
class Timing:
    """The result of ``time_curve``: the samples, their check, the rounds of local slowing it took and
    the speed cap (GRID,) 1/s² on u̇² that the last round solved under."""

    samples: Samples
    feasibility: Feasibility
    rounds: int
    cap: NDArray[np.float64]


def time_curve(robot: Robot, curve: Curve, limits: PoseLimits, band_limits: BandLimits, cycle_time: float,
               cap: NDArray[np.float64] | None = None, reachability: bool = True,
               constraints: PathConstraints | None = None) -> Timing:
    """The time-optimal jerk-limited timing of ``curve`` from rest to rest, sampled every cycle and
    checked (``check_motion``) at every sample; see the module docstring.

    Parameters
    ----------
    robot : Robot
    curve : Curve
        p(u), defined a little beyond [0, 1] (its derivatives are taken by central differences).
    limits, band_limits
        Pose limits and band limits (SI).
    cycle_time : float
        s between samples.
    cap : ndarray (GRID,), optional
        An extra cap on u̇² (1/s²) at the grid points (a pass-through speed, for instance).
    reachability : bool
        As for ``check_motion``.
    constraints : PathConstraints, optional
        ``path_constraints`` of the curve when the caller has them.

    Returns
    -------
    Timing
        Its ``feasibility.ok`` is False only where slowing down cannot help (a pose out of the
        workspace) or the local slow-downs did not converge (then the caller may scale).
    """
    c = constraints or path_constraints(robot, curve, limits, band_limits)
    lowered = c.top.copy() if cap is None else np.minimum(c.top, cap)
    for rounds in range(_RETRIES + 1):
        profile = optimal_profile(c, lowered)
        u, raw, n = sample_profile(c, profile, limits, cycle_time)
        samples = _samples(curve, u, cycle_time)
        # The pose limits first, from the samples alone: a round that breaks one is mended without
        # the band model's check (the costly part of a round).
        bad, scale = _pose_failing(samples, limits)
        if not bad.any() or rounds == _RETRIES:
            checked = check_motion(robot, samples.times, samples.poses, samples.rates, samples.accelerations,
                                   limits, band_limits, reachability=reachability)
            if checked.ok or checked.max_scale <= 0 or rounds == _RETRIES:
                return Timing(samples, checked, rounds, lowered)
            bad, scale = bad | _band_failing(checked, band_limits), checked.max_scale
        where = np.flatnonzero(bad) if bad.any() else np.arange(len(bad))     # none flagged: all of it
        lowered = _slowed(c, lowered, profile, where, raw, n, scale)
    raise AssertionError("unreachable")


def _slowed(c: PathConstraints, cap: NDArray[np.float64], profile: Profile, bad: NDArray[np.int64],
            raw: NDArray[np.float64], n: int, scale: float) -> NDArray[np.float64]:
    """The speed cap lowered to the optimum's u̇ times ``scale`` (u̇² by its square) over the stretch
    of path the filter window of each failing sample reads (``raw``: the unfiltered u per cycle)."""
    first = np.clip(bad - n - n // 2, 0, len(raw) - 1)
    last = np.clip(bad + n // 2, 0, len(raw) - 1)
    lows = np.searchsorted(c.u, raw[first], side="left") - 1
    highs = np.searchsorted(c.u, raw[last], side="right") + 1
    region = np.zeros(len(c.u) + 1, dtype=np.int64)
    np.add.at(region, np.clip(lows, 0, len(c.u)), 1)
    np.add.at(region, np.clip(highs, 0, len(c.u)), -1)
    inside = np.cumsum(region)[:-1] > 0
    return np.where(inside, np.minimum(cap, profile.x * (scale * (1.0 - _INSIDE))**2), cap)


def plan_timed(kind: str, robot: Robot, curve: Curve, limits: PoseLimits, band_limits: BandLimits | None,
               on_violation: str, cycle_time: float, cap: NDArray[np.float64] | None = None,
               constraints: PathConstraints | None = None) -> Plan:
    """A ``Plan`` of ``curve`` timed by ``time_curve``: ``scale = 1`` (its slow-downs are local, part of
    the optimum). Only if the local slow-downs leave a sample failing does ``on_violation = "scale"``
    stretch the whole timing (``plan.resolve``; ``scale`` < 1 then), and ``"refuse"`` return it refused."""
    check_on_violation(on_violation)
    band_limits = band_limits or BandLimits.from_robot(robot)
    c = constraints or path_constraints(robot, curve, limits, band_limits)
    timing = time_curve(robot, curve, limits, band_limits, cycle_time, cap, constraints=c)
    f, s = timing.feasibility, timing.samples
    if f.ok or on_violation == "refuse" or f.max_scale <= 0:
        return Plan(kind, s.times, s.poses, s.rates, s.accelerations, f.ok, f.violations, 1.0, cycle_time, limits, f)
    profile = optimal_profile(c, timing.cap)

    def generate(scale: float) -> Samples:
        return _samples(curve, sample_profile(c, profile, limits, cycle_time, 1.0 / scale)[0], cycle_time)

    return resolve(kind, robot, generate, cycle_time, limits, band_limits, on_violation)
