"""`hexaband robot show` and `robot validate`, including the error path through the real entry point."""

from __future__ import annotations

import sys

import pytest

from hexaband.cli import main

BAND_KEYS = {"band", "axis", "base_joint_mm", "platform_joint_mm", "hinge_axis", "core_radius_mm",
             "nominal_radius_mm", "thickness_mm", "width_mm", "total_length_mm", "free_length_mm", "force_n",
             "belt_ratio", "counts_per_rev", "direction", "um_per_count", "stiffness_at_home_n_per_um",
             "home_tension_n"}


def test_show_json_has_the_robot_and_six_bands(invoke_json):
    code, data = invoke_json("robot", "show")
    assert code == 0
    assert {"name", "source", "home_pose", "home_reachable", "mass_kg", "limits", "home_condition_number",
            "bands"} <= set(data)
    assert data["home_reachable"] is True
    assert data["home_pose"]["position_mm"] == pytest.approx([0.0, 0.0, -600.0])
    assert len(data["bands"]) == 6
    assert [b["band"] for b in data["bands"]] == [1, 2, 3, 4, 5, 6]
    assert [b["axis"] for b in data["bands"]] == [0, 1, 2, 4, 5, 6]
    for band in data["bands"]:
        assert BAND_KEYS <= set(band)
        lo, hi = band["force_n"]
        assert lo <= band["home_tension_n"] <= hi


def test_show_table(invoke):
    result = invoke("robot", "show")
    assert result.exit_code == 0
    assert "home pose" in result.stdout and "tension at home N" in result.stdout


def test_validate_the_packaged_file(invoke_json, default_text, tmp_path):
    path = tmp_path / "good.toml"
    path.write_text(default_text, encoding="utf-8")
    code, data = invoke_json("robot", "validate", path)
    assert code == 0 and data["valid"] is True and data["source"] == str(path)


def test_validate_a_bad_file_names_the_field(run_entry_point, default_text, in_band, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(in_band(default_text, 2, "thickness = -0.0002"), encoding="utf-8")
    proc = run_entry_point("robot", "validate", path)
    assert proc.returncode == 2, proc.stderr
    message = " ".join(proc.stderr.split())   # undo rich's line wrapping
    assert "error:" in message and "bands[2].thickness" in message and "-0.0002" in message
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_main_prints_input_errors_without_traceback(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["hexaband", "ik", "1", "2", "3", "4", "5"])
    with pytest.raises(SystemExit) as info:
        main()
    assert info.value.code == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "error:" in err and "5 numbers given" in err and "Traceback" not in err
