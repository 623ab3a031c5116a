"""Robot-file plausibility: wound drums apart, bending inside the elastic limit, a file in metres."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import hexaband
from hexaband.errors import ConfigError
from hexaband.robot.config import load_config

SOURCE = (Path(hexaband.__file__).parent / "robots" / "default.toml").read_text()


def _scaled(match: re.Match) -> str:
    return ", ".join(str(float(x) * 1000) for x in match.group(0).split(","))


@pytest.mark.parametrize("edit, words", [
    (lambda s: s.replace("total_length = 1.6 ", "total_length = 900.0 ", 1), "fully wound drums"),
    (lambda s: s.replace("core_radius = 0.025 ", "core_radius = 0.0011 ", 1).replace(
        "thickness = 0.0002 ", "thickness = 0.001 ", 1), "elastic limit"),
    (lambda s: re.sub(r"(?<=_joint = \[)[^\]]*", _scaled, s), "look like millimetres"),
])
def test_implausible_robot_files_are_refused_with_the_reason(tmp_path, edit, words):
    path = tmp_path / "robot.toml"
    text = edit(SOURCE)
    assert text != SOURCE
    path.write_text(text)
    with pytest.raises(ConfigError, match=words):
        load_config(path)


def test_the_packaged_robot_passes(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(SOURCE)
    load_config(path)
