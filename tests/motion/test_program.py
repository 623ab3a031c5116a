"""Motion programs: validation errors name the step, the dry run refuses bad steps before motion, runs on the twin."""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hexaband import ConfigError
from hexaband.cli import app
from hexaband.motion import plan_ptp
from hexaband.motion.program import ProgramRefusedError, check_program, load_program, parse_program, run_program

from .conftest import enabled

EXAMPLE = Path(str(resources.files("hexaband") / "programs" / "example.toml"))


def program(*steps, **top):
    return parse_program({"name": "t", **top, "steps": list(steps)})


MOVE = {"type": "move", "pose_mm_deg": [10, 0, 0, 0, 0, 0]}


def test_the_example_program_passes_the_dry_run_and_runs(robot):
    prog = load_program(EXAMPLE)
    ctl = enabled(robot)
    checked = check_program(robot, prog, ctl.state().pose_command)
    kinds = [s.step.type for s in checked.steps]
    assert {"move", "path", "circle", "pivot", "dwell", "wait", "limits", "record"} <= set(kinds)
    seen = []
    result = run_program(ctl, checked, on_progress=lambda step, f: seen.append((step.index, f)))
    assert result.ok and len(result.steps) == len(checked.steps) and not ctl.faults
    assert 0 < result.max_tracking_error_mm < 0.1
    assert {i for i, _ in seen} == set(range(len(checked.steps)))
    dwell = next(r for r in result.steps if r.type == "dwell")
    assert dwell.duration_s == pytest.approx(0.2, abs=1e-9)


@pytest.mark.parametrize("step, where", [
    ({"type": "move", "pose_mm_deg": [1, 2, 3]}, "steps[1] (move).pose_mm_deg"),
    ({"type": "move", "pose_mm_deg": [0] * 6, "speed": 3}, "steps[1] (move).speed"),
    ({"type": "jump"}, "steps[1] (jump)"),
    ({"type": "record", "action": "start"}, "steps[1] (record)"),
    ({"type": "circle", "name": "ring", "radius_mm": -5}, "steps[1] (ring).radius_mm"),
])
def test_schema_errors_name_the_step(step, where):
    with pytest.raises(ConfigError) as info:
        program(MOVE, step)
    assert any(path.startswith(where) for path, _ in info.value.problems), info.value.problems


def test_top_level_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"limits\.translation_velocity_mm_s"):
        program(MOVE, limits={"translation_velocity_mm_s": -1})
    with pytest.raises(ConfigError, match="mode"):
        program(MOVE, mode="both")


@pytest.mark.parametrize("bad, reason", [
    ({"type": "move", "name": "too far", "pose_mm_deg": [0, 0, 0, 40, 0, 0]}, "reachability"),
    ({"type": "path", "poses_mm_deg": [[0, 0, 20, 0, 0, 0], [0, 0, 700, 0, 0, 0]]}, "reachability"),
    ({"type": "record", "action": "stop"}, "no recording"),
    ({"type": "record", "action": "start", "channels": ["speed(x)"]}, "speed(x)"),
    ({"type": "wait", "condition": "READY = = 1", "timeout_s": 1}, "expected a value"),
    ({"type": "circle", "radius_mm": 400}, "reachability"),
])
def test_the_dry_run_catches_each_bad_step(robot, bad, reason):
    prog = program(MOVE, {"type": "dwell", "seconds": 0.1}, bad, MOVE)
    with pytest.raises(ProgramRefusedError) as info:
        check_program(robot, prog)
    (label, reasons), = info.value.failures
    assert label.startswith("steps[2]")
    assert any(reason in r for r in reasons), reasons


