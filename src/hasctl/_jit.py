"""The compiler used for the plant, the controllers and the engine.

numba compiles the pure right-hand side and the sampled-data loop to machine
code; ``cache=True`` keeps the compiled code on disk so that later processes
skip compilation (:mod:`hasctl._numba_cache` drops them when any source of the
package changed, because numba only tracks the defining file; caches under a
``NUMBA_CACHE_DIR`` are not covered). Set ``NUMBA_DISABLE_JIT=1`` to run
everything as Python (slow, useful for debugging).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

import numba
from numba.core import event as _event

from . import _numba_cache
from ._numba_cache import refresh as _refresh_cache

if TYPE_CHECKING:
    from collections.abc import Callable

__all__ = ["njit"]

_refresh_cache()  # drop caches made from other versions of the sources (see _numba_cache)


class _CompileNotice(_event.Listener):
    """Prints :func:`hasctl._numba_cache.compilation_notice` once, when numba starts
    compiling a function of this package (numba's ``numba:compile`` event fires on a
    cache miss only, never when the code is loaded from the cache)."""

    def __init__(self) -> None:
        self.shown = False

    def on_start(self, event: _event.Event) -> None:
        dispatcher = (event.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        if module.split(".")[0] != "hasctl":
            return
        _numba_cache.mark_compiled()
        if self.shown:
            return
        line = _numba_cache.compilation_notice()
        if line is not None:
            self.shown = True
            print(line, file=sys.stderr, flush=True)

    def on_end(self, event: _event.Event) -> None:
        pass


_event.register("numba:compile", _CompileNotice())


def njit(func: Callable[..., Any] | None = None, **kwargs: Any) -> Any:
    """``numba.njit`` with the project's defaults (``cache=True``, no fastmath).

    Parameters
    ----------
    func : callable, optional
        Function to compile; if omitted, returns a decorator.
    **kwargs
        Passed on to :func:`numba.njit`.
    """
    kwargs.setdefault("cache", True)
    kwargs.setdefault("fastmath", False)
    kwargs.setdefault("error_model", "numpy")
    if func is None:
        return lambda f: numba.njit(**kwargs)(f)
    return numba.njit(**kwargs)(func)
