"""Time profiles: the one ruckig wrapper (jerk-limited, state to state, sampled every cycle) and the quintic.

``jerk_limited`` plans any number of coordinates from a state to a state with ruckig and samples
the profile every controller cycle. The planner (``plan_ptp``, ``plan_path``, ``plan_curve``) and the
twin's PTP (``SimController.move_to`` / ``move_axes`` / ``jog``) both call it, so a move planned on
the host and the same move started on the twin follow one profile. It carries two workarounds of
ruckig 0.19:

- planning relative to the start: ruckig throws ("error in step 1") on some short moves far from 0,
  e.g. z from −0.6 to −0.595 m, that it solves from 0 to 0.005 m; on a few exact inputs it throws
  even then, and the same displacement stretched by 1e-12 (along itself: the same line) is solved,
  the end sample being put back on the target;
- profiles that end past their target: for some moves ending in motion with a discrete duration it
  returns a profile whose end state is not the target; such a profile is rejected and the next
  synchronisation / discretisation is tried.

ruckig's own intermediate waypoints are never used (in the free version they call a web service).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from ruckig import DurationDiscretization, InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from ..errors import InputError
from ..robot.jit import njit
from .plan import Samples

__all__ = ["jerk_limited", "sample", "quintic", "QUINTIC_PEAK_RATE"]

# Phase synchronisation (straight in coordinate space) and a whole number of cycles first.
_ATTEMPTS = [(Synchronization.Phase, DurationDiscretization.Discrete),
             (Synchronization.Phase, DurationDiscretization.Continuous),
             (Synchronization.Time, DurationDiscretization.Discrete),
             (Synchronization.Time, DurationDiscretization.Continuous)]
_STRETCHES = (1.0, 1.0 + 1e-12, 1.0 - 1e-12)
# max over τ in [0, 1] of ds/dτ for s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (reached at τ = ½).
QUINTIC_PEAK_RATE = 15.0 / 8.0


def quintic(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quintic time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ of a normalised time τ in [0, 1] (clipped).

    s, ds/dτ and d²s/dτ² are 0 / 1, 0, 0 at both ends: a path scaled by it starts and ends at rest
    with zero acceleration.
    """
    t = np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
    return t**3 * (10.0 + t * (-15.0 + 6.0 * t))


def jerk_limited(start: NDArray[np.float64], target: NDArray[np.float64], velocity: NDArray[np.float64],
                 acceleration: NDArray[np.float64], jerk: NDArray[np.float64], cycle_time: float,
                 start_velocity: NDArray[np.float64] | None = None,
                 target_velocity: NDArray[np.float64] | None = None) -> Samples:
    """A state-to-state jerk-limited profile of k coordinates, sampled every cycle.

    Phase synchronisation is asked first (straight in coordinate space when the boundary velocities
    lie along the move); where ruckig cannot synchronise the phases (boundary velocities across the
    move) it falls back to time synchronisation. Boundary accelerations are zero.

    Parameters
    ----------
    start, target : ndarray (k,)
        Positions in any consistent units (m and rad for a pose; mm and deg for controller axes).
    velocity, acceleration, jerk : ndarray (k,)
        Limits per coordinate in the same units per s, s², s³ (each > 0).
    cycle_time : float
        s; the duration is a whole number of cycles (where ruckig gives only a continuous duration,
        the last sample, at the next whole cycle, holds the target).
    start_velocity, target_velocity : ndarray (k,), optional
        Default at rest.

    Returns
    -------
    Samples
        n = duration / cycle_time + 1 samples (times (n,), positions, rates, accelerations (n, k)),
        the first at ``start``, the last at ``target``.

    Raises
    ------
    InputError
        If ruckig finds no profile (the message names start, target and ruckig's reason).
    """
    start, target = np.asarray(start, dtype=np.float64), np.asarray(target, dtype=np.float64)
    k = len(start)
    inp = InputParameter(k)
    inp.current_position = [0.0] * k
    inp.current_velocity = (np.zeros(k) if start_velocity is None else start_velocity).tolist()
    inp.current_acceleration = [0.0] * k
    inp.target_velocity = (np.zeros(k) if target_velocity is None else target_velocity).tolist()
    inp.target_acceleration = [0.0] * k
    inp.max_velocity = np.asarray(velocity, dtype=np.float64).tolist()
    inp.max_acceleration = np.asarray(acceleration, dtype=np.float64).tolist()
    inp.max_jerk = np.asarray(jerk, dtype=np.float64).tolist()
    trajectory = Trajectory(k)
    result: object = None
    displacement = target - start
    for sync, discretization in _ATTEMPTS:
        inp.synchronization, inp.duration_discretization = sync, discretization
        for stretch in _STRETCHES:
            inp.target_position = (displacement * stretch).tolist()
            try:
                result = Ruckig(k, cycle_time).calculate(inp, trajectory)
            except RuckigError as exc:
                result = exc
                continue
            break
        if result in (Result.Working, Result.Finished) and _reaches(trajectory, inp):
            break
    else:
        raise InputError(f"ruckig found no profile from {start.tolist()} to {target.tolist()} "
                         f"(velocities {inp.current_velocity} → {inp.target_velocity}): {str(result).strip()[:200]}")
    cycles = max(int(np.ceil(trajectory.duration / cycle_time - 1e-9)), 1)
    moving_end = target_velocity is not None and np.any(np.asarray(target_velocity) != 0.0)
    if moving_end and abs(trajectory.duration / cycle_time - cycles) > 1e-6:
        # A segment that ends moving must end on a cycle: held at its target for the rest of a cycle
        # it would stand still while the next segment, starting a fraction of a cycle late, moves on
        # — a one-cycle step in the sampled path that the servo turns into an acceleration spike.
        trajectory = _whole_cycles(inp, cycles * cycle_time, cycle_time, trajectory)
        cycles = max(int(np.ceil(trajectory.duration / cycle_time - 1e-9)), 1)
    times = np.arange(cycles + 1) * cycle_time
    offsets, rates, accelerations = sample(trajectory, np.minimum(times, trajectory.duration))
    positions = start + offsets
    positions[0], positions[-1] = start, target
    return Samples(times, positions, rates, accelerations)


