"""Robot files: every class of bad file gives a ConfigError naming the field path, the value and what is allowed."""

from __future__ import annotations

import re

import numpy as np
import pytest

import hexaband
from hexaband.robot import load_config, robot_from_dict

def edit(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, f"{old!r} is not in the default file exactly once"
    return text.replace(old, new)


def in_band(text: str, index: int, line: str) -> str:
    """Add a line to the ``index``-th [[bands]] table (0-based)."""
    parts = text.split("[[bands]]")
    assert len(parts) == 7
    head, rest = parts[index + 1].split("\n", 1)
    parts[index + 1] = head + "\n" + line + "\n" + rest
    return "[[bands]]".join(parts)


def load_error(tmp_path, text: str) -> hexaband.ConfigError:
    path = tmp_path / "robot.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(hexaband.ConfigError) as info:
        hexaband.load_robot(path)
    err = info.value
    assert isinstance(err, hexaband.HexabandError)
    assert err.source == str(path) and str(path) in str(err)
    return err


def message(err: hexaband.ConfigError, path: str) -> str:
    """The problem reported at exactly ``path``; fails if there is none."""
    found = [m for p, m in err.problems if p == path]
    assert found, f"no problem at {path!r}; got {err.problems}"
    assert f"{path}: {found[0]}" in str(err)
    return found[0]


def test_default_file_loads(default_text, tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(default_text, encoding="utf-8")
    robot = hexaband.load_robot(path)
    assert robot.config == load_config(hexaband.robot.default_robot_path())


# ----- unknown keys ------------------------------------------------------------------------------

def test_unknown_top_level_key(default_text, tmp_path):
    err = load_error(tmp_path, 'colour = "red"\n' + default_text)
    msg = message(err, "colour")
    assert "unknown key" in msg
    for allowed in ("home_pose", "platform", "limits", "band_defaults", "bands"):
        assert allowed in msg, f"the message should list the allowed keys: {msg!r}"


def test_unknown_key_in_band(default_text, tmp_path):
    err = load_error(tmp_path, in_band(default_text, 2, "colour = 1"))
    msg = message(err, "bands[2].colour")
    assert "unknown key" in msg
    for allowed in ("core_radius", "thickness", "hinge_axis"):
        assert allowed in msg, f"the message should list the allowed keys: {msg!r}"


def test_unknown_key_in_band_defaults(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "[band_defaults]\n", "[band_defaults]\ncore_raduis = 0.025\n"))
    msg = message(err, "band_defaults.core_raduis")
    assert "unknown key" in msg and "core_radius" in msg and "thickness" in msg


def test_unknown_key_in_limits(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "[limits]\n", "[limits]\nspeed_max = 1.0\n"))
    assert "unknown key" in message(err, "limits.speed_max")


# ----- shapes ------------------------------------------------------------------------------------

def test_two_vector_where_three_needed(default_text, tmp_path):
    text = edit(default_text, "base_joint = [0.3864, 0.1035, 0.0]", "base_joint = [0.3864, 0.1035]")
    err = load_error(tmp_path, text)
    (path, msg), = err.problems
    assert path.startswith("bands[1].base_joint")
    assert "[0.3864, 0.1035]" in msg
    assert re.search(r"required|3 items", msg)


def test_four_vector_where_three_needed(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "centre_of_mass = [0.0, 0.0, -0.02]",
                                    "centre_of_mass = [0.0, 0.0, -0.02, 1.0]"))
    (path, msg), = err.problems
    assert path == "platform.centre_of_mass"
    assert "at most 3" in msg and "[0.0, 0.0, -0.02, 1.0]" in msg


def test_drum_centre_needs_two(raw):
    raw["bands"][3]["drum_centre"] = [-0.025, 0.0, 0.0]
    with pytest.raises(hexaband.ConfigError) as info:
        robot_from_dict(raw)
    msg = message(info.value, "bands[3].drum_centre")
    assert "at most 2" in msg and "[-0.025, 0.0, 0.0]" in msg


# ----- sizes -------------------------------------------------------------------------------------

def test_zero_core_radius_in_band_defaults(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "core_radius = 0.025 ", "core_radius = 0.0 "))
    assert len(err.problems) == 6
    for i in range(6):
        msg = message(err, f"bands[{i}].core_radius")
        assert "greater than 0" in msg and "(got 0.0)" in msg
        assert "[value from band_defaults]" in msg


def test_negative_thickness_in_one_band(default_text, tmp_path):
    err = load_error(tmp_path, in_band(default_text, 3, "thickness = -0.0002"))
    (path, msg), = err.problems
    assert path == "bands[3].thickness"
    assert "greater than 0" in msg and "-0.0002" in msg
    assert "band_defaults" not in msg


