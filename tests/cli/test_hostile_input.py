"""Every command with hostile input: binary files, directories, missing files, unwritable outputs and
nan/inf/huge/zero/negative numbers. Each gives one clear error (exit code 2, or 1 for a valid but
refused request) naming the argument, never a traceback, and computes nothing first."""

from __future__ import annotations

import pytest

BINARY = b"\xff\xfe\x00bin\x00\x81"
UNWRITABLE = "/proc/hexaband-nope"          # no one can create anything under /proc, not even root


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile")
    out = {"dir": d, "missing": d / "missing.toml"}
    for name in ("bin.toml", "bin.uff", "bin.csv", "bin.h5"):
        (d / name).write_bytes(BINARY)
        out[name] = d / name
    (d / "text.uff").write_text("    -1\n    58\nnot a universal file\n    -1\n", encoding="utf-8")
    out["text.uff"] = d / "text.uff"
    (d / "short.csv").write_text("time,a\n0,1\n0.001,2\n", encoding="utf-8")
    out["short.csv"] = d / "short.csv"
    (d / "inf.toml").write_text('[[steps]]\ntype = "dwell"\nseconds = inf\n', encoding="utf-8")
    out["inf.toml"] = d / "inf.toml"
    return out


def cases(f) -> list[tuple[list[str], str]]:
    """(arguments, text the message must hold): the argument's name, the value or the unit."""
    d, miss, bint = f["dir"], f["missing"], f["bin.toml"]
    pose = ["0", "0", "-600", "0", "0", "0"]
    return [
        (["robot", "validate", bint], "UTF-8"), (["robot", "validate", d], "directory"),
        (["robot", "validate", miss], "no such file"), (["robot", "show", "-r", bint], "UTF-8"),
        (["ik", *pose, "--robot", bint], "UTF-8"), (["ik", *pose, "--robot", d], "directory"),
        (["ik", *pose, "--robot", miss], "no such file"),
        (["ik", "0", "0", "-600", "0", "0", "nan"], "deg"), (["ik", "inf", "0", "-600", "0", "0", "0"], "mm"),
        (["ik", "1e30", "0", "0", "0", "0", "0"], "mm"), (["ik", "-1e30", "0", "0", "0", "0", "0"], "mm"),
        (["ik", "0", "0", "-600", "0", "0"], "give six"), (["ik", "a", "b", "c", "d", "e", "f"], "'a'"),
        (["ik", *pose, "--levl", "full"], "--levl"), (["ik", *pose, "--level", "exact"], "--level"),
        (["ik", *pose, "--jsn"], "--jsn"), (["check", *pose, "--relativ"], "--relativ"),
        (["check", "0", "0", "-600", "inf", "0", "0"], "deg"),
        (["fk", "0", "0", "0", "0", "0", "0"], "mm"), (["fk", "-5", "650", "650", "650", "650", "650"], "mm"),
        (["fk", "nan", "650", "650", "650", "650", "650"], "band 1"),
        (["fk", "100000", "100000", "100000", "100000", "100000", "100000"], "reachable"),
        (["fk", "1.5", "2", "3", "4", "5", "6", "--input", "counts"], "whole"),
        (["fk", "650", "650", "650", "650", "650", "650", "--guess", "1,2"], "--guess"),
        (["fk", "650", "650", "650", "650", "650", "650", "--input", "volts"], "--input"),
        (["compensation", "--samples", "0"], "--samples"), (["compensation", "--samples", "-5"], "--samples"),
        (["compensation", "--samples", "10", "--angle-range", "nan"], "deg"),
        (["compensation", "--position-range", "inf"], "mm"), (["tour", "-r", bint], "UTF-8"),
        (["demo", "--out", UNWRITABLE], "--out"), (["demo", "-r", d], "directory"),
        (["acspl", "--out", f"{UNWRITABLE}/ik.prg"], "--out"), (["acspl", "-r", bint], "UTF-8"),
        (["workspace", "--out", UNWRITABLE], "--out"), (["workspace", "--points", "0"], "--points"),
        (["workspace", "--position-range", "nan"], "mm"), (["workspace", "--centre", "1,2"], "--centre"),
        (["workspace", "--centre", "a,b,c,d,e,f"], "'a'"), (["workspace", "--accel-each", "0"], "m/s²"),
        (["modes", "nan", "0", "0", "0", "0", "0"], "mm"), (["modes", "--out", UNWRITABLE], "--out"),
        (["modes", "--map-points", "-1"], "--map-points"), (["modes", "--drive", "loose"], "--drive"),
        (["modal", f["bin.uff"], "--no-plots"], "UFF"), (["modal", f["text.uff"], "--no-plots"], "UFF"),
        (["modal", d, "--no-plots"], "directory"), (["modal", miss, "--no-plots"], "no such file"),
        (["modal", f["bin.csv"], "--no-plots"], "UTF-8"), (["modal", f["short.csv"], "--no-plots"], "rows"),
        (["modal", f["bin.h5"], "--no-plots"], "HDF5"), (["modal", "--twin", "--passes", "0"], "--passes"),
        (["modal", f["bin.uff"], "--f-min", "nan"], "Hz"), (["modal", "--no-plots"], "--twin"),
        (["modal", f["bin.uff"], "--out", f"{UNWRITABLE}/modes.uff"], "--out"),
        (["run", bint], "UTF-8"), (["run", d], "directory"), (["run", miss], "no such file"),
        (["run", f["inf.toml"], "--dry-run"], "seconds"),
        (["calibrate", f["bin.csv"]], "UTF-8"), (["calibrate", "--synthetic", "--poses", "0"], "--poses"),
        (["calibrate", "--synthetic", "--sigma-position", "nan"], "mm"),
        (["calibrate", "--synthetic", "--out", f"{UNWRITABLE}/robot.toml"], "--out"),
        (["accel-range", "--pose", "1,2,3"], "--pose"), (["accel-range", "--threshold", "0"], "--threshold"),
        (["accel-range", "--plots", UNWRITABLE], "--plots"),
        (["dashboard", "--port", "70000"], "--port"), (["dashboard", "--rate", "0"], "--rate"),
        (["dashboard", "--record-dir", UNWRITABLE], "--record-dir"),
    ]


