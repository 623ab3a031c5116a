"""Safe acceleration range (issue 6, item 4): the force bound against a hand calculation, the
double-S profile and the residual model against independent computations, the optimiser's
reproducibility, and the returned optimum checked on the digital twin."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from ruckig import InputParameter, Result, Ruckig, Trajectory
from typer.testing import CliRunner

import hexaband as hb
from hexaband.analysis.accel.dynamics import acceleration_gain, platform_modes
from hexaband.analysis.accel.profile import scurve, scurve_samples
from hexaband.analysis.accel.range import (AccelSettings, axis_directions, force_limited_acceleration, move_residual,
                                           safe_acceleration_range)
from hexaband.analysis.accel.twin import twin_residual, verified_acceleration_range
from hexaband.analysis.accel.vibration import _excitation
from hexaband.cli import app
from hexaband.errors import InputError
from hexaband.motion import residual_vibration, shaper
from hexaband.motion.dynamics import band_tensions
from hexaband.robot import robot_from_dict

G = 9.81


@pytest.fixture(scope="module")
def acc_robot() -> hb.Robot:
    return hb.load_robot()


@pytest.fixture(scope="module")
def acc_symmetric() -> hb.Robot:
    """The packaged robot made exactly symmetric: joints at exact angles, hinge axes mirrored in pairs."""
    raw = hb.load_robot().config.model_dump()
    tb, tp = np.radians([-15, 15, 105, 135, 225, 255]), np.radians([-45, 45, 75, 165, 195, 285])
    b = np.c_[0.4 * np.cos(tb), 0.4 * np.sin(tb), np.zeros(6)]
    p = np.c_[0.15 * np.cos(tp), 0.15 * np.sin(tp), np.full(6, 0.012)]
    h1 = np.cross(np.array(raw["home_pose"][:3]) + p[0] - b[0], [0, 0, -1])
    h1 /= np.linalg.norm(h1)

    def rz(a: float) -> np.ndarray:
        return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

    for i, band in enumerate(raw["bands"]):
        h = rz(np.radians(120 * (i // 2))) @ (h1 if i % 2 == 0 else h1 * [1, -1, 1])
        band.update(base_joint=tuple(b[i]), platform_joint=tuple(p[i]), hinge_axis=tuple(h),
                    swivel_reference=None, ball_axis=None)
    return robot_from_dict(raw, "symmetric")


def test_vertical_force_bound_at_symmetric_home(acc_symmetric):
    robot = acc_symmetric
    home = robot.home_pose
    u_z = robot.transmission("full").bands(home).direction[:, 2]
    assert np.ptp(u_z) < 1e-12                                   # all six bands alike by symmetry
    f0 = robot.mass * G / (6 * abs(u_z[0]))                      # each band carries a sixth of the weight
    f_min, f_max = robot.force_limits[0]
    # Accelerating down at s scales the load to m(g − s): the tensions reach f_min at s = g(1 − f_min/f0);
    # up, they reach f_max at s = g(f_max/f0 − 1).
    limits = force_limited_acceleration(robot, home, [[0, 0, -1, 0, 0, 0], [0, 0, 1, 0, 0, 0]])
    np.testing.assert_allclose(limits, [G * (1 - f_min / f0), G * (f_max / f0 - 1)], rtol=1e-9)
    margin = 1.0
    np.testing.assert_allclose(force_limited_acceleration(robot, home, [[0, 0, -1, 0, 0, 0]], margin),
                               [G * (1 - (f_min + margin) / f0)], rtol=1e-9)
    f_static, gain = acceleration_gain(robot, home, [[0, 0, -1, 0, 0, 0]])
    np.testing.assert_allclose(f_static, f0, rtol=1e-9)
    np.testing.assert_allclose(gain[0], f0 / G, rtol=1e-9)


def test_tension_gain_matches_motion_dynamics(acc_robot):
    # An independent implementation: hexaband.motion.dynamics.band_tensions at rest.
    pose = acc_robot.home_pose + [0.02, -0.01, 0.03, 0.1, -0.05, 0.08]
    directions = axis_directions(pose)
    f0, g = acceleration_gain(acc_robot, pose, directions)
    for k in range(6):
        accel = np.zeros((1, 6))
        accel[0, k] = 2.0                                      # pose-coordinate acceleration, at rest
        static, dynamic = band_tensions(acc_robot, pose[None], np.zeros((1, 6)), accel,
                                        acc_robot.transmission("full").bands(pose[None]))
        np.testing.assert_allclose(static[0], f0, rtol=1e-9)
        np.testing.assert_allclose(dynamic[0], -2.0 * g[k], rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("limits", [(0.03, 0.3, 1.0, 30.0), (0.03, 0.3, 2.0, 8.0), (0.002, 0.3, 1.0, 500.0),
                                    (0.1, 0.2, 5.0, 100.0)])
def test_scurve_is_ruckig_profile(limits):
    distance, v, a, j = limits
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [distance]
    inp.current_velocity, inp.current_acceleration = [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    trajectory = Trajectory(1)
    assert Ruckig(1).calculate(inp, trajectory) in (Result.Working, Result.Finished)
    profile = scurve(distance, v, a, j)
    assert float(profile.duration) == pytest.approx(trajectory.duration, rel=1e-9)
    times = np.linspace(0, trajectory.duration, 37)
    s, sd, sdd = scurve_samples(profile, times)
    expected = np.array([trajectory.at_time(float(t)) for t in times])[:, :, 0]
    np.testing.assert_allclose(np.c_[s, sd, sdd], expected, atol=1e-9 * max(1.0, a))


def test_closed_form_excitation_against_quadrature():
    profile = scurve(0.03, 0.3, 1.3, 40.0)
    durations, jerks = profile.segments()
    lam = np.array([0.02 * 200 + 200j, 0.3 * 900 + 880j])
    t = np.linspace(0.0, float(profile.duration), 400001)
    acc = scurve_samples(profile, t)[2]
    integrand = acc[:, None] * np.exp(lam[None, :] * (t[:, None] - t[-1]))
    expected = np.abs(np.trapezoid(integrand, t, axis=0))
    np.testing.assert_allclose(_excitation(durations, jerks, lam), expected, rtol=1e-6)


def test_shaper_scales_each_mode_by_its_residual_ratio(acc_robot):
    home = acc_robot.home_pose
    modes = platform_modes(acc_robot, home)
    single = replace(modes, frequencies_hz=modes.frequencies_hz[:1], damping=modes.damping[:1],
                     shapes=modes.shapes[:, :1])
    d = axis_directions(home)[0]
    f, z = float(single.frequencies_hz[0]), float(single.damping[0])
    plain = move_residual(acc_robot, home, single, d, 0.03, 0.3, 1.0, 30.0)
    for kind in ("zv", "zvd", "ei"):
        shaped = move_residual(acc_robot, home, single, d, 0.03, 0.3, 1.0, 30.0, kind, (f * 1.1, z))
        assert shaped == pytest.approx(plain * residual_vibration(*shaper(kind, f * 1.1, z), f, z), rel=1e-9)


def test_optimiser_is_reproducible(acc_robot):
    settings = AccelSettings(shapers=("none", "zv"))
    first = safe_acceleration_range(acc_robot, axes=("x", "z"), settings=settings, seed=7, maxiter=12)
    again = safe_acceleration_range(acc_robot, axes=("x", "z"), settings=settings, seed=7, maxiter=12)
    assert first.axes == again.axes
    for row in first.axes:
        assert row.feasible and row.residual <= settings.threshold
        assert 0 < row.acceleration <= min(row.force_limit_positive, row.force_limit_negative)
        assert row.shaper in ("none", "zv")


def test_twin_confirms_returned_optimum(acc_robot):
    settings = AccelSettings()
    result = verified_acceleration_range(acc_robot, axes=("x",), settings=settings, seed=0, maxiter=15)
    row = result.axis("x")
    assert row.feasible and 1 <= row.twin_rounds <= 5
    assert row.twin_residual <= settings.threshold
    # One more, independent twin run of the returned optimum.
    check = twin_residual(acc_robot, "x", settings.distance, settings.velocity, row.acceleration, row.jerk,
                          row.shaper, row.shaper_frequency_hz, row.shaper_damping)
    assert check.residual <= settings.threshold and not check.faults
    f_min, f_max = acc_robot.force_limits[:, 0].max(), acc_robot.force_limits[:, 1].min()
    assert f_min <= check.force_min and check.force_max <= f_max


def test_unreachable_pose_and_bad_axis(acc_robot):
    with pytest.raises(InputError, match="not reachable"):
        safe_acceleration_range(acc_robot, acc_robot.home_pose + [0, 0, 0, 0.9, 0, 0], axes=("x",))
    with pytest.raises(InputError, match="choose from"):
        safe_acceleration_range(acc_robot, axes=("w",))


def test_cli_accel_range_json(tmp_path):
    result = CliRunner().invoke(app, ["accel-range", "--pose", "0,0,-590,0,0,0", "--axes", "x",
                                      "--model-only", "--maxiter", "8", "--plots", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    row = data["axes"][0]
    assert row["axis"] == "x" and row["acceleration_unit"] == "mm/s^2" and row["feasible"]
    assert row["force_limit_positive"] > 100 and data["settings"]["distance_mm"] == 30.0   # mm, not m
    assert data["poses_mm_deg"][0][2] == pytest.approx(-590.0)
    assert len(data["frequencies_hz"]) == 6 and data["twin_checked"] is False
    assert all((tmp_path / name).exists() for name in ("accel_force_limits.png", "accel_residual_x.png"))


def test_a_refused_optimum_is_retried_with_tighter_limits(acc_robot, monkeypatch):
    # The twin checks each move in band space before it runs it; an optimum it refuses is answered
    # with a lower acceleration cap, round after round, never by an exception (or a broken pool).
    import hexaband.analysis.accel.twin as twin
    from hexaband.motion.plan import InfeasibleMotionError

    command, limit, asked = twin._command, 1.1, []

    def refusing(robot, ctl, start, axis, distance, velocity, acceleration, jerk, *rest):
        asked.append(acceleration)
        if acceleration > limit:
            raise InfeasibleMotionError(f"band 6 at 0.99 N along the move (acceleration {acceleration:.3g})", ())
        return command(robot, ctl, start, axis, distance, velocity, acceleration, jerk, *rest)

    monkeypatch.setattr(twin, "_command", refusing)
    row = verified_acceleration_range(acc_robot, axes=("x",), maxiter=5).axis("x")
    assert asked[0] > limit and row.twin_rounds == len(asked) >= 2
    assert all(b <= 0.85 * a + 1e-12 for a, b in zip(asked, asked[1:]) if a > limit)
    assert row.acceleration <= limit and np.isfinite(row.twin_residual)
    assert row.feasible == (row.twin_residual <= AccelSettings().threshold)
