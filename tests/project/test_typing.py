"""The typed public API (issue 16): every public callable annotates all of its parameters
and its return, and the package ships its ``py.typed`` marker.

Public = a function or class in a module's ``__all__`` (defined in that module) and the
public methods of those classes (including ``__init__``, properties and static/class
methods).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

import hasctl

# Modules exempt from the check (none: every public callable is annotated, the compiled
# kernels included - numba ignores annotations). A module added here needs a comment saying
# why, and the same exemption in pyproject.toml's [tool.mypy] overrides.
ALLOWED_UNANNOTATED: tuple[str, ...] = ()


def _modules():
    for info in pkgutil.walk_packages(hasctl.__path__, "hasctl."):
        if info.name.endswith("__main__"):  # runs the command line when imported
            continue
        yield importlib.import_module(info.name)


def _allowed(module_name: str) -> bool:
    return any(module_name == a or module_name.startswith(a + ".")
               for a in ALLOWED_UNANNOTATED)


def _public_callables(mod):
    for name in getattr(mod, "__all__", ()):
        obj = getattr(mod, name)
        if getattr(obj, "__module__", None) != mod.__name__:
            continue  # re-exported: checked in its own module
        obj = getattr(obj, "py_func", obj)  # a compiled function: its Python source
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_") and attr != "__init__":
                    continue
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                elif isinstance(member, property):
                    member = member.fget
                if inspect.isfunction(member):
                    yield f"{mod.__name__}.{name}.{attr}", member
        elif inspect.isfunction(obj):
            yield f"{mod.__name__}.{name}", obj


def _missing(func) -> list[str]:
    sig = inspect.signature(func)
    params = list(sig.parameters.values())
    out = [p.name for i, p in enumerate(params)
           if p.annotation is inspect.Parameter.empty
           and not (i == 0 and p.name in ("self", "cls"))]
    if sig.return_annotation is inspect.Signature.empty:
        out.append("return")
    return out


def test_every_public_callable_is_annotated():
    checked, missing = 0, {}
    for mod in _modules():
        if _allowed(mod.__name__):
            continue
        for qualname, func in _public_callables(mod):
            checked += 1
            m = _missing(func)
            if m:
                missing[qualname] = m
    # the walk reaches the API (a broken walk would pass vacuously): several hundred
    # public callables, among them these
    assert checked > 300
    assert missing == {}


def test_the_walk_sees_a_known_unannotated_function():
    # the check itself can fail: a function without annotations is reported
    def f(a, b: int = 1):
        return a

    assert _missing(f) == ["a", "return"]


def test_allow_list_names_existing_modules():
    names = {m.__name__ for m in _modules()}
    for a in ALLOWED_UNANNOTATED:
        assert a in names, a


def test_py_typed_marker_is_package_data():
    import tomllib
    assert (Path(hasctl.__file__).parent / "py.typed").is_file()
    root = Path(__file__).resolve().parents[2]
    with open(root / "pyproject.toml", "rb") as f:
        data = tomllib.load(f)
    assert "py.typed" in data["tool"]["setuptools"]["package-data"]["hasctl"]
