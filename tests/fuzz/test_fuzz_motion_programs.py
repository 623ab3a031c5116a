"""Motion programs: any program gets a clear error at load or in its dry run, or runs to its end on
the twin without a fault — a program the dry run accepts never fails half-way."""

from __future__ import annotations

import math

import hypothesis.strategies as st
import pytest
from hypothesis import HealthCheck, Phase, given, settings

import hexaband
from hexaband import HexabandError
from hexaband.motion.program import check_program, parse_program, run_program

LOAD = settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
TWIN = settings(max_examples=5, deadline=None, suppress_health_check=list(HealthCheck),
                phases=[Phase.explicit, Phase.generate])

ODD = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(["1", None, True, [], -0.0]))
SMALL = st.floats(min_value=-30.0, max_value=30.0, allow_nan=False)     # mm or deg from home


def _pose(values) -> st.SearchStrategy:
    return st.lists(values, min_size=6, max_size=6)


def _steps(values, dwell) -> st.SearchStrategy:
    move = st.fixed_dictionaries({"type": st.just("move"), "pose_mm_deg": _pose(values)})
    dwell_step = st.fixed_dictionaries({"type": st.just("dwell"), "seconds": dwell})
    limits = st.fixed_dictionaries({"type": st.just("limits"),
                                    "translation_velocity_mm_s": st.floats(min_value=1.0, max_value=100.0)})
    circle = st.fixed_dictionaries({"type": st.just("circle"), "radius_mm": st.floats(min_value=1.0, max_value=15.0),
                                    "turns": st.sampled_from([0.25, 0.5, -0.5])})
    return st.lists(st.one_of(move, dwell_step, limits, circle), min_size=1, max_size=3)


def _program(raw: dict, robot):
    """The dry run's verdict, or None for a clear error; anything but a HexabandError fails the test."""
    try:
        checked = check_program(robot, parse_program(raw, source="fuzzed program"))
    except HexabandError as exc:
        assert str(exc).strip()
        return None
    return checked


@LOAD
@given(steps=st.lists(st.one_of(st.fixed_dictionaries({"type": st.just("move"), "pose_mm_deg": _pose(ODD)}),
                                st.fixed_dictionaries({"type": st.just("dwell"), "seconds": ODD}),
                                st.dictionaries(st.sampled_from(["type", "seconds", "radius_mm", "frame", "x"]), ODD,
                                                max_size=3)),
                      max_size=3),
       mode=st.sampled_from(["controller", "host", "sideways", 3]))
def test_any_program_gets_a_clear_error_or_a_dry_run(robot, steps, mode):
    checked = _program({"name": "fuzz", "mode": mode, "steps": steps}, robot)
    if checked is not None:
        for item in checked.steps:
            assert item.ok or all(str(p).strip() for p in item.problems)


@TWIN
@given(steps=_steps(SMALL, st.floats(min_value=0.0, max_value=0.1)))
def test_a_program_the_dry_run_accepts_runs_to_its_end_without_a_fault(robot, steps):
    checked = _program({"name": "fuzz", "steps": steps}, robot)
    if checked is None or not checked.ok:
        return
    ctl = hexaband.connect("sim", robot=robot)
    try:
        ctl.enable()
        result = run_program(ctl, checked)
        assert result.ok, [(s.label, s.message) for s in result.steps if not s.ok]
        assert ctl.faults == [], ctl.faults
    finally:
        ctl.close()


@pytest.mark.parametrize("seconds", [math.inf])
def test_a_non_finite_dwell_is_refused_at_load(robot, seconds):
    """The issue's reproduction: ``seconds = inf`` in a dwell passed the dry run and failed mid-run."""
    checked = _program({"name": "fuzz", "steps": [{"type": "dwell", "seconds": seconds}]}, robot)
    assert checked is None or not checked.ok
