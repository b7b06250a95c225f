"""Lazy attributes of a package: its public names import their module on first use.

A package ``__init__`` lists ``name -> submodule`` and installs :func:`attach`'s
``__getattr__``/``__dir__``, so that importing the package (for ``hasctl --help``, for the
configuration classes) does not load the compiler, python-control or matplotlib.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["attach"]


def attach(package: str, names: dict) -> Any:
    """``(__getattr__, __dir__, __all__)`` for a package whose public names are lazy.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names : dict
        Public name -> module (relative, e.g. ``".comparison"``) that defines it.
    """
    def __getattr__(name):
        if name in names:
            return getattr(importlib.import_module(names[name], package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(names)

    return __getattr__, __dir__, sorted(names)
