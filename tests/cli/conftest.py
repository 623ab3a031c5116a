"""Shared helpers for the CLI tests: an in-process runner, JSON output and the real entry point."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable

import pytest
from typer.testing import CliRunner, Result

from hexaband.cli import app
from hexaband.robot import default_robot_path

# The console script installed next to the interpreter (.venv/bin/hexaband).
ENTRY_POINT = Path(sys.executable).with_name("hexaband")


@pytest.fixture(scope="session")
def invoke() -> Callable[..., Result]:
    """``invoke(*args)``: run ``hexaband ARGS`` in-process with typer's CliRunner."""
    runner = CliRunner()

    def run(*args: str) -> Result:
        return runner.invoke(app, [str(a) for a in args])

    return run


@pytest.fixture(scope="session")
def invoke_json(invoke) -> Callable[..., tuple[int, dict[str, Any]]]:
    """``invoke_json(*args)``: run with ``--json`` appended; (exit code, parsed stdout)."""

    def run(*args: str) -> tuple[int, dict[str, Any]]:
        result = invoke(*args, "--json")
        assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
        return result.exit_code, json.loads(result.stdout)

    return run


@pytest.fixture(scope="session")
def run_entry_point() -> Callable[..., subprocess.CompletedProcess]:
    """``run_entry_point(*args)``: the installed ``hexaband`` console script in a subprocess."""
    if not ENTRY_POINT.exists():
        pytest.skip(f"console script {ENTRY_POINT} not installed")

    def run(*args: str) -> subprocess.CompletedProcess:
        env = {**os.environ, "COLUMNS": "200"}
        return subprocess.run([str(ENTRY_POINT), *map(str, args)], capture_output=True, text=True, timeout=120,
                              env=env)

    return run


@pytest.fixture(scope="session")
def default_text() -> str:
    """The packaged robot file's TOML text."""
    return default_robot_path().read_text(encoding="utf-8")


@pytest.fixture(scope="session")
def in_band() -> Callable[[str, int, str], str]:
    """``in_band(text, index, line)``: add a line to the ``index``-th [[bands]] table (0-based)."""

    def add(text: str, index: int, line: str) -> str:
        parts = text.split("[[bands]]")
        assert len(parts) == 7
        head, rest = parts[index + 1].split("\n", 1)
        parts[index + 1] = head + "\n" + line + "\n" + rest
        return "[[bands]]".join(parts)

    return add
