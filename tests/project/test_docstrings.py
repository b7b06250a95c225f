"""Every public function and class has a numpydoc docstring; physics ones state units."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import hasctl

# modules whose public functions compute physical quantities (the generic PSO is not
# one of them): their docstrings must
# name units in brackets, e.g. "[m]", "[rad/s]", "[-]"
PHYSICS = ("hasctl.plant", "hasctl.parameters", "hasctl.controllers", "hasctl.simulation",
           "hasctl.analysis", "hasctl.tuning.cost")


def _modules():
    for info in pkgutil.walk_packages(hasctl.__path__, "hasctl."):
        if info.name.endswith("__main__"):
            continue
        yield importlib.import_module(info.name)


def _public():
    seen = set()
    for mod in _modules():
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", "") != mod.__name__:
                continue  # re-export; checked where defined
            key = f"{mod.__name__}.{name}"
            if key not in seen:
                seen.add(key)
                yield key, obj


PUBLIC = sorted(_public())


def _doc(obj):
    return inspect.getdoc(getattr(obj, "py_func", obj)) or ""


@pytest.mark.parametrize("key, obj", PUBLIC, ids=[k for k, _ in PUBLIC])
def test_public_docstring(key, obj):
    doc = _doc(obj)
    assert doc.strip(), f"{key} has no docstring"
    target = getattr(obj, "py_func", obj)
    if inspect.isfunction(target):
        params = [p for p in inspect.signature(target).parameters if p not in ("self", "cls")]
        if params:
            assert "Parameters\n----------" in doc, f"{key}: no numpydoc Parameters section"
    if key.startswith(PHYSICS):
        assert re.search(r"\[[^\]]+\]", doc), f"{key}: no unit in brackets in its docstring"


def test_there_are_public_functions():
    # guards against the discovery above silently finding nothing
    assert len(PUBLIC) >= 10
