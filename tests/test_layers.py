"""The package's layers: which subpackage may import which.

The robot model, the ACSPL+ language and motion planning stand below the back ends; the Controller
contract (control/) knows no back end, planner or face; the link client never borrows the twin; io
stays below analysis; no two subpackages import each other; nothing outside sim/ reads the twin's
engine; and no two files import each other, however long the loop. Source only: no kernel is compiled.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.no_kernels

ROOT = Path(__file__).resolve().parents[1] / "src" / "hexaband"

#: subpackage -> subpackages (or top-level modules) it must not import
FORBIDDEN = {
    "acspl": {"sim", "link", "console", "cli", "motion", "analysis"},
    "motion": {"sim", "link", "console", "cli", "analysis"},
    "io": {"analysis"},
    "control": {"sim", "link", "console", "cli", "analysis", "motion", "ioc"},
}
#: the robot model imports nothing of hexaband but these
ROBOT_ALLOWED = {"robot", "errors", "units"}


def _imports(path: Path) -> set[str]:
    """Absolute names of the hexaband modules one source file imports."""
    module = path.relative_to(ROOT.parent).with_suffix("").parts
    package = module[:-1]  # the package a relative import starts from (also right for __init__)
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = list(package[: len(package) - node.level + 1]) if node.level else []
            name = ".".join(base + ([node.module] if node.module else [])) if node.level else node.module or ""
            names.add(name)
            names.update(f"{name}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return {n for n in names if n.startswith("hexaband.")}


def _edges() -> list[tuple[str, str, str]]:
    """(importing subpackage, imported subpackage, file relative to the package) for every import."""
    out = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        source = rel.parts[0].removesuffix(".py")
        for name in _imports(path):
            target = name.split(".")[1]
            if target != source:
                out.append((source, target, str(rel)))
    return out


EDGES = _edges()


@pytest.mark.parametrize("source", sorted(FORBIDDEN))
def test_lower_layers_do_not_import_upper_ones(source):
    hits = sorted({f"{rel} imports hexaband.{t}" for s, t, rel in EDGES if s == source and t in FORBIDDEN[source]})
    assert not hits, hits


def test_robot_model_stands_alone():
    hits = sorted({f"{rel} imports hexaband.{t}" for s, t, rel in EDGES if s == "robot" and t not in ROBOT_ALLOWED})
    assert not hits, hits


def test_link_client_does_not_borrow_the_twin():
    hits = sorted({rel for s, t, rel in EDGES if rel.startswith("link/client") and t == "sim"})
    assert not hits, hits


def test_no_two_subpackages_import_each_other():
    pairs = {(s, t) for s, t, _ in EDGES}
    cycles = sorted({tuple(sorted(p)) for p in pairs if (p[1], p[0]) in pairs})
    assert not cycles, cycles


def test_nothing_outside_the_twin_reads_its_engine():
    hits = sorted({rel for path in ROOT.rglob("*.py") for rel in [str(path.relative_to(ROOT))]
                   if not rel.startswith("sim/") and any(n.startswith("hexaband.sim.engine") for n in _imports(path))})
    assert not hits, hits


def _runtime_edges() -> dict[str, set[str]]:
    """File-level import graph (module -> hexaband modules it imports when it runs; imports under
    ``if TYPE_CHECKING`` left out, and a module's own parent packages, which Python has imported
    before it whatever it names)."""
    files = {".".join(p.relative_to(ROOT.parent).with_suffix("").parts).removesuffix(".__init__"): p
             for p in ROOT.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        tree = ast.parse(path.read_text())
        typing_only = {id(n) for node in ast.walk(tree)
                       if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
                       for n in ast.walk(node)}
        package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
        out = set()
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            if isinstance(node, ast.ImportFrom):
                base = package[: len(package) - node.level + 1] if node.level else []
                name = ".".join(base + ([node.module] if node.module else [])) if node.level else node.module or ""
                out.update(c for c in [name] + [f"{name}.{a.name}" for a in node.names] if c in files)
            elif isinstance(node, ast.Import):
                out.update(a.name for a in node.names if a.name in files)
        parents = {".".join(module.split(".")[:k]) for k in range(1, module.count(".") + 1)}
        graph[module] = out - {module} - parents
    return graph


def test_no_import_cycle_between_files():
    graph = _runtime_edges()
    state: dict[str, int] = {}
    cycles = []

    def visit(module: str, trail: list[str]) -> None:
        state[module] = 1
        for other in sorted(graph[module]):
            if state.get(other) == 1:
                cycles.append(trail[trail.index(other):] + [other])
            elif other not in state:
                visit(other, trail + [other])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert not cycles, [" -> ".join(c) for c in cycles[:5]]
