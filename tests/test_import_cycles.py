"""No import circle inside ``src/roboagent_study``: every import of every module (top-level, inside a
function, under ``TYPE_CHECKING``) read from the source, and the module graph must have no cycle.

A circle held together by function-local or ``TYPE_CHECKING`` imports still ties the modules together
(one cannot be read, moved or tested without the others), so those count too."""

import ast
from pathlib import Path

import networkx as nx

import roboagent_study

SRC = Path(roboagent_study.__file__).resolve().parents[1]


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(root: Path, package: str) -> nx.DiGraph:
    """module -> the modules of ``package`` it imports (``from x import name`` counts as importing the
    submodule ``x.name`` where that is a module, else ``x``)."""
    modules = {_module_name(p, root): p for p in (root / package).rglob("*.py")}
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for name, path in modules.items():
        here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = ".".join([*here[:len(here) - node.level + 1], *([node.module] if node.module else [])]) \
                    if node.level else node.module
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            else:
                continue
            for target in targets:
                while target and target not in modules:   # a name inside a module: that module
                    target = target.rpartition(".")[0]
                if target and target != name:
                    graph.add_edge(name, target)
    return graph


def cycles(graph: nx.DiGraph) -> list[list[str]]:
    return sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1)


def test_the_package_has_no_import_cycle():
    graph = import_graph(SRC, "roboagent_study")
    assert graph.number_of_nodes() > 50 and graph.number_of_edges() > 100, "the walk found too little"
    assert ("roboagent_study.analysis.claims", "roboagent_study.analysis.config") in graph.edges
    assert cycles(graph) == [], "import cycles (each a set of modules that import each other)"


def test_the_walk_finds_a_circle_through_type_checking_and_local_imports(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "analysis").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "analysis" / "__init__.py").write_text("")
    # the old circle: report imports claims and study; they import report's config for type hints
    (pkg / "analysis" / "report.py").write_text("from .claims import judge\nfrom .study import tables\n")
    (pkg / "analysis" / "claims.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .report import ReportConfig\n")
    (pkg / "analysis" / "study.py").write_text("def f():\n    from pkg.analysis import report\n")
    (pkg / "analysis" / "stats.py").write_text("import math\n")
    assert cycles(import_graph(tmp_path, "pkg")) == [
        ["pkg.analysis.claims", "pkg.analysis.report", "pkg.analysis.study"]]