def test_bad_default_overridden_by_bands(default_text, tmp_path):
    text = edit(default_text, "thickness = 0.0002 ", "thickness = -1.0 ")
    for i in range(5):
        text = in_band(text, i, "thickness = 0.0002")
    err = load_error(tmp_path, text)
    (path, msg), = err.problems
    assert path == "bands[5].thickness" and "[value from band_defaults]" in msg and "-1.0" in msg


@pytest.mark.parametrize("value", ["0.0", "-5.0"])
def test_non_positive_mass(default_text, tmp_path, value):
    err = load_error(tmp_path, edit(default_text, "mass = 5.0 ", f"mass = {value} "))
    msg = message(err, "platform.mass")
    assert "greater than 0" in msg and f"(got {value})" in msg


def test_inertia_not_positive_definite(raw):
    raw["platform"]["inertia"] = [[0.04, 0.0, 0.0], [0.0, 0.04, 0.0], [0.0, 0.0, -0.075]]
    with pytest.raises(hexaband.ConfigError) as info:
        robot_from_dict(raw)
    assert "positive-definite" in str(info.value) and "-0.075" in str(info.value)


def test_wrong_type(default_text, tmp_path):
    err = load_error(tmp_path, in_band(default_text, 0, 'width = "wide"'))
    msg = message(err, "bands[0].width")
    assert "valid number" in msg and "'wide'" in msg


# ----- axis vectors ------------------------------------------------------------------------------

def test_zero_hinge_axis(default_text, tmp_path):
    text = edit(default_text, "hinge_axis = [0.0091, -1.0000, 0.0]", "hinge_axis = [0.0, 0.0, 0.0]")
    err = load_error(tmp_path, text)
    msg = message(err, "bands[0].hinge_axis")
    assert "zero length" in msg and "[0.0, 0.0, 0.0]" in msg and "non-zero" in msg


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_hinge_axis(default_text, tmp_path, value):
    err = load_error(tmp_path, edit(default_text, "hinge_axis = [0.0091, -1.0000, 0.0]",
                                    f"hinge_axis = [{value}, -1.0, 0.0]"))
    msg = message(err, "bands[0].hinge_axis[0]")
    assert "finite" in msg and f"(got {float(value)!r})" in msg


def test_non_finite_home_pose(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "home_pose = [0.0, 0.0, -0.6,", "home_pose = [0.0, 0.0, nan,"))
    assert "finite" in message(err, "home_pose[2]")


def test_swivel_reference_along_hinge_axis(raw):
    raw["bands"][0]["swivel_reference"] = [0.0091, -1.0, 0.0]   # the hinge axis itself
    with pytest.raises(hexaband.ConfigError) as info:
        robot_from_dict(raw)
    msg = message(info.value, "bands[0].swivel_reference")
    assert "parallel to the hinge axis" in msg
    assert "[0.0091, -1.0, 0.0]" in msg, f"the message should show the value from the file: {msg!r}"


# ----- ranges ------------------------------------------------------------------------------------

def test_free_length_min_above_max(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "free_length = [0.30, 1.20]", "free_length = [1.20, 0.30]"))
    for i in range(6):
        msg = message(err, f"bands[{i}].free_length")
        assert "min < max" in msg and "[1.2, 0.3]" in msg and "[value from band_defaults]" in msg


def test_force_min_above_max(default_text, tmp_path):
    err = load_error(tmp_path, in_band(default_text, 4, "force = [300.0, 1.0]"))
    (path, msg), = err.problems
    assert path == "bands[4].force" and "min < max" in msg and "[300.0, 1.0]" in msg


@pytest.mark.parametrize("value", ["[0.5, -0.5]", "[0.5, 0.5]"])
def test_hinge_range_min_not_below_max(default_text, tmp_path, value):
    err = load_error(tmp_path, edit(default_text, "hinge_range = [-0.8727, 0.8727]", f"hinge_range = {value}"))
    msg = message(err, "limits.hinge_range")
    assert "min < max" in msg and value in msg


def test_total_length_must_exceed_free_length(raw):
    raw["bands"][2]["total_length"] = 1.0
    with pytest.raises(hexaband.ConfigError) as info:
        robot_from_dict(raw)
    msg = message(info.value, "bands[2]")
    assert "total_length 1.0" in msg and "1.2" in msg