def sample(trajectory: Trajectory, times: NDArray[np.float64]
           ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Positions, velocities and accelerations (n, k) of a one-section ruckig trajectory at times (n,) s.

    ``Trajectory.at_time`` for every time at once (``_sample_kernel``), equal to it to the bit
    without a Python call per time.
    """
    profiles = trajectory.profiles[0]
    phases = np.array([p.t for p in profiles], dtype=np.float64)                    # (k, 7) s
    states = np.array([[p.p, p.v, p.a] for p in profiles], dtype=np.float64)       # (k, 3, 8)
    jerks = np.array([p.j for p in profiles], dtype=np.float64)                     # (k, 7)
    brakes = np.array([[p.brake.duration, *p.brake.t] for p in profiles], dtype=np.float64)   # (k, 3)
    brake_states = np.array([[p.brake.p, p.brake.v, p.brake.a, p.brake.j] for p in profiles],
                            dtype=np.float64)                                      # (k, 4, 2)
    out = np.empty((3, len(times), len(profiles)))
    _sample_kernel(np.ascontiguousarray(times, dtype=np.float64), float(trajectory.duration), phases, states, jerks,
                   brakes, brake_states, out)
    return out[0], out[1], out[2]


@njit(cache=True)
def _sample_kernel(times, duration, phases, states, jerks, brakes, brake_states, out):
    """Ruckig's ``at_time`` arithmetic for each time and coordinate, states into out (3, n, k).

    Each coordinate's profile is a brake pre-trajectory (two phases of constant jerk, usually of zero
    duration) and seven phases of constant jerk. A time selects its phase by the phases' running end
    times (ruckig's ``t_sum``, summed in order; the first end greater than the time, ``upper_bound``)
    and the state integrates from the phase's start, p + τ·(v + τ·(a/2 + τ·j/6)). Past a coordinate's
    own end (time synchronisation) and past the duration it continues from its end state at zero jerk.
    """
    k = phases.shape[0]
    ends = np.empty(7)
    for d in range(k):
        ends[0] = phases[d, 0]
        for q in range(1, 7):
            ends[q] = ends[q - 1] + phases[d, q]
        brake = brakes[d, 0]
        for n in range(times.shape[0]):
            tau = times[n]
            if tau >= duration:
                tau -= brake + ends[6]
                p, v, a, j = states[d, 0, 7], states[d, 1, 7], states[d, 2, 7], 0.0
            elif brake > 0.0 and tau < brake:
                phase = 0 if tau < brakes[d, 1] else 1
                if phase == 1:
                    tau -= brakes[d, 1]
                p, v = brake_states[d, 0, phase], brake_states[d, 1, phase]
                a, j = brake_states[d, 2, phase], brake_states[d, 3, phase]
            else:
                if brake > 0.0:
                    tau -= brake
                if tau >= ends[6]:
                    tau -= ends[6]
                    p, v, a, j = states[d, 0, 7], states[d, 1, 7], states[d, 2, 7], 0.0
                else:
                    index = 0
                    while ends[index] <= tau:
                        index += 1
                    if index > 0:
                        tau -= ends[index - 1]
                    p, v, a, j = states[d, 0, index], states[d, 1, index], states[d, 2, index], jerks[d, index]
            out[0, n, d] = p + tau * (v + tau * (a / 2 + tau * j / 6))
            out[1, n, d] = v + tau * (a + tau * j / 2)
            out[2, n, d] = a + tau * j


def _whole_cycles(inp: InputParameter, duration: float, cycle_time: float, fallback: Trajectory) -> Trajectory:
    """The same state-to-state profile stretched to ``duration`` (a whole number of cycles) with
    ruckig's minimum duration; ``fallback`` if no synchronisation gives exactly that."""
    inp.minimum_duration = duration
    inp.duration_discretization = DurationDiscretization.Continuous
    for sync in (Synchronization.Phase, Synchronization.Time):
        inp.synchronization = sync
        trajectory = Trajectory(inp.degrees_of_freedom)
        try:
            result = Ruckig(inp.degrees_of_freedom, cycle_time).calculate(inp, trajectory)
        except RuckigError:
            continue
        if (result in (Result.Working, Result.Finished) and abs(trajectory.duration - duration) < 1e-9
                and _reaches(trajectory, inp)):
            return trajectory
    return fallback


def _reaches(trajectory: Trajectory, inp: InputParameter) -> bool:
    """True if the profile ends on its target state (see the module docstring: ruckig 0.19)."""
    position, velocity, _ = trajectory.at_time(trajectory.duration)
    target_position, target_velocity = inp.target_position, inp.target_velocity
    tolerance = 1e-9 * max(1.0, max(abs(x) for x in target_position))
    # Six numbers each: plain comparisons (a NaN compares False) cost a fraction of np.allclose.
    return (all(abs(x - y) <= tolerance for x, y in zip(position, target_position))
            and all(abs(x - y) <= tolerance for x, y in zip(velocity, target_velocity)))
