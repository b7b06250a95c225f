"""Old module paths that keep working for one release, with a DeprecationWarning."""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from typing import Any

__all__ = ["moved_module_getattr"]


def moved_module_getattr(old: str, new: str) -> Callable[[str], Any]:
    """A module ``__getattr__`` (PEP 562) for a module that moved: each name read from the
    old path warns once per call site and is the new module's object.

    Parameters
    ----------
    old : str
        The old dotted module path (the shim's ``__name__``).
    new : str
        The dotted path of the module that holds the names now.

    Returns
    -------
    callable
        ``__getattr__(name)``: the new module's attribute, after a DeprecationWarning;
        AttributeError for a name the new module does not have.
    """
    def __getattr__(name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        target = importlib.import_module(new)
        if not hasattr(target, name):
            raise AttributeError(f"module {old!r} has no attribute {name!r}")
        warnings.warn(f"{old} is renamed {new}; import {name} from there (the old path "
                      "will be removed in the next release)", DeprecationWarning,
                      stacklevel=2)
        return getattr(target, name)
    return __getattr__
