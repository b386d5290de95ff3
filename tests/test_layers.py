"""The package's import graph has no cycle, and no layer imports one above it.

The graph is read with :mod:`ast` from the source of every module of ``hqts/``: absolute and
relative imports, at module level or inside functions; an import under ``if TYPE_CHECKING:``
is left out (it never runs, and a package's face may name its children's types there).
``from hqts.x import y`` is an edge to ``hqts.x.y`` when that is a module, else to ``hqts.x``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "hqts"

#: The layers, lowest first. A module may import its own package and the layers below its
#: own; packages sharing a layer are peers and do not import each other.
LAYERS: list[tuple[str, ...]] = [
    ("hqts.base",),  # errors, tolerances, atomic writes, JSON, redaction: no hqts imports
    ("hqts.model",),  # instance, validation, distances, routes, segments, nearest, generator
    ("hqts.check",),  # the independent checker
    ("hqts.io", "hqts.cqm"),  # readers and writers; the CQM models and samplers
    ("hqts.nl",),  # the NL models (they share the Leap client of cqm.samplers)
    ("hqts.search", "hqts.routing"),  # assignment phase (construction, tabu); routing phase
    ("hqts.pipeline", "hqts.baselines"),  # the solve loop; the other solvers, judged alike
    ("hqts.experiments",),  # runs and their records
    ("hqts.report",),  # HTML pages from runs
    ("hqts.cli",),  # the command line
    ("hqts",),  # the public API (hqts/__init__.py, hqts/__main__.py, hqts/_deprecated.py)
]

#: Imports allowed against the order, with the reason.
EXCEPTIONS: dict[tuple[str, str], str] = {
    ("hqts.cli", "hqts"): "the version string, hqts.__version__",
}


def _modules() -> dict[str, tuple[Path, bool]]:
    mods: dict[str, tuple[Path, bool]] = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        mods[".".join(parts)] = (path, is_pkg)
    return mods


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement that can run, at any depth."""
    found: list[ast.Import | ast.ImportFrom] = []
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        elif isinstance(node, ast.If) and _is_type_checking(node):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of hqts it imports."""
    mods = _modules()

    def resolve(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for name, (path, is_pkg) in mods.items():
        base = name if is_pkg else name.rpartition(".")[0]
        out: set[str | None] = set()
        for node in _imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                out.update(resolve(a.name) for a in node.names if a.name.split(".")[0] == "hqts")
                continue
            if node.level:
                pkg = base
                for _ in range(node.level - 1):
                    pkg = pkg.rpartition(".")[0]
                target = f"{pkg}.{node.module}" if node.module else pkg
            else:
                target = node.module or ""
            if target.split(".")[0] != "hqts":
                continue
            for a in node.names:
                full = f"{target}.{a.name}"
                out.add(full if full in mods else resolve(target))
        out.discard(name)
        graph[name] = {m for m in out if m is not None}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def package_of(module: str) -> str:
    """The package of :data:`LAYERS` a module belongs to (the longest that contains it)."""
    names = [p for layer in LAYERS for p in layer]
    best = max((p for p in names if module == p or module.startswith(p + ".")), key=len)
    return best


def layer_of(package: str) -> int:
    return next(i for i, layer in enumerate(LAYERS) if package in layer)


def test_the_graph_is_read() -> None:
    graph = import_graph()
    # A few edges that must be there, so that an empty graph cannot pass.
    assert "hqts.model.instance" in graph["hqts.io.instance"]
    assert "hqts.search.tabu" in graph["hqts.pipeline.solver"]
    assert "hqts.io.vroom" in graph["hqts.io.instance"]  # inside read_instance


def test_no_import_cycle() -> None:
    assert cycles(import_graph()) == []


def test_every_module_has_a_layer() -> None:
    for module in import_graph():
        package_of(module)  # raises ValueError (max of nothing) when none fits


@pytest.mark.parametrize("layer", range(len(LAYERS)), ids=[" ".join(x) for x in LAYERS])
def test_no_layer_imports_a_higher_one(layer: int) -> None:
    wrong = []
    for module, targets in import_graph().items():
        src = package_of(module)
        if layer_of(src) != layer:
            continue
        for target in sorted(targets):
            dst = package_of(target)
            if dst == src or (src, dst) in EXCEPTIONS:
                continue
            if layer_of(dst) >= layer:
                wrong.append(f"{module} -> {target}")
    assert wrong == []
