"""Workspace grids: volumes of cases known in closed form, agreement with `check`, dynamic force
feasibility by hand, slices, and the `workspace` and `modes` commands."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import hexaband as hb
from hexaband.analysis.workspace import (DYNAMIC, centred_axis, constant_orientation_workspace, dynamic_band_forces,
                                         grid_volume, orientation_workspace, position_grid)
from hexaband.cli import app
from hexaband.errors import InputError


@pytest.fixture(scope="module")
def ws_robot():
    return hb.load_robot()


def test_fully_reachable_box_has_the_box_volume(ws_robot):
    h = ws_robot.home_pose
    x, y, z = (centred_axis(h[k], 0.02, 8) for k in range(3))
    ws = constant_orientation_workspace(ws_robot, x, y, z)
    assert ws.ok.all() and ws.fraction == 1.0
    assert ws.volume == pytest.approx(0.04 ** 3, rel=1e-12)
    assert ws.poses.shape == (8, 8, 8, 6)


def test_grid_volume_of_a_ball():
    axis = centred_axis(0.0, 1.0, 120)
    X, Y, Z = np.meshgrid(axis, axis, axis, indexing="ij")
    inside = X**2 + Y**2 + Z**2 <= 0.8**2
    cell = np.full(3, axis[1] - axis[0])
    assert grid_volume(inside, cell) == pytest.approx(4 / 3 * np.pi * 0.8**3, rel=5e-3)


def test_grid_agrees_with_check_pose_by_pose(ws_robot):
    h = ws_robot.home_pose
    x, y, z = centred_axis(h[0], 0.25, 7), centred_axis(h[1], 0.25, 6), centred_axis(h[2], 0.25, 5)
    ws = constant_orientation_workspace(ws_robot, x, y, z, orientation=[0.1, 0.0, 0.05])
    verdict = ws_robot.check(position_grid(x, y, z, [0.1, 0.0, 0.05]))
    np.testing.assert_array_equal(ws.ok, verdict.ok)
    assert 0 < ws.ok.sum() < ws.ok.size
    for name, flags in verdict.violations.items():
        per_pose = flags if flags.shape == ws.ok.shape else flags.any(axis=-1)
        np.testing.assert_array_equal(ws.violations[name], per_pose)
    assert not ws.violations[DYNAMIC].any()
    index, plane = ws.slice("y", h[1])
    np.testing.assert_array_equal(plane, ws.ok[:, index, :])


def test_vertical_acceleration_scales_the_tensions_and_free_fall_is_infeasible(ws_robot):
    """At home, accelerating up by a_z needs the static tensions times (g + a_z)/g."""
    robot, h = ws_robot, ws_robot.home_pose
    g = -robot.gravity[2]
    static = robot.check(h).values["band_force"]
    forces = dynamic_band_forces(robot, h, [[0, 0, 3.0, 0, 0, 0], [0, 0, -g, 0, 0, 0]])
    np.testing.assert_allclose(forces[0], static * (g + 3.0) / g, rtol=1e-9)
    np.testing.assert_allclose(forces[1], 0.0, atol=1e-9)
    x, y, z = (centred_axis(h[k], 0.01, 3) for k in range(3))
    falling = constant_orientation_workspace(robot, x, y, z, accelerations=[[0, 0, -g, 0, 0, 0]])
    assert not falling.ok.any() and falling.violations[DYNAMIC].all()
    assert (falling.force_margin < 0).all()
    gentle = constant_orientation_workspace(robot, x, y, z, accelerations=[[0, 0, 0.5, 0, 0, 0]])
    assert gentle.ok.all()


def test_orientation_workspace_and_progress(ws_robot):
    h = ws_robot.home_pose
    a = centred_axis(0.0, np.radians(40), 9)
    calls = []
    ws = orientation_workspace(ws_robot, h[:3], a, a, a, progress=lambda done, total: calls.append((done, total)))
    assert ws.kind == "orientation" and ws.ok[4, 4, 4]          # no rotation: the home pose
    assert calls[-1] == (ws.ok.size, ws.ok.size)
    assert 0 < ws.volume < (2 * np.radians(40)) ** 3


def test_bad_grids_are_input_errors(ws_robot):
    with pytest.raises(InputError, match="evenly spaced"):
        constant_orientation_workspace(ws_robot, [0, 0.1, 0.3], [0], [-0.6])
    with pytest.raises(InputError, match="accelerations"):
        constant_orientation_workspace(ws_robot, [0], [0], [-0.6], accelerations=[[1, 2, 3]])


def test_workspace_and_modes_commands(tmp_path):
    runner = CliRunner()
    base = ["workspace", "--points", "7", "--position-range", "150", "--out", str(tmp_path), "--json"]
    plain = runner.invoke(app, base)
    assert plain.exit_code == 0, plain.output
    out = json.loads(plain.stdout)
    assert out["poses"] == 343 and 0 < out["reachable"] <= 343 and out["volume_litres"] > 0
    assert len(out["plots"]) == 3 and all((tmp_path / p.split("/")[-1]).exists() for p in out["plots"])
    dynamic = json.loads(runner.invoke(app, base + ["--accel-each", "1.0", "--no-plots"]).stdout)
    assert dynamic["reachable"] < out["reachable"]
    orient = runner.invoke(app, ["workspace", "--kind", "orientation", "--points", "5", "--no-plots", "--json"])
    assert json.loads(orient.stdout)["volume_deg3"] > 0
    bad = runner.invoke(app, ["workspace", "--kind", "sideways"])
    assert bad.exit_code == 2 and "--kind 'sideways'" in bad.output

    modes = runner.invoke(app, ["modes", "--out", str(tmp_path), "--map-points", "5", "--json"])
    assert modes.exit_code == 0, modes.output
    m = json.loads(modes.stdout)
    assert len(m["frequencies_hz"]) == 6 and m["frequencies_hz"] == sorted(m["frequencies_hz"])
    assert (tmp_path / "mode_shapes.png").exists() and (tmp_path / "first_frequency_map.png").exists()
    brake = json.loads(runner.invoke(app, ["modes", "--drive", "brake", "--no-plots", "--json"]).stdout)
    assert brake["frequencies_hz"][0] > m["frequencies_hz"][0]
