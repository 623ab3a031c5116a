"""Every command line of the README runs as shown, and the README stays the entry point (short)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def command_lines(text: str) -> list[tuple[str, bool]]:
    """(command line, may exit 1) for each `hexaband …` line in a fenced block; comments stripped."""
    lines = []
    for block in re.findall(r"^```[^\n]*\n(.*?)^```", text, re.M | re.S):
        for line in block.splitlines():
            if line.startswith("hexaband "):
                command, _, comment = line.partition("#")
                lines.append((command.strip(), "exit code 1" in comment))
    return lines


def test_the_readme_has_command_lines_and_stays_short():
    assert len(command_lines(README)) >= 8
    assert len(README) <= 15_000


@pytest.fixture(scope="module")
def readme_dir(tmp_path_factory):
    """One scratch directory for the README's lines, in order: a line may use what one before it wrote."""
    path = tmp_path_factory.mktemp("readme")
    (path / "src").symlink_to(ROOT / "src")
    return path


@pytest.mark.parametrize("line, may_refuse", command_lines(README), ids=lambda v: str(v)[:40])
def test_readme_command_runs(line, may_refuse, invoke, readme_dir, monkeypatch):
    # Run where the README is read: in a checkout (paths like src/hexaband/robots/default.toml), with
    # outputs (out/...) going to a scratch directory.
    monkeypatch.chdir(readme_dir)
    result = invoke(*shlex.split(line)[1:])
    assert result.exit_code in ((0, 1) if may_refuse else (0,)), f"{line}\n{result.output[-600:]}"
    assert "Traceback" not in result.output and "error:" not in result.output