# ----- the set of bands --------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["base_joint", "platform_joint"])
def test_coincident_joints(raw, key):
    raw["bands"][4][key] = list(raw["bands"][1][key])
    with pytest.raises(hexaband.ConfigError) as info:
        robot_from_dict(raw)
    text = str(info.value)
    assert f"bands[1].{key} and bands[4].{key} coincide" in text
    assert str(raw["bands"][1][key]) in text and "1e-6 m apart" in text


def test_duplicate_axes(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "axis = 1\n", "axis = 0\n"))
    text = str(err)
    assert "bands[*].axis" in text and "[0, 0, 2, 4, 5, 6]" in text and "six different" in text


def test_axis_out_of_range(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "axis = 1\n", "axis = 8\n"))
    msg = message(err, "bands[1].axis")
    assert "less than or equal to 7" in msg and "(got 8)" in msg


def test_only_five_bands(default_text, tmp_path):
    text = default_text[:default_text.index("[[bands]]   # band 6")]
    err = load_error(tmp_path, text)
    msg = message(err, "bands")
    assert "at least 6" in msg and "not 5" in msg


def test_seven_bands(default_text, tmp_path):
    last = default_text[default_text.index("[[bands]]   # band 6"):]
    err = load_error(tmp_path, default_text + "\n" + last.replace("axis = 6", "axis = 7"))
    assert "at most 6" in message(err, "bands")


def test_no_bands(raw):
    del raw["bands"]
    with pytest.raises(hexaband.ConfigError) as info:
        robot_from_dict(raw)
    assert "required" in message(info.value, "bands").lower()


# ----- home pose, file level ---------------------------------------------------------------------

def test_home_pose_not_reachable(default_text, tmp_path):
    err = load_error(tmp_path, edit(default_text, "home_pose = [0.0, 0.0, -0.6,", "home_pose = [0.0, 0.0, -1.5,"))
    msg = message(err, "home_pose")
    assert "not reachable" in msg
    assert "free_length: band 1 is 1514.17 mm, allowed [300.00, 1200.00] mm" in msg
    assert "[0.0, 0.0, -1.5, 0.0, 0.0, 0.0]" in msg, f"the value should read as written in the file: {msg!r}"


def test_not_toml(default_text, tmp_path):
    err = load_error(tmp_path, default_text.replace("[platform]", "[platform", 1))
    (path, msg), = err.problems
    assert path == "" and "not valid TOML" in msg and "line 17" in msg


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(hexaband.ConfigError) as info:
        hexaband.load_robot(path)
    assert str(path) in str(info.value) and "cannot read the file" in str(info.value)
    with pytest.raises(hexaband.ConfigError, match="cannot read"):
        hexaband.load_robot(tmp_path)


def test_all_problems_reported_at_once(default_text, tmp_path):
    text = edit(default_text, "mass = 5.0 ", "mass = -1.0 ")
    text = edit(text, "hinge_range = [-0.8727, 0.8727]", "hinge_range = [1.0, -1.0]")
    text = in_band(text, 5, "width = 0.0")
    err = load_error(tmp_path, text)
    assert {p for p, _ in err.problems} == {"platform.mass", "limits.hinge_range", "bands[5].width"}



def test_unknown_default_reported_with_other_problems(default_text, tmp_path):
    """A typo in [band_defaults] must not hide the other problems of the file."""
    text = edit(default_text, "[band_defaults]\n", "[band_defaults]\ncore_raduis = 0.025\n")
    text = edit(text, "mass = 5.0 ", "mass = -1.0 ")
    err = load_error(tmp_path, text)
    assert {p for p, _ in err.problems} >= {"band_defaults.core_raduis", "platform.mass"}

def test_omitted_axes_default_to_the_documented_directions(raw, robot):
    """The default file's hinge, swivel and ball axes are the documented defaults, to the 4 digits written."""
    for band in raw["bands"]:
        for key in ("hinge_axis", "swivel_reference", "ball_axis"):
            del band[key]
    derived = robot_from_dict(raw, "no axes")
    np.testing.assert_allclose(derived.hinge_axes, robot.hinge_axes, rtol=0, atol=2e-4)
    np.testing.assert_allclose(derived.swivel_references, robot.swivel_references, rtol=0, atol=2e-4)
    np.testing.assert_allclose(derived.ball_axes, robot.ball_axes, rtol=0, atol=2e-4)
    np.testing.assert_allclose(np.linalg.norm(derived.hinge_axes, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.einsum("ij,ij->i", derived.hinge_axes, derived.swivel_references), 0.0, atol=1e-15)
    assert np.all(np.abs(derived.hinge_axes[:, 2]) < 1e-15)          # horizontal
