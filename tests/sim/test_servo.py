"""One servo axis of the twin driven through a Python CONNECT formula: step response, tracking, wait()."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.sim import engine as E

STEP_MM = 0.002          # 2 µm step of the T axis, fed 1:1 into motor 0's reference
TRACK_MM = 0.05          # 50 µm smooth PTP of the T axis


@pytest.fixture
def t_axis_ctl(ctl):
    """Motor axis 0 (band 1) following axis 3 (T, no motor): RPOS(0) = m0 + APOS(3), enabled and at rest.

    m0 is the motor's feedback before enabling (the drum wound past taut by the band's static
    stretch), so that enabling asks for no motion; the disabled RPOS is the unstretched length,
    about 12 µm away, and taking it would start the test with a step.
    """
    m0 = float(ctl.axr[0, E.FPOS])
    ctl.set_connect(0, lambda apos: m0 + apos[3])
    ctl.enable()
    ctl.sleep(0.05)
    assert not ctl.faults
    assert abs(ctl.axr[0, E.PE]) < 1e-6     # mm: at rest on its reference
    ctl.m0 = m0
    return ctl


def test_formula_drives_motor_reference(t_axis_ctl):
    """RPOS(0) is the formula of APOS(3): the step appears in the motor reference in the same cycle."""
    ctl = t_axis_ctl
    ctl.axr[3, E.APOS] = STEP_MM
    ctl.sleep(0.001)
    assert ctl.axr[0, E.RPOS] == pytest.approx(ctl.m0 + STEP_MM, abs=1e-12)


def test_step_response_overshoot_and_settling(t_axis_ctl, robot, counts_per_metre):
    """A 2 µm reference step: no more than 10 % overshoot, most of the step within 5 ms, within 5 % after
    350 ms and within 2 encoder counts after 500 ms; band 1 stays in its force limits.

    Measured (default robot): overshoot none (peak 0.994 of the step), 0.65–0.70 of the step after
    1–5 ms (the velocity feed-forward of the one-cycle reference ramp), then a creep limited by drum
    stiction: inside ±5 % from 221 ms on, final error 0.25 count. The creep is the servo's P stiffness
    (K_p·K_v ≈ 0.11 N/µm at the band) against the 0.57 N of Coulomb friction: below ~5 µm of error
    only the velocity integrator (8 Hz corner) moves the drum.
    """
    ctl = t_axis_ctl
    start = float(ctl.axr[0, E.FPOS])
    target = ctl.m0 + STEP_MM
    recording = ctl.record(["time", "FPOS(0)", "band_force(1)"])
    t0 = ctl.time
    ctl.axr[3, E.APOS] = STEP_MM
    ctl.sleep(0.5)
    recording.stop()
    t = recording.data["time"] - t0
    y = (recording.data["FPOS(0)"] - start) / (target - start)       # normalised response, 1 = on target
    count_mm = 1e3 / counts_per_metre[0]

    overshoot = y.max() - 1.0
    assert overshoot < 0.10, f"overshoot {overshoot:.1%}"
    assert y[t <= 0.005].max() > 0.5, "the motor should cover most of a 2 µm step within 5 ms"
    late = t >= 0.35
    assert np.all(np.abs(y[late] - 1.0) <= 0.05), f"outside ±5 % after 350 ms: worst {np.abs(y[late] - 1).max():.1%}"
    final_error = abs(recording.data["FPOS(0)"][-1] - target)
    assert final_error <= 2 * count_mm, f"final error {final_error / count_mm:.2f} counts"
    lo, hi = robot.force_limits[0]
    assert lo < recording.data["band_force(1)"].min() and recording.data["band_force(1)"].max() < hi
    assert not ctl.faults


def test_smooth_move_is_tracked_with_small_following_error(t_axis_ctl, robot, counts_per_metre):
    """move_axes([3], [0.05]): motor 0 follows a 50 µm jerk-limited PTP (43 ms) with |PE| < 10 µm
    (measured 6.7 µm: the platform's inertia is not fed forward for a non-pose axis) and ends on
    target within 2 counts 0.5 s later."""
    ctl = t_axis_ctl
    recording = ctl.record(["time", "PE(0)", "FPOS(0)", "RPOS(0)", "band_force(1)"])
    duration = ctl.move_axes([3], [TRACK_MM])
    assert 0.0 < duration < 0.2
    ctl.sleep(duration + 0.5)
    recording.stop()
    d = recording.data
    pe_um = np.abs(d["PE(0)"]) * 1e3
    assert pe_um.max() < 10.0, f"max |PE| {pe_um.max():.2f} µm"
    assert d["RPOS(0)"][-1] == pytest.approx(ctl.m0 + TRACK_MM, abs=1e-9)
    count_mm = 1e3 / counts_per_metre[0]
    assert abs(d["FPOS(0)"][-1] - (ctl.m0 + TRACK_MM)) <= 2 * count_mm
    lo, hi = robot.force_limits[0]
    assert lo < d["band_force(1)"].min() and d["band_force(1)"].max() < hi
    assert not ctl.faults


def test_wait_returns_when_motion_ends_with_a_python_formula(t_axis_ctl):
    """wait() ends at the end of the move, not at its timeout, also while a CONNECT formula is plugged."""
    ctl = t_axis_ctl
    t0 = ctl.time
    duration = ctl.move_axes([3], [TRACK_MM])
    ctl.wait(timeout=2.0)
    assert not ctl.moving
    elapsed = ctl.time - t0
    assert elapsed < duration + 0.01, f"wait() returned after {elapsed:.3f} s for a {duration:.3f} s move"
