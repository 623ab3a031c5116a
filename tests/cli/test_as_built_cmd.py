"""robot perturb, measure and calibrate's level at the command line: what they write, what they refuse."""

from __future__ import annotations

import numpy as np

import hexaband as hb


def test_perturb_writes_a_machine_within_the_tolerances(invoke_json, tmp_path):
    out = tmp_path / "as_built.toml"
    code, data = invoke_json("robot", "perturb", "--seed", "3", "--out", out)
    assert code == 0 and data["out"] == str(out) and data["seed"] == 3
    assert 0 < data["joint_max_mm"] <= 0.3 and data["zero_offset_max_mm"] <= 0.5
    built, nominal = hb.load_robot(out), hb.load_robot()
    assert not np.array_equal(built.platform_joints, nominal.platform_joints)
    assert "as built" in out.read_text().splitlines()[0]


def test_perturb_names_a_bad_tolerance_file(invoke, tmp_path):
    bad = tmp_path / "tol.toml"
    bad.write_text("[base_joint]\nabsolute = -1\n")
    result = invoke("robot", "perturb", "--tolerances", bad, "--out", tmp_path / "x.toml")
    assert result.exit_code == 2 and "base_joint.absolute" in result.output


def test_measure_and_calibrate_refuse_bad_options(invoke, tmp_path):
    result = invoke("measure", "--poses", "3", "--out", tmp_path / "m.csv")
    assert result.exit_code == 2 and "--poses" in result.output
    csv = tmp_path / "m.csv"
    csv.write_text("counts_1,counts_2,counts_3,counts_4,counts_5,counts_6,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n")
    result = invoke("calibrate", csv, "--level", "winding")
    assert result.exit_code == 2 and "full, elastic, thermal" in result.output
    result = invoke("calibrate", csv, "--plant", hb.robot.default_robot_path())
    assert result.exit_code == 2 and "--twin" in result.output
