"""The runtime import graph of ``hasctl`` (issue 23 item 3): no cycle, no arrow pointing up.

The graph is built from the source with :mod:`ast`, not by importing: every ``import`` and
``from ... import`` anywhere in a module - function bodies included, relative imports
resolved - is an arrow from that module to the module it names (``from pkg import name``
points at ``pkg.name`` when that is a module, else at ``pkg``). Two kinds of import are not
runtime arrows and are skipped: those under ``if TYPE_CHECKING:`` (annotations only) and
those inside ``_repr_*`` display hooks (run by a notebook, never by the package).

The layer order (the one place it is written down; ``docs/architecture.md`` copies it):

    foundation (errors, _toml, fs, _jit, _numba_cache, _lazy, _progress, _testhooks,
                _version, provenance, _plotting)
    < parameters < plant < controllers < simulation < analysis < tuning
    < study, montecarlo < report
    < commands, cli, __main__, _warmup, display, hasctl (the facade)

``display`` renders every result object for a notebook; it is reached only from the
objects' ``_repr_*`` hooks, so it sits on top with the other front ends.

A module may import its own layer or a lower one, never a higher one; within a layer (and
everywhere) the arrows may not close a cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = "hasctl"

# Layer of each top-level part of the package: lower numbers are lower layers.
LAYERS: dict[str, int] = {
    **dict.fromkeys(["errors", "_toml", "fs", "_jit", "_numba_cache", "_lazy", "_progress",
                     "_testhooks", "_version", "provenance", "_plotting", "_deprecation",
                     "requirement_limits", "metric_lists", "output"], 0),
    **dict.fromkeys(["parameters", "parameter_paths"], 1),
    "plant": 2,
    "controllers": 3,
    "simulation": 4,
    "analysis": 5,
    "tuning": 6,
    "study": 7,
    "montecarlo": 7,
    "report": 8,
    **dict.fromkeys(["commands", "cli", "__main__", "_warmup", "display"], 9),
    "": 9,  # the package's own __init__: the public facade over everything
}

# Upward arrows that are allowed, each with its reason (none today).
ALLOWED_UPWARD: frozenset[tuple[str, str]] = frozenset()



# --------------------------------------------------------------------------- the graph


def module_files(src: Path = SRC, package: str = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the package."""
    out = {}
    for path in sorted((src / package).rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return ((isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
            or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _runtime_imports(tree: ast.AST):
    """The Import/ImportFrom nodes that run at runtime (see the module docstring)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                stack.extend(child.orelse)  # the else branch does run
                continue
            if (isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
                    and child.name.startswith("_repr_")):
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child
            stack.append(child)


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(files: dict[str, Path] | None = None,
                 package: str = PACKAGE) -> dict[str, set[str]]:
    """Module -> the package modules it imports at runtime."""
    files = module_files() if files is None else files
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_package = path.name == "__init__.py"
        for node in _runtime_imports(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = _resolve(name, is_package, node)
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in files else base
                           for a in node.names]
            for target in targets:
                # ``import hasctl.a.b`` binds ``hasctl`` but runs ``hasctl.a.b``
                while target and target not in files and "." in target:
                    target = target.rsplit(".", 1)[0]
                if target in files and target != name and (
                        target == package or target.startswith(package + ".")):
                    graph[name].add(target)
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[tuple[str, ...]]:
    """The strongly connected components of more than one module (Tarjan), each sorted.

    A component is the set of modules on some cycle through each other; a self-import is
    not reported (a module importing itself is harmless and never written).
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[tuple[str, ...]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(tuple(sorted(component)))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def layer(module: str, package: str = PACKAGE) -> int:
    """The layer of a package module (its first component after the package name)."""
    rest = module[len(package) + 1:] if module != package else ""
    top = rest.split(".", 1)[0]
    if top not in LAYERS:
        raise KeyError(f"{module} is in no layer: add {top!r} to LAYERS")
    return LAYERS[top]


def upward_arrows(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """Arrows from a module to a module of a higher layer."""
    return sorted((a, b) for a, targets in graph.items() for b in targets
                  if layer(b) > layer(a) and (a, b) not in ALLOWED_UPWARD)


# --------------------------------------------------------------------------- the checks


def test_the_graph_sees_function_body_imports_and_skips_type_checking():
    graph = import_graph()
    # sanity: the walk found the package and some known arrows (a broken walk passes
    # vacuously otherwise)
    assert len(graph) > 100
    assert "hasctl.simulation.engine" in graph["hasctl.simulation.batch"]
    assert "hasctl.plant.layout" in graph["hasctl.plant.linear"]
    # a function-body import (display's renderers are imported inside methods)
    assert "hasctl.parameters" in graph["hasctl.display"]


def test_no_import_cycle():
    cycles = find_cycles(import_graph())
    assert cycles == [], "import cycles (modules on a cycle through each other):\n" + \
        "\n".join(" <-> ".join(c) for c in cycles)


def test_every_module_has_a_layer():
    for module in import_graph():
        layer(module)


def test_no_import_points_up_the_layers():
    up = upward_arrows(import_graph())
    assert up == [], "imports pointing up the layer order:\n" + \
        "\n".join(f"{a} (layer {layer(a)}) -> {b} (layer {layer(b)})" for a, b in up)


# ------------------------------------------------------------- the finder can fail


def test_cycle_finder_on_a_synthetic_graph():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"f"},
             "f": {"e"}, "g": {"g"}}
    assert find_cycles(graph) == [("a", "b", "c"), ("e", "f")]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_graph_builder_on_a_synthetic_package(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "low.py").write_text("def f():\n    from .sub import high\n")
    (pkg / "sub" / "__init__.py").write_text("from . import high\n")
    (pkg / "sub" / "high.py").write_text(
        "from typing import TYPE_CHECKING\nfrom .. import low\n"
        "if TYPE_CHECKING:\n    from ..other import X\n"
        "class R:\n    def _repr_html_(self):\n        from ..other import Y\n")
    (pkg / "other.py").write_text("import pkg.low\n")
    graph = import_graph(module_files(tmp_path, "pkg"), "pkg")
    assert graph["pkg.low"] == {"pkg.sub.high"}  # a function-body import counts
    assert graph["pkg.sub"] == {"pkg.sub.high"}
    assert graph["pkg.sub.high"] == {"pkg.low"}  # TYPE_CHECKING and _repr_ skipped
    assert graph["pkg.other"] == {"pkg.low"}
    assert find_cycles(graph) == [("pkg.low", "pkg.sub.high")]


@pytest.mark.parametrize("name", ["hasctl.nowhere.x"])
def test_a_module_outside_the_layers_is_refused(name):
    with pytest.raises(KeyError):
        layer(name)
