"""Every command line of every page in docs/ runs as written (as test_readme.py does for the README).

A page's command lines run in order, in one scratch directory per page, so a command may use what
an earlier one on the page wrote (``hexaband sample-data`` first, then ``modal sample-data/run.h5``).
Lines are those of fenced blocks that start with ``hexaband `` (run; exit code 0, or 1 where the
line's comment says "exit code 1") or ``$ hexaband `` (an example whose output follows it in the
block: it must not fail with an internal error, and every output line shown must appear in what
the command prints). A marker in a line's comment changes how the test runs it, in plain sight:

* ``[test: add OPTIONS]`` appends OPTIONS (shorter runs: fewer points, passes or axes), so a long
  analysis is still run end to end;
* ``[test: skip, REASON]`` skips the line, reported as skipped with REASON (a command that serves
  until stopped or needs a machine the test does not have); use it sparingly.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted((ROOT / "docs").glob("*.md"))
MARKER = re.compile(r"\[test:\s*(add|skip)\b[,:]?\s*([^\]]*)\]")


@dataclass(frozen=True)
class DocLine:
    page: str
    number: int                 # 1-based line in the page
    command: str                # as written, comment removed
    may_refuse: bool
    add: str = ""
    skip: str = ""
    expected: tuple[str, ...] = ()
    example: bool = False       # a "$ hexaband" line with its output shown

    @property
    def args(self) -> list[str]:
        return shlex.split(self.command)[1:] + shlex.split(self.add)


def _split_comment(line: str) -> tuple[str, str]:
    """(command, comment): the first # outside quotes starts the comment."""
    quote = None
    for i, ch in enumerate(line):
        if ch in "\"'" and quote in (None, ch):
            quote = None if quote else ch
        elif ch == "#" and quote is None:
            return line[:i].strip(), line[i + 1:]
    return line.strip(), ""


def doc_lines(page: Path) -> list[DocLine]:
    """The command lines of one page's fenced blocks, in order."""
    text = page.read_text(encoding="utf-8")
    lines: list[DocLine] = []
    for match in re.finditer(r"^```[^\n]*\n(.*?)^```", text, re.M | re.S):
        start = text.count("\n", 0, match.start(1)) + 1
        block = match.group(1).splitlines()
        for k, raw in enumerate(block):
            example = raw.startswith("$ hexaband ")
            if not (raw.startswith("hexaband ") or example):
                continue
            command, comment = _split_comment(raw.removeprefix("$ "))
            marks = {kind: value.strip() for kind, value in MARKER.findall(comment)}
            expected = ()
            if example:
                follow = []
                for out in block[k + 1:]:
                    if out.startswith(("$ ", "hexaband ")):
                        break
                    follow.append(out.strip())
                expected = tuple(o for o in follow if o)
            lines.append(DocLine(page.name, start + k, command, "exit code 1" in comment, marks.get("add", ""),
                                 marks.get("skip", ""), expected, example))
    return lines


ALL_LINES = [line for page in PAGES for line in doc_lines(page)]


def test_the_docs_have_command_lines():
    assert len(ALL_LINES) >= 15
    assert {line.page for line in ALL_LINES} >= {"analysis.md", "acspl.md", "usage.md"}


def test_markers_are_understood():
    # A marker the pattern does not read would silently change nothing: every "[test:" must parse.
    for page in PAGES:
        for number, raw in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            for found in re.findall(r"\[test:[^\]]*\]", raw):
                assert MARKER.fullmatch(found), f"{page.name}:{number}: marker {found!r} is not [test: add …] or " \
                                                "[test: skip, reason]"


@pytest.fixture(scope="module")
def page_dirs(tmp_path_factory):
    """One scratch directory per page, with src/ of the checkout visible (paths like src/hexaband/...)."""
    dirs: dict[str, Path] = {}

    def get(page: str) -> Path:
        if page not in dirs:
            dirs[page] = tmp_path_factory.mktemp(page.removesuffix(".md"))
            (dirs[page] / "src").symlink_to(ROOT / "src")
        return dirs[page]

    return get


@pytest.mark.parametrize("line", ALL_LINES, ids=lambda v: f"{v.page}:{v.number}:{v.command[9:45]}")
def test_doc_command_runs(line, invoke, page_dirs, monkeypatch):
    if line.skip:
        pytest.skip(f"{line.page}:{line.number} marked: {line.skip}")
    monkeypatch.chdir(page_dirs(line.page))
    result = invoke(*line.args)
    where = f"{line.page}:{line.number}: {line.command} {line.add}".rstrip()
    output = result.output
    assert "Traceback" not in output and "internal error" not in output, f"{where}\n{output[-1500:]}"
    if line.example:
        assert result.exit_code in (0, 1, 2), f"{where}: exit code {result.exit_code}\n{output[-1500:]}"
        squeezed = " ".join(output.split())
        for shown in line.expected:
            assert " ".join(shown.split()) in squeezed, f"{where}: the page shows {shown!r}; it printed:\n{output}"
        return
    allowed = (0, 1) if line.may_refuse else (0,)
    assert result.exit_code in allowed, f"{where}: exit code {result.exit_code}\n{output[-1500:]}"
    assert "error:" not in output, f"{where}\n{output[-1500:]}"
