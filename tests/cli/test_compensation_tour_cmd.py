"""`hexaband compensation` and `hexaband tour` (the kinematics tour on the model)."""

from __future__ import annotations


def test_compensation_json(invoke_json):
    code, data = invoke_json("compensation", "--samples", "200")
    assert code == 0
    assert data["samples"] == 200 and data["seed"] == 0
    levels = {row["level"]: row for row in data["levels"]}
    assert set(levels) == {"ideal", "winding"}
    for row in levels.values():
        assert row["band_error_max_mm"] >= row["band_error_rms_mm"] > 0.0
        assert row["position_error_max_mm"] > 0.0 and row["unsolved"] == 0
    # Winding compensation removes most of the ideal model's error.
    assert levels["winding"]["band_error_max_mm"] < levels["ideal"]["band_error_max_mm"]


def test_compensation_against_the_elastic_model_reports_what_full_leaves(invoke_json):
    code, data = invoke_json("compensation", "--samples", "100", "--reference", "elastic")
    assert code == 0 and data["reference"] == "elastic"
    levels = {row["level"]: row for row in data["levels"]}
    assert set(levels) == {"ideal", "winding", "full"}
    # The full level leaves only the bands' stretch: micrometres to tens of micrometres, far below
    # what the winding model leaves.
    assert 1e-3 < levels["full"]["position_error_max_mm"] < 0.2
    assert levels["full"]["position_error_max_mm"] < levels["winding"]["position_error_max_mm"] / 5
    assert levels["full"]["unsolved"] == 0


def test_compensation_reference_must_be_known(invoke):
    result = invoke("compensation", "--reference", "ideal")
    assert result.exit_code == 2 and "allowed: full, elastic" in result.output


def test_tour_json(invoke_json):
    code, data = invoke_json("tour")
    assert code == 0
    assert data["all_reachable"] is True and data["poses"] == len(data["rows"]) == 16
    assert data["max_roundtrip_position_error_um"] < 1.0
    assert data["max_ideal_model_position_error_mm"] > 0.0
    assert all(row["fk_converged"] for row in data["rows"])


def test_tour_table(invoke):
    result = invoke("tour")
    assert result.exit_code == 0 and "round trip through the encoders" in result.stdout


def test_help_lists_tour_and_demo(run_entry_point):
    proc = run_entry_point("--help")
    assert proc.returncode == 0
    assert "tour" in proc.stdout and "demo" in proc.stdout
