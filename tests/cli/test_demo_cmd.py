"""`hexaband demo`: one recorded session on the digital twin (several simulated seconds), run once."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hexaband.cli.demo_session import demo_channels
from hexaband.sim import read_recording


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    """(exit code, summary, out directory) of one ``hexaband demo --json --out DIR``."""
    from typer.testing import CliRunner

    from hexaband.cli import app

    out = tmp_path_factory.mktemp("demo")
    result = CliRunner().invoke(app, ["demo", "--json", "--out", str(out)])
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result.exit_code, json.loads(result.stdout), out


def test_demo_runs_faster_than_real_time_without_faults(demo_run):
    code, s, _ = demo_run
    assert code == 0
    assert s["faults"] == [] and s["skipped"] == []
    assert s["realtime_factor"] > 1.0
    assert s["realtime_factor"] == pytest.approx(s["simulated_s"] / s["wall_s"])
    assert s["simulated_s"] > 10.0


def test_demo_tracks_the_command(demo_run):
    _, s, _ = demo_run
    # The true pose sits ~12 µm below the command (bands stretch under gravity) and lags it in motion.
    assert 0.005 < s["max_tracking_error_mm"] < 0.5
    assert s["max_tracking_error_deg"] < 0.1
    assert 0.0 < s["max_following_error_um"] < 100.0
    lo, hi = s["band_force_limits_n"]
    assert lo < s["band_force_min_n"] < s["band_force_max_n"] < hi


def test_demo_runs_every_step(demo_run):
    _, s, _ = demo_run
    steps = s["steps"]
    assert steps[0] == "home" and steps[-1] == "home"
    for name in ("x +40 mm", "x -40 mm", "y +40 mm", "y -40 mm", "z +60 mm", "a +20 deg", "a -20 deg",
                 "b +20 deg", "b -20 deg", "c +20 deg", "c -20 deg"):
        assert name in steps
    assert any(step.startswith("circle r =") for step in steps) and s["circle_samples"] > 1000


def test_demo_writes_the_recording(demo_run):
    _, s, out = demo_run
    path = Path(s["recording"])
    assert path == out / "recording.h5" and path.is_file()
    data, units, period = read_recording(path)
    assert period == pytest.approx(1e-3)
    assert list(data) == demo_channels((0, 1, 2, 4, 5, 6))
    assert len(data["time"]) == s["samples"]
    assert units["X_APOS"] == "mm" and units["A_APOS"] == "deg" and units["pose(a)"] == "rad"
    assert np.all(np.diff(data["time"]) > 0)


def test_demo_writes_the_plots(demo_run):
    _, s, out = demo_run
    plots = [Path(p) for p in s["plots"]]
    names = {p.name for p in plots}
    assert {"pose.png", "motor_positions.png", "band_forces.png", "following_errors.png"} <= names
    for p in plots:
        assert p.parent == out and p.is_file()
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
