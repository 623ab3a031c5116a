"""`plot`, `acspl run`, `sample-data`, the millimetre hint, output paths and tables off a terminal."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from hexaband.control.recording import read_recording
from hexaband.data import SAMPLES, sample_path
from hexaband.io.channel_plot import display_series, select_channels

TINY = "WAIT 10\nSTOP\n"
COUNT = "GLOBAL INT K\nGLOBAL REAL R\nWHILE K < 5\n  K = K + 1\nEND\nR = K / 2\nSTOP\n"


def test_acspl_run_ends_and_reports_the_globals(invoke, tmp_path):
    (tmp_path / "tiny.prg").write_text(TINY)
    assert invoke("acspl", "run", tmp_path / "tiny.prg").exit_code == 0
    (tmp_path / "count.prg").write_text(COUNT)
    result = invoke("acspl", "run", tmp_path / "count.prg", "--record", tmp_path / "new" / "dir" / "count.h5",
                    "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["ended"] and data["globals"] == {"K": 5, "R": 2.5} and data["samples"] > 5
    recorded, units, period = read_recording(tmp_path / "new" / "dir" / "count.h5")
    assert period == pytest.approx(1e-3) and units["X_APOS"] == "mm" and len(recorded["time"]) == data["samples"]


def test_acspl_run_errors_name_line_and_column(invoke, tmp_path):
    (tmp_path / "bad.prg").write_text("GLOBAL INT K\nK = 1\nK = K +* 2\n")
    result = invoke("acspl", "run", tmp_path / "bad.prg")
    assert result.exit_code == 2 and "bad.prg, line 3, column 8" in result.output and "Traceback" not in result.output
    (tmp_path / "zero.prg").write_text("GLOBAL REAL V\nV = 1\nV = V / 0\n")
    result = invoke("acspl", "run", tmp_path / "zero.prg")
    assert result.exit_code == 1 and "zero.prg, line 3, column 1" in result.output and "?3042" in result.output
    (tmp_path / "loop.prg").write_text("GLOBAL INT K\nWHILE 1\n  K = K + 1\nEND\n")
    result = invoke("acspl", "run", tmp_path / "loop.prg", "--timeout", "0.05")
    assert result.exit_code == 1 and "still running after 0.05 s" in result.output


def test_acspl_without_subcommand_still_writes_the_connect_program(invoke, tmp_path):
    result = invoke("acspl", "--level", "ideal")
    assert result.exit_code == 0 and "CONNECT" in result.stdout
    out = tmp_path / "missing" / "sub" / "robot.prg"          # a file in a missing directory: created
    assert invoke("acspl", "--out", out).exit_code == 0 and "CONNECT" in out.read_text()
    (tmp_path / "afile").write_text("x")
    result = invoke("acspl", "--out", tmp_path / "afile" / "robot.prg")
    assert result.exit_code == 2 and "is a file" in result.output


def test_plot_draws_units_and_names_a_missing_channel(invoke, tmp_path):
    assert invoke("sample-data", "--out", tmp_path / "samples").exit_code == 0
    assert sorted(p.name for p in (tmp_path / "samples").iterdir()) == sorted(SAMPLES)
    run = tmp_path / "samples" / "run.h5"
    result = invoke("plot", run, "accel", "RPOS(0)", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["channels"] == ["accel(x)", "accel(y)", "accel(z)", "RPOS(0)"]
    png = tmp_path / "out" / "plot" / "run.png"           # the default: out/plot/NAME.png where it runs
    assert data["plot"] == "out/plot/run.png" and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = invoke("plot", run, "FPOS(3)")
    assert result.exit_code == 2 and "channel 'FPOS(3)'" in result.output and "RPOS(0)" in result.output


def test_channels_are_shown_in_mm_and_degrees():
    values, unit = display_series(np.array([0.5, -0.25]), "m")
    assert unit == "mm" and values.tolist() == [500.0, -250.0]
    values, unit = display_series(np.array([np.pi]), "rad")
    assert unit == "deg" and values[0] == pytest.approx(180.0)
    assert display_series(np.array([9.0]), "N")[1] == "N"
    recorded = ["time", "X_APOS", "pose(x)", "pose(a)", "FPOS(0)", "MST(0)", "band_force(1)"]
    assert select_channels(recorded, None) == ["X_APOS", "pose(x)", "pose(a)", "FPOS(0)", "band_force(1)"]
    assert select_channels(recorded, ["pose", "APOS"]) == ["pose(x)", "pose(a)", "X_APOS"]


def test_sample_files_are_small_and_packaged():
    sizes = {name: sample_path(name).stat().st_size for name in SAMPLES}
    assert all(0 < size < 400_000 for size in sizes.values()), sizes


def test_a_pose_typed_in_metres_gets_a_millimetre_hint(invoke, invoke_json):
    result = invoke("ik", "0.01", "0", "-0.6", "0", "0", "0")
    assert result.exit_code == 1 and "did you mean millimetres?" in result.output
    assert "hexaband ik 10 0 -600 0 0 0" in result.output
    code, data = invoke_json("check", "0.01", "0", "-0.6", "0", "0", "0")
    assert code == 1 and "millimetres" in data["hint"]
    code, data = invoke_json("check", "0", "0", "1", "0", "0", "0", "--relative")   # a small offset, reachable
    assert code == 0 and data["hint"] is None


def test_tables_are_whole_when_piped(tmp_path):
    # Off a terminal with no COLUMNS rich would assume 80 columns and cut cells to "…".
    env = {k: v for k, v in os.environ.items() if k != "COLUMNS"}
    out = subprocess.run([sys.executable, "-c", "from hexaband.cli import main; main()", "ik", "10", "0", "-600",
                          "0", "0", "-5"], capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "…" not in out.stdout and "motor mm (full)" in out.stdout
    assert max(len(line) for line in out.stdout.splitlines()) > 80


def test_acspl_run_loads_an_exported_program_file(invoke, tmp_path):
    header = "#/ Controller version = 5.00\n#0\nGLOBAL INT K\nK = 2\nSTOP\n#3\nGLOBAL INT K\n"
    (tmp_path / "good.prg").write_text(header + "K = K + 1\nSTOP\n")
    result = invoke("acspl", "run", tmp_path / "good.prg", "--buffer", "3", "--json")
    assert result.exit_code == 0 and json.loads(result.stdout)["globals"] == {"K": 1}
    (tmp_path / "bad.prg").write_text(header + "K = K +* 1\n")
    result = invoke("acspl", "run", tmp_path / "bad.prg")
    assert result.exit_code == 2 and "bad.prg, buffer 3, line 2, column 8" in result.output