def test_refuse_mode_names_the_limit_and_time(robot):
    fast = {"translation_acceleration_mm_s2": 30000, "translation_jerk_mm_s3": 2e6, "translation_velocity_mm_s": 1000}
    prog = program(MOVE, {"type": "move", "name": "dash", "pose_mm_deg": [-30, 20, 20, 0, 0, 0]},
                   on_violation="refuse", limits=fast)
    with pytest.raises(ProgramRefusedError) as info:
        check_program(robot, prog)
    labels = [label for label, _ in info.value.failures]
    assert labels == ["steps[0] (move)", "steps[1] (dash)"]
    assert "band_force" in str(info.value) and "t = " in str(info.value) and "limit" in str(info.value)
    # The same program with scaling passes: each line re-timed where a band limit binds or slowed
    # down as a whole, whichever is faster; either lasts longer than ruckig's refused profile.
    checked = check_program(robot, program(MOVE, {"type": "move", "pose_mm_deg": [-30, 20, 20, 0, 0, 0]}, limits=fast))
    for s in checked.steps:
        plan = s.plans[0]
        refused = plan_ptp(robot, plan.start, plan.end, plan.limits, on_violation="refuse")
        assert plan.ok and 0 < plan.scale <= 1 and not refused.ok and plan.duration > refused.duration


def test_the_dry_run_refuses_what_the_controller_cannot_measure(robot):
    """A program recording the true pose passes on the twin and is refused, before anything moves,
    over the link (which does not measure it)."""
    from hexaband import connect
    from hexaband.link import TwinServer

    prog = program({"type": "record", "action": "start", "channels": ["time", "pose(x)"]}, MOVE,
                   {"type": "record", "action": "stop"})
    check_program(robot, prog, controller=enabled(robot))
    with TwinServer(robot, port=0, realtime=False) as server:
        link = connect(server.url, robot=robot)
        try:
            with pytest.raises(ProgramRefusedError, match="not measured by the acs back end") as info:
                check_program(robot, prog, controller=link)
            assert [label for label, _ in info.value.failures] == ["steps[0] (record)"]
            check_program(robot, program(MOVE, {"type": "circle", "radius_mm": 10}), controller=link)
        finally:
            link.close()


def test_wait_for_a_variable_or_time_out(robot):
    ctl = enabled(robot)
    ctl.programs.immediate("GLOBAL INT READY")
    prog = program({"type": "wait", "condition": "READY", "timeout_s": 0.3}, MOVE)
    checked = check_program(robot, prog, ctl.state().pose_command)
    t0 = ctl.time
    result = run_program(ctl, checked)
    assert not result.ok and len(result.steps) == 1 and "still false" in result.steps[0].message
    assert ctl.time - t0 == pytest.approx(0.3, abs=0.011)
    ctl.programs.immediate("READY = 1")
    result = run_program(ctl, checked)
    assert result.ok and result.steps[0].duration_s < 0.02
    cont = program({"type": "wait", "condition": "READY = 5", "timeout_s": 0.05, "on_timeout": "continue"})
    assert run_program(ctl, check_program(robot, cont, ctl.state().pose_command)).ok


