"""Robot files of machines that cannot exist are refused, naming the field, the value and the allowed range."""

from __future__ import annotations

import tomllib
import warnings

import pytest

from hexaband import ConfigError
from hexaband.robot import default_robot_path, robot_from_dict


@pytest.fixture(scope="module")
def raw() -> dict:
    return tomllib.loads(default_robot_path().read_text(encoding="utf-8"))


def problems(raw: dict, section: str, key: str, value) -> list[tuple[str, str]]:
    """Set ``section.key`` (section "band_defaults", "platform" or "limits") and return the problems."""
    edited = {**raw, section: {**raw[section], key: value}}
    with pytest.raises(ConfigError) as info:
        robot_from_dict(edited, "edited")
    return info.value.problems


@pytest.mark.parametrize("key, value, field, words", [
    ("force", [-5.0, 300.0], "bands[0].force", ["-5", "> 0"]),
    ("force", [0.0, 300.0], "bands[0].force", ["> 0"]),
    ("youngs_modulus", 1e-300, "bands[0].youngs_modulus", ["1e-300", "1e+08", "Pa"]),
    ("width", 1e-300, "bands[0].width", ["1e-300", "0.0001", "m"]),
    ("thickness", 0.03, "bands[0].thickness", ["0.03", "0.01 m"]),
    ("zero_offset", 1e300, "bands[0]", ["1e+300", "total_length 1.6"]),
    ("belt_ratio", 1e300, "bands[0].belt_ratio", ["1e+300", "0.01", "1000"]),
    ("counts_per_rev", 1, "bands[0].counts_per_rev", ["1 counts/rev", "16"]),
    ("force", [1.0, 1e5], "bands[0]", ["GPa", "3 GPa"]),
])
def test_impossible_bands(raw, key, value, field, words):
    found = dict(problems(raw, "band_defaults", key, value))
    assert field in found, found
    assert all(w in found[field] for w in words), found[field]
    assert len({p for p, _ in problems(raw, "band_defaults", key, value)}) == 6   # all six bands named


def test_band_thicker_than_its_core(raw):
    edited = {**raw, "band_defaults": {**raw["band_defaults"], "core_radius": 0.004, "thickness": 0.006,
                                       "drum_centre": [-0.004, 0.0]}}
    with pytest.raises(ConfigError) as info:
        robot_from_dict(edited, "edited")
    found = dict(info.value.problems)
    assert "thickness 0.006 m must be below core_radius 0.004 m" in found["bands[0]"]


def test_belt_ratio_and_encoder_resolution_a_servo_cannot_use(raw):
    # Each within its own range, together 6e-10 m per count: finer than any servo loop works with.
    found = dict(problems(raw, "band_defaults", "belt_ratio", 250.0))
    assert "m of band per encoder count" in found["bands[0]"]


def test_inertia_breaking_the_triangle_inequality(raw):
    inertia = [[0.040, 0.0, 0.0], [0.0, 0.00004, 0.0], [0.0, 0.0, 0.075]]
    (path, msg), = problems(raw, "platform", "inertia", inertia)
    assert path == "platform" and "triangle inequality" in msg and "0.075" in msg


@pytest.mark.parametrize("value", [[-10.0, 10.0], [-0.5, 3.5]])
def test_hinge_range_beyond_pi(raw, value):
    (path, msg), = problems(raw, "limits", "hinge_range", value)
    assert path == "limits.hinge_range" and "3.14159" in msg and f"{value[1]:g}" in msg


def test_the_packaged_robot_is_plausible(raw):
    robot_from_dict(raw, "packaged")


@pytest.mark.parametrize("edit, field, words", [
    (lambda r: r.update(gravity=[0.0, 0.0, -1e200]), "gravity", ["-1e+200", "-100 … 100 m/s²"]),
    (lambda r: r.update(home_pose=[5000.0, 0.0, 0.5, 0.0, 0.0, 0.0]), "home_pose", ["5000", "±1000 m", "±2π"]),
    (lambda r: r["bands"][2].update(base_joint=[1e154, 0.0, 0.0]), "bands[2].base_joint", ["1e+154", "1000 m"]),
    (lambda r: r["bands"][0].update(hinge_axis=[1e300, 0.0, 1.0]), "bands[0].hinge_axis", ["1e+300", "1e+06"]),
    (lambda r: r.update(platform={**r["platform"], "inertia": [[1e160, 0, 0], [0, 1e160, 0], [0, 0, 1e160]]}),
     "platform.inertia", ["1e+160", "kg·m²"]),
])
def test_magnitudes_beyond_any_machine_are_named_before_the_geometry_overflows(edit, field, words):
    edited = tomllib.loads(default_robot_path().read_text(encoding="utf-8"))
    edit(edited)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)      # no overflow on the way to the message
        with pytest.raises(ConfigError) as info:
            robot_from_dict(edited, "edited")
    found = {p: m for p, m in info.value.problems if p.startswith(field)}
    assert found, info.value.problems
    assert any(all(w in m for w in words) for m in found.values()), found
