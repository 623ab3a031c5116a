"""The one ruckig wrapper (motion.profile) and the quintic time scaling."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.motion import QUINTIC_PEAK_RATE, jerk_limited, quintic

SIX = np.ones(6)


def test_quintic_ends_and_peak_rate():
    tau = np.linspace(0.0, 1.0, 100_001)
    s = quintic(tau)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(s) >= 0.0)
    rate = np.gradient(s, tau)
    assert rate.max() == pytest.approx(QUINTIC_PEAK_RATE, rel=1e-6)
    assert abs(rate[0]) < 1e-6 and abs(rate[-1]) < 1e-6


@pytest.mark.parametrize("start, target", [
    pytest.param([0, 0, -0.6, 0, 0, 0], [0, 0, -0.595, 0, 0, 0], id="short move far from 0"),
    pytest.param([0, 0, 0, 0, 0, 0], [0.01, 0, 0.0050000000000000044, 0, 0, 0], id="exact input ruckig throws on"),
])
def test_moves_ruckig_throws_on_are_planned_and_end_on_the_target(start, target):
    """ruckig 0.19 throws on these ("error in step 1"); planned relative to the start (and stretched by
    1e-12 if need be) they are solved, end exactly on the target and stay on the straight line."""
    start, target = np.array(start, float), np.array(target, float)
    p = jerk_limited(start, target, 0.1 * SIX, 1.0 * SIX, 20.0 * SIX, 1e-3)
    assert np.array_equal(p.poses[0], start) and np.array_equal(p.poses[-1], target)
    travel = target - start
    fraction = (p.poses - start) @ travel / (travel @ travel)
    assert np.abs(p.poses - start - fraction[:, None] * travel).max() < 1e-12
    assert np.all(np.abs(p.rates) <= 0.1 * (1 + 1e-9)) and np.all(np.abs(p.accelerations) <= 1.0 * (1 + 1e-9))
    assert abs(p.times[-1] / 1e-3 - round(p.times[-1] / 1e-3)) < 1e-9


def test_controller_axes_in_user_units():
    """Any number of coordinates in any units: two controller axes in mm, synchronised, whole cycles."""
    p = jerk_limited(np.array([10.0, -5.0]), np.array([50.0, 15.0]), np.array([100.0, 100.0]),
                     np.array([1000.0, 1000.0]), np.array([20000.0, 20000.0]), 1e-3)
    assert p.poses.shape == (len(p.times), 2)
    assert np.allclose(p.poses[-1], [50.0, 15.0]) and np.abs(p.rates).max() <= 100.0 * (1 + 1e-9)
    ratio = (p.poses[1:-1, 1] + 5.0) / 20.0 - (p.poses[1:-1, 0] - 10.0) / 40.0
    assert np.abs(ratio).max() < 1e-9          # phase-synchronised: one straight line


def test_sampled_profiles_equal_ruckig_at_time_to_the_bit():
    """``sample`` gives what ``Trajectory.at_time`` gives, bit for bit, for phase- and time-synchronised
    profiles of 1..6 coordinates, with brake pre-trajectories (start faster than the limits) and at
    times past the duration."""
    from ruckig import (DurationDiscretization, InputParameter, Result, Ruckig, RuckigError, Synchronization,
                        Trajectory)

    from hexaband.motion.profile import sample

    rng = np.random.default_rng(11)
    braked = compared = 0
    for trial in range(60):
        k = int(rng.integers(1, 7))
        vmax = rng.uniform(1.0, 100.0, k)
        inp = InputParameter(k)
        inp.current_position = [0.0] * k
        moving = trial % 3 == 0
        inp.current_velocity = (rng.normal(size=k) * vmax * 1.5 if moving else np.zeros(k)).tolist()
        inp.current_acceleration = (rng.normal(size=k) * 50.0 if moving else np.zeros(k)).tolist()
        inp.target_velocity = (rng.normal(size=k) * vmax * 0.3 if moving else np.zeros(k)).tolist()
        inp.target_acceleration = [0.0] * k
        inp.target_position = (rng.normal(size=k) * rng.choice([1e-3, 1.0, 100.0], size=k)).tolist()
        inp.max_velocity, inp.max_acceleration = vmax.tolist(), rng.uniform(10.0, 1000.0, k).tolist()
        inp.max_jerk = rng.uniform(100.0, 20000.0, k).tolist()
        inp.synchronization = (Synchronization.Phase, Synchronization.Time)[trial % 2]
        inp.duration_discretization = (DurationDiscretization.Discrete, DurationDiscretization.Continuous)[trial // 2 % 2]
        trajectory = Trajectory(k)
        try:
            result = Ruckig(k, 1e-3).calculate(inp, trajectory)
        except RuckigError:
            continue
        if result not in (Result.Working, Result.Finished):
            continue
        braked += any(p.brake.duration > 0 for p in trajectory.profiles[0])
        times = np.minimum(np.arange(int(trajectory.duration / 1e-3) + 4) * 1e-3, trajectory.duration + 2e-3)
        expected = np.array([trajectory.at_time(t) for t in times.tolist()])
        for q, got in enumerate(sample(trajectory, times)):
            assert np.array_equal(got, expected[:, q]), (trial, q)
        compared += 1
    assert compared >= 50 and braked >= 5
