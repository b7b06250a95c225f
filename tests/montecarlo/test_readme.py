"""The Monte Carlo modules' arrows point one way: the renderer (readme) reads the
statistics and the stored folder; the statistics and the store never import the runner
(study) or the renderer - function-body imports included."""

from __future__ import annotations

import ast
from pathlib import Path

import hasctl.montecarlo

HERE = Path(hasctl.montecarlo.__file__).parent


def _imports(module: str) -> set:
    tree = ast.parse((HERE / f"{module}.py").read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):              # every import, in function bodies too
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            out.add(node.module)
    return out


def test_the_statistics_and_the_store_import_neither_runner_nor_renderer():
    for low in ("stats", "store"):
        assert not _imports(low) & {"study", "readme", "sobol"}, low


def test_the_renderers_never_import_the_runner():
    assert "study" not in _imports("readme")
    assert not _imports("sobol") & {"study", "readme"}
    assert {"stats", "store"} <= _imports("readme")
