"""The twin-confirmed sweeps from the CLI and the twin-measured Monte-Carlo."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import hexaband as hb
from hexaband.analysis.calibration.montecarlo import MonteCarloSettings, monte_carlo
from hexaband.analysis.workspace.twin import BRAKE, confirm_on_twin, pulse
from hexaband.cli import app


def test_monte_carlo_on_twin_recovers_stiffness():
    settings = MonteCarloSettings(n_poses=12, sigma_position=1e-7, sigma_angle=1e-7,
                                  groups=("zero_offset", "youngs_modulus"), on_twin=True)
    result = monte_carlo(hb.load_robot(), 1, seed=2, settings=settings)
    run = result.runs[0]
    assert run.within_bound and run.converged and 0.3 < run.chi2_per_dof < 3.0
    assert result.as_dict()["fraction_within_bound"] == 1.0


def test_cli_calibrate_monte_carlo():
    out = CliRunner().invoke(app, ["calibrate", "--synthetic", "--runs", "2", "--poses", "12", "--groups",
                                   "zero_offset,core_radius", "--workers", "1", "--json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.output)
    assert data["runs"] == 2 and data["fraction_within_bound"] == 1.0
    assert [r["seed"] for r in data["per_run"]] == [0, 10]


def test_pulse_shape():
    sigma, accel_time = pulse(1e-3)
    acc = np.diff(sigma, 2) / 1e-6
    assert acc.max() == pytest.approx(1.0, rel=1e-6) and acc.min() == pytest.approx(-BRAKE, rel=1e-6)
    assert sigma[0] == 0 and abs(sigma[-1] - sigma[-2]) < 1e-8          # ends at rest
    assert accel_time == pytest.approx(0.04)


def test_twin_check_agrees_with_a_wide_margin():
    # At home ±0.3 m/s² leaves the bands several newtons from their limits: model and twin agree.
    robot = hb.load_robot()
    acc = np.array([[0.3, 0, 0, 0, 0, 0], [0, 0, -0.3, 0, 0, 0]])
    result = confirm_on_twin(robot, robot.home_pose, acc)
    assert np.all(result.model_margin > 1.0) and result.twin_ok.all() and result.agree.all()
    assert np.all(result.twin_force_min >= robot.force_limits[:, 0].max())


def test_cli_workspace_twin_check():
    out = CliRunner().invoke(app, ["workspace", "--points", "5", "--position-range", "100", "--accel-each", "0.5",
                                   "--twin-check", "1", "--workers", "1", "--no-plots", "--json"])
    assert out.exit_code == 0, out.output
    check = json.loads(out.output)["twin_check"]
    assert check["runs"] == 6 and len(check["poses_mm_deg"]) == 1
    assert len(check["twin_ok"][0]) == 6
