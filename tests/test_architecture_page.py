"""The map matches the house: every module and package docs/architecture.md names exists, and every
package of src/hexaband is named there. Source only: no kernel is compiled."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.no_kernels

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "src" / "hexaband"
ENTRY = re.compile(r"^[\w.]+(?:/[\w.]+)*/?$")
DESCRIPTION_COLUMN = 19     # entries start left of it; deeper indentation continues a description


def named_paths() -> list[Path]:
    """Paths of the entries of the page's tree (``name.py``, ``name/``, ``a.py b.py  text``)."""
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    tree = text.split("```")[1].splitlines()
    assert tree and tree[1].strip() == "src/hexaband/", "the page's first block should be the src/hexaband/ tree"
    stack: list[str] = []
    out = []
    for line in tree[2:]:
        indent = len(line) - len(line.lstrip(" "))
        if not line.strip() or indent >= DESCRIPTION_COLUMN or indent < 2:
            continue
        depth = indent // 2 - 1
        head = re.split(r"\s{2,}", line.strip())[0].split()
        if not all(ENTRY.match(tok) for tok in head):
            continue
        del stack[depth:]
        for tok in head:
            out.append(PACKAGE.joinpath(*stack, tok.rstrip("/")))
        if head[-1].endswith("/"):
            stack.append(head[-1].rstrip("/"))
    return out


def test_every_named_module_exists():
    paths = named_paths()
    assert len(paths) > 40
    missing = sorted(str(p.relative_to(PACKAGE)) for p in paths if not p.exists())
    assert not missing, f"docs/architecture.md names what is not there: {missing}"


def test_every_package_is_named():
    named = {p for p in named_paths()}
    packages = sorted(p.parent for p in PACKAGE.rglob("__init__.py") if p.parent != PACKAGE)
    unnamed = [str(p.relative_to(PACKAGE)) for p in packages if p not in named]
    assert not unnamed, f"packages missing from docs/architecture.md: {unnamed}"