def test_every_command_refuses_hostile_input_with_one_clear_error(invoke, files):
    problems = []
    for args, must in cases(files):
        result = invoke(*args)
        text = result.output
        why = []
        if result.exit_code not in (1, 2):
            why.append(f"exit code {result.exit_code}")
        if "Traceback" in text or not isinstance(result.exception, (SystemExit, type(None))):
            why.append(f"exception {result.exception!r}")
        if must not in text:
            why.append(f"no {must!r} in {text.strip()[-200:]!r}")
        if why:
            problems.append(f"{' '.join(map(str, args))}: {', '.join(why)}")
    assert not problems, "\n".join(problems)


def test_errors_are_one_line_in_the_users_units(invoke):
    result = invoke("ik", "0", "0", "-600", "0", "0", "nan")
    assert result.exit_code == 2
    assert result.output.strip() == "error: pose C nan deg: give a finite number; allowed -3600 … 3600 deg"
    result = invoke("compensation", "--samples", "10", "--angle-range", "0")
    assert result.output.strip() == "error: --angle-range 0 deg: allowed > 0 deg and ≤ 180 deg"


def test_a_robot_file_with_many_violations_is_a_short_bullet_list(invoke, files, default_text):
    path = files["dir"] / "many.toml"
    path.write_text(default_text.replace("youngs_modulus = 2.0e11", "youngs_modulus = 1e-300"), encoding="utf-8")
    result = invoke("robot", "validate", path)
    lines = result.output.strip().splitlines()
    assert result.exit_code == 2 and lines[0].startswith("error: invalid robot file") and lines[0].endswith(":")
    assert len(lines) == 7 and all(line.startswith("  • bands[") and "youngs_modulus" in line for line in lines[1:])


def test_ik_of_a_pose_without_solution_is_an_error_and_fk_checks_its_pose(invoke, invoke_json):
    far = invoke("ik", "0", "0", "-60000", "0", "0", "0")
    assert far.exit_code == 1 and "unreachable" in far.output and "counts" not in far.output
    code, data = invoke_json("fk", "100000", "100000", "100000", "100000", "100000", "100000")
    assert code == 1 and data["reachable"] is False and data["violations"]
