"""The layers import downwards only: no import cycle among the project's modules (imports
inside functions and under TYPE_CHECKING included: a cycle is a cycle)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = "uav_energy"


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in (SRC / PACKAGE).rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".") if is_pkg else name.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    mod = ".".join([*base, node.module] if node.module else base)
                else:
                    mod = node.module or ""
                targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
            for t in targets:
                if t in modules and t != name:
                    graph[name].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _without_package_inits(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    # a package's __init__ re-exporting its modules, which import siblings through the
    # package, is not a layering cycle: drop the edges into a package from its own modules
    return {
        m: {t for t in deps if not (m.startswith(t + ".") and t != PACKAGE)}
        for m, deps in graph.items()
    }


def test_the_graph_sees_the_imports():
    g = _graph()
    assert "uav_energy.estimator.forecast" in g["uav_energy.estimator.monitor"]
    assert "uav_energy.model.kibam" in g["uav_energy.model.pack"]


def test_no_import_cycles():
    assert _cycles(_without_package_inits(_graph())) == []


def test_the_forecaster_does_not_import_the_monitor():
    assert "uav_energy.estimator.monitor" not in _graph()["uav_energy.estimator.forecast"]


def _imports_of(path: Path, top_level: bool) -> set[str]:
    """Modules ``path`` imports: at module level only, or anywhere (inside functions too)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = tree.body if top_level else list(ast.walk(tree))
    names: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_only_the_betaflight_importer_imports_orangebox_and_only_when_it_reads_a_log():
    # orangebox is GPLv3 and an optional extra: nothing else may need it, and importing the
    # package (or the importer itself) must not
    users = [
        _module_name(p)
        for p in (SRC / PACKAGE).rglob("*.py")
        if "orangebox" in _imports_of(p, top_level=False)
    ]
    assert users == ["uav_energy.importers.betaflight"]
    assert "orangebox" not in _imports_of(SRC / PACKAGE / "importers" / "betaflight.py", True)


def test_model_holds_the_equations_only_the_paper_and_the_files_sit_above_it():
    # issue 16: Section V's experiment, sweeps and claims live in uav_energy.paper and the
    # TOML profile files in uav_energy.profile_file, both above model/; no model module
    # imports them, reads files (tomllib) or sits beside them
    g = _graph()
    model = {m: deps for m, deps in g.items() if m.startswith("uav_energy.model")}
    assert "uav_energy.model.kibam" in model  # the graph sees model/
    above = {"uav_energy.paper", "uav_energy.profile_file"}
    leaks = {
        m: sorted(d for d in deps if any(d == a or d.startswith(a + ".") for a in above))
        for m, deps in model.items()
    }
    assert {m: d for m, d in leaks.items() if d} == {}
    readers = [
        _module_name(p)
        for p in (SRC / PACKAGE / "model").rglob("*.py")
        if "tomllib" in _imports_of(p, top_level=False)
    ]
    assert readers == []
    assert "uav_energy.paper.experiment" in g
    assert not (SRC / PACKAGE / "model" / "paper.py").exists()
