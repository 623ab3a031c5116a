"""The generated CONNECT program: it compiles, its RPOS are the model's motor lengths, it drives the twin.

Every check runs the generated ACSPL+ text in the twin's program buffers and compares with the
numba band model (``robot.transmission(level).motor_lengths``), for the packaged robot and for a
robot with non-planar joints and a permuted axis mapping.
"""

from __future__ import annotations

import sys
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

import hexaband
from hexaband.acspl import errors as codes
from hexaband.acspl import parse
from hexaband.acspl.generator import NEWTON_MAX_ITERATIONS, generate_connect_program
from hexaband.motion.envelope import safety_envelope
from hexaband.cli import app, main
from hexaband.errors import InputError
from hexaband.robot import default_robot_path, robot_from_dict, sample_poses
from hexaband.sim import engine as E
from hexaband.control.codes import POSE_AXES
from hexaband.units import user_from_pose

LEVELS = ("full", "winding", "ideal", "elastic")
TOLERANCE_MM = 1e-9
N_POSES = 60


def _raw() -> dict:
    return tomllib.loads(default_robot_path().read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def gen_robots() -> dict[str, hexaband.Robot]:
    """The packaged robot; one with non-planar joints (platform and base z vary by band) on axes
    1 0 2 7 5 3; and the packaged robot without model feed-forward in the twin's servo."""
    raw = _raw()
    for band, pz, bz, axis in zip(raw["bands"], [0.03, -0.01, 0.025, -0.02, 0.015, 0.0],
                                  [0.02, -0.015, 0.0, 0.01, -0.02, 0.03], [1, 0, 2, 7, 5, 3]):
        band["platform_joint"][2], band["base_joint"][2], band["axis"] = pz, bz, axis
    plain = _raw()
    plain.setdefault("controller", {})["model_feedforward"] = False
    return {"default": hexaband.load_robot(), "nonplanar": robot_from_dict(raw, "non-planar test robot"),
            "no_model_ff": robot_from_dict(plain, "packaged robot, model_feedforward = false")}


def _running(robot: hexaband.Robot, level: str, enable_first: bool = False):
    """A twin at home running the generated program in buffer 0 (motors disabled unless enable_first)."""
    ctl = hexaband.connect("sim", robot=robot)
    if enable_first:
        ctl.enable()
        ctl.sleep(0.05)
    ctl.load_program(0, generate_connect_program(robot, level))
    ctl.start(0)
    ctl.sleep(0.02)          # the EFAC check and six CONNECT lines take a cycle each
    status = ctl.program_status(0)
    assert status["running"] and status["error"] is None, status
    return ctl


def _set_pose(ctl, pose: np.ndarray) -> None:
    for axis, value in zip(POSE_AXES, user_from_pose(pose)):
        ctl.set_position("APOS", axis, float(value))


def test_program_text_is_general_documented_and_deterministic(gen_robots):
    robot = gen_robots["nonplanar"]
    text = generate_connect_program(robot, "full")
    assert text == generate_connect_program(robot, "full")
    head = text.splitlines()[:5]
    assert any("hexaband" in line for line in head) and any(robot.config.name in line for line in head)
    assert any("model level: full" in line for line in head)
    assert text.count("WHILE 1; BLOCK") == 1 and text.rstrip().endswith("END; END")
    for name in ("C02 =", "C12 =", "C22 =", "ACOS(", "ATAN2(", "EFAC("):
        assert name in text
    for axis in robot.axes:
        assert f"MFLAGS({axis}).#DEFCON = 0" in text
        assert f"CONNECT RPOS({axis}) = 1000 * ML{axis}" in text
        assert f"DEPENDS {axis}, XYZABC" in text
    # Constants with full precision, platform joint z included.
    for value in (robot.motor_reference[0], robot.nominal_radius[3], robot.hinge_axes[2][0],
                  robot.platform_joints[1][2]):
        assert repr(float(abs(value))) in text


@pytest.mark.parametrize("name", ["default", "nonplanar"])
@pytest.mark.parametrize("level", LEVELS)
def test_program_parses_and_compiles(gen_robots, name, level):
    text = generate_connect_program(gen_robots[name], level)
    assert parse(text).statements
    ctl = hexaband.connect("sim", robot=gen_robots[name])
    ctl.load_program(3, text)
    assert ctl.program_status(3)["error"] is None


def test_unknown_level_is_refused(gen_robots):
    with pytest.raises(InputError, match="level 'exact' not known"):
        generate_connect_program(gen_robots["default"], "exact")


@pytest.mark.parametrize("name", ["default", "nonplanar"])
@pytest.mark.parametrize("level", LEVELS)
def test_motor_references_are_the_models_motor_lengths(gen_robots, name, level):
    """At 60 seeded reachable poses (rotations to ±45°) RPOS = motor_lengths(pose)·1000 to 1e-9 mm."""
    robot = gen_robots[name]
    poses = sample_poses(robot, N_POSES, seed=11, position_range=0.2, angle_range=0.8)
    assert np.degrees(np.abs(poses[:, 3:]).max()) > 30.0          # large rotations are in the sample
    want = robot.transmission(level).motor_lengths(poses) * 1e3
    others = [robot.transmission(lv).motor_lengths(poses) * 1e3 for lv in LEVELS if lv != level]
    # The levels differ by far more than the tolerance, so RPOS from the wrong model would fail.
    assert min(np.abs(want - other).max() for other in others) > 1e-3
    ctl = _running(robot, level)
    assert all(ctl.axi[a, E.CONNECT_MODE] == E.CONNECT_EXTERNAL for a in robot.axes)   # the program's CONNECT
    got = np.empty_like(want)
    for k, pose in enumerate(poses):
        _set_pose(ctl, pose)
        ctl.sleep(0.002)
        got[k] = ctl.axr[robot.axes, E.RPOS]
        assert got[k] == pytest.approx([1e3 * ctl.programs.globals[f"ML{a}"] for a in robot.axes], abs=1e-12)
        if level in ("full", "elastic"):
            assert all(0 < ctl.programs.globals[f"NI{a}"] < NEWTON_MAX_ITERATIONS for a in robot.axes)
        if level == "elastic":
            assert all(0 < ctl.programs.globals[f"NE{a}"] < NEWTON_MAX_ITERATIONS for a in robot.axes)
    assert np.abs(got - want).max() <= TOLERANCE_MM
    assert ctl.program_status(0)["running"] and ctl.program_status(0)["error"] is None
    if level == "full":
        # The per-band intermediates are the model's too.
        state = robot.transmission("full").bands(poses[-1])
        g = ctl.programs.globals
        for i, a in enumerate(robot.axes):
            assert g[f"FL{a}"] == pytest.approx(state.free_length[i], abs=1e-12)
            assert g[f"WR{a}"] == pytest.approx(state.wrap_angle[i], abs=1e-12)
            assert g[f"HA{a}"] == pytest.approx(state.hinge_angle[i], abs=1e-12)
            assert g[f"RD{a}"] == pytest.approx(state.radius[i], abs=1e-12)
    if level == "elastic":
        # The statics and the stretch are the model's: tensions to 1e-9 N, stretches to 1e-15 m.
        state = robot.transmission("elastic").bands(poses[-1])
        g = ctl.programs.globals
        assert np.all(state.stretch > 1e-6)
        for i, a in enumerate(robot.axes):
            assert g[f"FT{a}"] == pytest.approx(state.tension[i], abs=1e-9)
            assert g[f"SE{a}"] == pytest.approx(state.stretch[i], abs=1e-15)


def test_efac_mismatch_stops_the_program_before_it_connects(gen_robots):
    raw = _raw()
    raw["bands"][2]["counts_per_rev"] = 2 * raw["band_defaults"]["counts_per_rev"]
    other = robot_from_dict(raw, "band 3 with twice the counts per revolution")
    robot = gen_robots["default"]
    ctl = hexaband.connect("sim", robot=robot)
    ctl.load_program(0, generate_connect_program(other, "full"))
    ctl.start(0)
    ctl.sleep(0.05)
    assert ctl.programs.globals["HXEFAC"] == robot.axes[2] + 1
    assert not ctl.program_status(0)["running"] and ctl.program_status(0)["error"] is None
    assert all(ctl.axi[a, E.CONNECT_MODE] == E.CONNECT_TRANSMISSION for a in robot.axes)   # nothing connected


def test_a_pose_without_solution_stops_the_buffer_and_the_references_hold(gen_robots):
    robot = gen_robots["default"]
    ctl = _running(robot, "full")
    before = ctl.axr[robot.axes, E.RPOS].copy()
    pose = robot.home_pose.copy()
    pose[:3] = robot.base_joints[0] - robot.platform_joints[0]     # joint 1 on its base joint: no geometry
    assert np.isnan(robot.transmission("full").motor_lengths(pose)[0])
    _set_pose(ctl, pose)
    ctl.sleep(0.005)
    status = ctl.program_status(0)
    assert not status["running"] and status["error_code"] == codes.MATH_DOMAIN
    assert np.array_equal(ctl.axr[robot.axes, E.RPOS], before)


def test_elastic_program_puts_the_true_platform_on_the_command(gen_robots):
    """With the elastic program the twin's true pose (its displacement sensors, bands stretched) settles
    within 2 µm and 10 µrad of the command; with the full program the stretch leaves it far off."""
    robot = gen_robots["default"]
    target = robot.home_pose + np.array([0.05, -0.04, 0.03, np.radians(6), np.radians(-5), np.radians(7)])
    errors = {}
    for level in ("full", "elastic"):
        ctl = _running(robot, level)
        ctl.enable()
        ctl.sleep(0.1)
        ctl.move_to(target)
        ctl.wait()
        ctl.sleep(1.0)
        state = ctl.state()
        assert state.faults == [] and ctl.program_status(0)["running"]
        errors[level] = (np.abs(state.pose_true[:3] - target[:3]).max(), np.abs(state.pose_true[3:] - target[3:]).max())
    assert errors["elastic"][0] <= 2e-6 and errors["elastic"][1] <= 10e-6, errors
    assert errors["full"][0] > 5 * errors["elastic"][0], errors


@pytest.mark.parametrize("name", ["default", "no_model_ff"])
def test_move_to_with_the_program_puts_the_platform_there(gen_robots, name):
    robot = gen_robots[name]
    ctl = _running(robot, "full")
    ctl.enable()
    ctl.sleep(0.1)
    target = robot.home_pose + np.array([0.04, 0.03, 0.05, np.radians(10), np.radians(-8), np.radians(12)])
    ctl.move_to(target)
    ctl.wait()
    ctl.sleep(0.5)
    state = ctl.state()
    assert state.faults == []
    assert np.abs(state.pose_feedback[:3] - target[:3]).max() * 1e3 <= 0.05
    assert np.degrees(np.abs(state.pose_feedback[3:] - target[3:]).max()) <= 0.01
    assert ctl.program_status(0)["running"]
    assert all(ctl.axi[a, E.CONNECT_MODE] == E.CONNECT_EXTERNAL for a in robot.axes)


def test_program_starts_while_the_motors_are_enabled_without_a_jump(gen_robots):
    robot = gen_robots["no_model_ff"]
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.sleep(0.05)
    before = ctl.axr[robot.axes, E.RPOS].copy()
    ctl.load_program(0, generate_connect_program(robot, "full"))
    ctl.start(0)
    for _ in range(20):
        ctl.sleep(0.001)
        assert np.abs(ctl.axr[robot.axes, E.RPOS] - before).max() < 1e-9
    assert ctl.faults == [] and ctl.program_status(0)["running"]
    assert all(ctl.axi[a, E.CONNECT_MODE] == E.CONNECT_EXTERNAL for a in robot.axes)


# ----- CLI ----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def gen_cli():
    runner = CliRunner()
    return lambda *args: runner.invoke(app, [str(a) for a in args])


@pytest.mark.parametrize("level", LEVELS)
def test_cli_writes_the_program_file(gen_cli, gen_robots, tmp_path, level):
    out = tmp_path / f"ik_{level}.prg"
    result = gen_cli("acspl", "--level", level, "--out", out)
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    robot = gen_robots["default"]
    assert text == generate_connect_program(robot, level, safety_envelope(robot))
    hexaband.connect("sim", robot=gen_robots["default"]).load_program(0, text)


def test_cli_prints_to_stdout_and_reads_the_robot_file(gen_cli, tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(default_robot_path().read_text(encoding="utf-8").replace("axis = 6", "axis = 7"),
                    encoding="utf-8")
    result = gen_cli("acspl", "--robot", path, "--level", "winding")
    assert result.exit_code == 0, result.output
    robot = hexaband.load_robot(path)
    assert result.stdout == generate_connect_program(robot, "winding", safety_envelope(robot))
    assert "CONNECT RPOS(7) = 1000 * ML7" in result.stdout and f"robot file: {path}" in result.stdout


@pytest.mark.parametrize("args, message", [
    (("--level", "exact"), "--level 'exact' is not a transmission model; allowed: ideal, winding, full, elastic"),
    (("--out", "/dev/null/ik.prg"), "its directory /dev/null: is a file"),
    (("--robot", "/nonexistent.toml"), "--robot /nonexistent.toml: no such file"),
])
def test_cli_errors_are_clear(gen_cli, args, message):
    result = gen_cli("acspl", *args)
    assert result.exit_code == 2 and message in result.output and "Traceback" not in result.output


def test_cli_error_through_main_has_no_traceback(monkeypatch, capsys, tmp_path):
    (tmp_path / "afile").write_text("not a directory")
    monkeypatch.setattr(sys, "argv", ["hexaband", "acspl", "--out", str(tmp_path / "afile" / "ik.prg")])
    with pytest.raises(SystemExit) as exit_info:
        main()
    assert exit_info.value.code == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "error:" in err and "is a file" in err and "Traceback" not in err


def test_cli_creates_the_directory_of_its_output(gen_cli, tmp_path):
    out = tmp_path / "missing" / "sub" / "ik.prg"
    result = gen_cli("acspl", "--out", out)
    assert result.exit_code == 0 and out.read_text(encoding="utf-8").startswith("!")


def test_cli_refuses_a_directory_as_out(gen_cli, tmp_path):
    result = gen_cli("acspl", "--out", tmp_path)
    assert result.exit_code == 2 and "Invalid value for '--out'" in result.output and "is a directory" in result.output
