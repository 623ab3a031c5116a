"""On the twin, a shaped move leaves less residual platform vibration than the unshaped move of the same duration.

The dominant mode is measured from a recording of an unshaped move (a fit of a damped sinusoid to
the accelerometer's x channel after the move): 31.4 Hz, ζ ≈ 0.12 on the packaged robot — the
bands' first (x/y sway) mode, 34.2 Hz from K = Jᵀ·diag(k)·J and the platform's mass matrix, pulled
down and damped by the servo loops. Residual vibration is measured in the 0.5 s after the move: the
RMS of the accelerometer's x channel band-passed around the mode (0.6–1.6 f) and the RMS of the
platform's x displacement. Against the unshaped move of the same duration (its limits scaled down
until it lasts as long), measured: ZVD 0.32× (acceleration) and 0.45× (displacement), ZV 0.90× and
0.68× (ZV is not robust to the servo-modified mode; ZVD is). The assertions leave a margin.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from hexaband.analysis.stiffness import modes_at
from hexaband.analysis.modal import fit_decay
from hexaband.motion import (PoseLimits, execute, plan_ptp, plan_ptp_lasting,
                             residual_vibration, shape_plan, shaper)

from .conftest import enabled

STEP = np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.0])          # m: a 20 mm move in x
LIMITS = PoseLimits(0.3, 2.0, 2000.0, 1.0, 20.0, 5000.0)   # brisk: steep acceleration steps excite the mode
WINDOW_S = 0.5


def residual(robot, make_plan):
    """Run a plan on a fresh twin; (plan, accel(x) after the move in m/s², pose(x) after it in m)."""
    ctl = enabled(robot)
    plan = make_plan(ctl.state().pose_command)
    recording = ctl.record(["time", "accel(x)", "pose(x)"])
    execute(ctl, plan)
    ctl.sleep(WINDOW_S)
    recording.stop()
    assert not ctl.faults
    data = recording.data
    t = data["time"] - data["time"][0]
    after = t > plan.duration + 0.002
    return plan, t[after], data["accel(x)"][after], data["pose(x)"][after]


@pytest.fixture(scope="module")
def mode(robot):
    _, t, accel, _ = residual(robot, lambda s: plan_ptp(robot, s, s + STEP, LIMITS))
    model = modes_at(robot, robot.home_pose, drive="brake").frequencies_hz[0]
    freq, damping = fit_decay(t, accel, model)
    return freq, damping, model


def test_the_measured_mode_is_the_bands_first_mode(mode):
    freq, damping, model = mode
    assert model == pytest.approx(34.2, abs=0.5)
    assert 0.8 * model < freq < model and 0.02 < damping < 0.3


@pytest.mark.parametrize("kind, accel_bound, pose_bound", [("zv", 0.97, 0.8), ("zvd", 0.5, 0.6)])
def test_shaped_move_leaves_less_residual_vibration(robot, mode, kind, accel_bound, pose_bound):
    freq, damping, _ = mode
    band = butter(2, [0.6 * freq, 1.6 * freq], btype="band", fs=1.0 / robot.config.controller.cycle_time,
                  output="sos")
    a, t = shaper(kind, freq, damping)
    assert residual_vibration(a, t, freq, damping) < 1e-12
    shaped, _, acc_s, x_s = residual(robot, lambda s: shape_plan(robot, plan_ptp(robot, s, s + STEP, LIMITS), a, t))
    plain, _, acc_u, x_u = residual(robot, lambda s: plan_ptp_lasting(robot, s, s + STEP, shaped.duration, LIMITS))
    assert shaped.ok and plain.ok and plain.duration == pytest.approx(shaped.duration, abs=1.5e-3)
    mode_s, mode_u = np.std(sosfiltfilt(band, acc_s)), np.std(sosfiltfilt(band, acc_u))
    assert mode_u > 0.01                     # m/s²: the unshaped move does leave measurable vibration
    assert mode_s < accel_bound * mode_u
    assert np.std(x_s) < pose_bound * np.std(x_u)
