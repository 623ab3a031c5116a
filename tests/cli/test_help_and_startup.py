"""Help that reads at 80 columns (no truncated option names, no <bool> metavars), a start-up that
imports nothing heavy, and the first demo run saying that it compiles."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from hexaband.cli import app

COMMANDS = ["ik", "fk", "check", "compensation", "tour", "demo", "sim-server", "acspl", "workspace", "modes",
            "modal", "run", "calibrate", "accel-range", "dashboard", "ioc", "robot show", "robot validate",
            "acspl run", "plot", "warm", "sample-data"]


def help_text(*command: str) -> str:
    env = {**os.environ, "COLUMNS": "80", "NO_COLOR": "1"}
    proc = subprocess.run([sys.executable, "-c", "from hexaband.cli import main; main()", *command, "--help"],
                          capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_help_reads_at_80_columns(command):
    text = help_text(*command.split())
    assert "<bool>" not in text
    assert text.startswith("Usage: ") and max(len(line) for line in text.splitlines()) <= 80, text
    # Every option of the command appears whole.
    from typer.main import get_command

    cmd = get_command(app)
    for part in command.split():
        cmd = cmd.commands[part]
    for param in cmd.params:
        for name in getattr(param, "opts", []):
            if name.startswith("--"):
                assert name in text, f"{name} missing or cut in `{command} --help`"


def test_the_command_line_imports_nothing_heavy_for_help():
    code = ("import sys; from hexaband.cli import app; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'numba', 'scipy', 'matplotlib', "
            "'h5py', 'fastapi', 'sdypy', 'pyuff'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_one_pose_commands_run_without_numba():
    code = ("import sys; sys.argv = ['hexaband', 'ik', '0', '0', '-600', '0', '0', '0', '--json']\n"
            "from hexaband.cli import main\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('numba' in sys.modules, file=sys.stderr)")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert out.stderr.strip().splitlines()[-1] == "False", out.stderr
    assert '"counts"' in out.stdout


def test_demo_says_when_it_compiles(monkeypatch, invoke, tmp_path):
    from hexaband import HexabandError
    from hexaband.cli import demo_cmd, demo_session

    # numba fixes a kernel's cache folder when its module is imported: ask a fresh interpreter.
    code = "from hexaband.cli.warm_cmd import kernel_cache_cold; print(kernel_cache_cold())"
    env = {**{k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"},
           "NUMBA_CACHE_DIR": str(tmp_path / "empty-cache")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert out.stdout.strip() == "True", out.stderr

    def stop(*args, **kwargs):
        raise HexabandError("stopped by the test after the start-up line")

    monkeypatch.setattr(demo_session, "run_session", stop)
    for cold in (True, False):
        monkeypatch.setattr(demo_cmd, "kernel_cache_cold", lambda cold=cold: cold)
        result = invoke("demo", "--out", tmp_path / "demo", "--no-plots")
        assert result.exit_code == 2 and "stopped by the test" in result.output
        assert ("first run: compiling the twin's numba kernels" in result.output) is cold
