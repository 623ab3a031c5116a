"""Robot files: any edit of the packaged file gets a clear error naming the field, or gives a robot
whose twin holds at home and makes a small move without a fault — never a traceback."""

from __future__ import annotations

import copy

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings

import hexaband
from hexaband import HexabandError
from hexaband.robot import robot_from_dict

PARSE = settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
# Examples that run the twin: fewer, reported as found (shrinking would re-run the twin many times).
TWIN = settings(max_examples=10, deadline=None, suppress_health_check=list(HealthCheck),
                phases=[Phase.explicit, Phase.generate])

ODD_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, -1e300, 0.5, 2.0, 1e6, "1", "", None, True, [], {}]),
    st.integers(min_value=-10**12, max_value=10**12),
)


def _leaves(node, path=()):
    """Paths of every scalar (or scalar inside a list) of a robot-file dict."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            yield from _leaves(value, path + (k,))
    else:
        yield path


def _edited(raw: dict, path: tuple, value) -> dict:
    out = copy.deepcopy(raw)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


@pytest.fixture(scope="module")
def paths(_default_raw) -> list[tuple]:
    return [p for p in _leaves(_default_raw) if p and p[0] not in ("name", "description")]


def _load(raw: dict):
    """A robot or None (a clear error); anything but a HexabandError fails the test."""
    try:
        return robot_from_dict(raw, source="fuzzed robot file")
    except HexabandError as exc:
        assert str(exc).strip(), "an error without a message"
        return None


@PARSE
@given(data=st.data())
def test_an_edited_field_gets_a_clear_error_or_a_robot(_default_raw, paths, data):
    path = data.draw(st.sampled_from(paths), label="field")
    value = data.draw(ODD_VALUES, label="value")
    robot = _load(_edited(_default_raw, path, value))
    if robot is not None:
        assert np.all(np.isfinite(robot.force_limits)) and np.all(np.isfinite(robot.home_pose))


@TWIN
@given(data=st.data())
def test_an_accepted_robot_holds_at_home_and_moves_without_a_fault(_default_raw, paths, data):
    """The twin of an accepted robot is built, enabled, holds 50 ms and either refuses a 2 mm move with
    a clear error or runs it without latching a fault."""
    path = data.draw(st.sampled_from(paths), label="field")
    factor = data.draw(st.sampled_from([0.0, 0.1, 0.5, 0.9, 1.1, 2.0, 10.0, -1.0]), label="factor")
    raw = _default_raw
    node = raw
    for key in path:
        node = node[key]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        return
    robot = _load(_edited(raw, path, type(node)(node * factor) if isinstance(node, int) else node * factor))
    if robot is None:
        return
    try:
        ctl = hexaband.connect("sim", robot=robot)
    except HexabandError:
        return
    try:
        ctl.enable()
        ctl.sleep(0.05)
        assert ctl.faults == [], f"{path} × {factor}: faults at rest {ctl.faults}"
        try:
            ctl.move_to(robot.home_pose + [0.002, 0, 0, 0, 0, 0])
        except HexabandError:
            return
        ctl.wait(timeout=2.0)
        assert ctl.faults == [], f"{path} × {factor}: the accepted move faulted: {ctl.faults}"
    finally:
        ctl.close()


IMPOSSIBLE = [
    (("band_defaults", "force"), [-5.0, 300.0]),
    (("band_defaults", "thickness"), 0.03),
    (("band_defaults", "youngs_modulus"), 1e-300),
    (("band_defaults", "width"), 1e-300),
    (("platform", "inertia"), [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.075]]),
    (("limits", "hinge_range"), [-10.0, 10.0]),
    (("band_defaults", "zero_offset"), 1e300),
    (("band_defaults", "belt_ratio"), 1e300),
    (("band_defaults", "counts_per_rev"), 1),
]


@pytest.mark.parametrize("path, value", IMPOSSIBLE, ids=[".".join(p) for p, _ in IMPOSSIBLE])
def test_the_issues_impossible_machines_are_refused_with_their_field(_default_raw, path, value):
    with pytest.raises(HexabandError) as refused:
        robot_from_dict(_edited(_default_raw, path, value), source="impossible machine")
    assert path[-1] in str(refused.value)