def test_cli_dry_run_and_run_print_json(tmp_path):
    runner = CliRunner()
    out = runner.invoke(app, ["run", str(EXAMPLE), "--controller", "sim", "--dry-run", "--json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.stdout)
    assert data["ok"] and data["dry_run"] and len(data["steps"]) == 10 and "max_tracking_error_mm" in data
    small = tmp_path / "small.toml"
    small.write_text('name = "small"\n[[steps]]\ntype = "move"\npose_mm_deg = [10, 0, 5, 0, 0, 2]\n'
                     '[[steps]]\ntype = "move"\npose_mm_deg = [0, 0, 0, 0, 0, 0]\n', encoding="utf-8")
    out = runner.invoke(app, ["run", str(small), "--json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.stdout)
    assert data["ok"] and [s["ok"] for s in data["steps"]] == [True, True]
    assert math.isfinite(data["max_tracking_error_mm"]) and data["max_tracking_error_mm"] < 0.1


def test_cli_refuses_the_whole_program_naming_the_step(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[steps]]\ntype = "move"\npose_mm_deg = [10, 0, 0, 0, 0, 0]\n'
                   '[[steps]]\ntype = "move"\nname = "into the frame"\npose_mm_deg = [0, 0, 700, 0, 0, 0]\n',
                   encoding="utf-8")
    out = CliRunner().invoke(app, ["run", str(bad), "--json"])
    assert out.exit_code == 1
    data = json.loads(out.stdout)
    assert not data["ok"] and data["steps"][0]["label"] == "steps[1] (into the frame)"
    out = CliRunner().invoke(app, ["run", str(bad)])
    assert out.exit_code == 1 and "into the frame" in out.output and "nothing moved" in out.output


def test_limits_and_record_steps(robot, tmp_path):
    path = tmp_path / "run.h5"
    prog = program({"type": "record", "action": "start", "channels": ["time", "pose(x)"], "path": str(path)},
                   MOVE, {"type": "limits", "translation_velocity_mm_s": 20.0},
                   {"type": "move", "pose_mm_deg": [0, 0, 0, 0, 0, 0]}, {"type": "record", "action": "stop"})
    ctl = enabled(robot)
    checked = check_program(robot, prog, ctl.state().pose_command)
    out, back = checked.steps[1].plans[0], checked.steps[3].plans[0]
    assert back.limits.translation_velocity == pytest.approx(0.02) and back.duration > 2 * out.duration
    assert abs(back.rates[:, 0]).max() <= 0.02 + 1e-12
    result = run_program(ctl, checked)
    assert result.ok
    from hexaband.sim import read_recording

    data, _, _ = read_recording(path)
    assert len(data["time"]) >= round((out.duration + back.duration) / ctl.cycle_time)
    assert max(data["pose(x)"]) == pytest.approx(robot.home_pose[0] + 0.01, abs=1e-4)
    # The record steps say where the data went.
    assert result.steps[0].message == f"recording 2 channel(s) to {path}"
    assert result.steps[-1].message == f"wrote {path} ({len(data['time'])} samples)"


@pytest.mark.parametrize("step, where, words", [
    ({"type": "dwell", "seconds": math.inf}, "steps[0] (dwell).seconds", "finite"),
    ({"type": "dwell", "seconds": math.nan}, "steps[0] (dwell).seconds", "finite"),
    ({"type": "dwell", "seconds": 1e9}, "steps[0] (dwell).seconds", "86400"),
    ({"type": "move", "pose_mm_deg": [1e30, 0, 0, 0, 0, 0]}, "steps[0] (move).pose_mm_deg[0]", "100000"),
    ({"type": "move", "pose_mm_deg": [0, 0, 0, 0, math.inf, 0]}, "steps[0] (move).pose_mm_deg[4]", "finite"),
    ({"type": "circle", "radius_mm": 10.0, "turns": 1e12}, "steps[0] (circle).turns", "1000"),
    ({"type": "wait", "timeout_s": math.inf}, "steps[0] (wait).timeout_s", "finite"),
    ({"type": "pivot", "pivot_mm": [0, 0, 0], "axis": [0, 0, math.nan], "angle_deg": 5}, "steps[0] (pivot).axis[2]",
     "finite"),
])
def test_non_finite_and_out_of_range_values_are_refused_at_load(step, where, words):
    with pytest.raises(ConfigError) as info:
        program(step)
    found = dict(info.value.problems)
    assert where in found and words in found[where], found
    assert "invalid motion program" in str(info.value)


def test_a_program_with_an_infinite_dwell_is_refused_before_the_dry_run(tmp_path):
    bad = tmp_path / "inf.toml"
    bad.write_text('name = "inf"\n[[steps]]\ntype = "dwell"\nseconds = inf\n', encoding="utf-8")
    out = CliRunner().invoke(app, ["run", str(bad), "--dry-run"])
    assert out.exit_code == 2 and "seconds" in out.output and "finite" in out.output
