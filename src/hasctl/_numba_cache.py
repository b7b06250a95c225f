"""Guard against stale numba caches across modules.

numba's ``cache=True`` keys a function's cached machine code on the source
file *of that function* only. When a compiled function calls a compiled
function from another module (the engine loop calls the controllers, the
fuzzy engine and ``plant_rhs``), editing the callee leaves the caller's cache
valid in numba's eyes, and the old callee code keeps running, silently.

:func:`refresh` hashes every ``.py`` file of the package and, when the digest
differs from the one recorded at the last refresh, deletes the package's
numba cache files (``__pycache__/*.nbi``, ``*.nbc``) before anything is
compiled or loaded. It runs once when :mod:`hasctl._jit` is imported.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

__all__ = ["refresh", "STAMP_NAME", "announce_compilation", "compilation_notice",
           "mark_compiled", "compiled_here"]

STAMP_NAME = "numba_sources.sha256"

_notice_prefix: str | None = None
"""Prefix of the compilation notice (the running command), or None: no notice."""


_compiled_here = False
"""numba compiled a function of the package in this process (a cache miss)."""


def mark_compiled() -> None:
    """Record that numba compiled a function of the package in this process."""
    global _compiled_here
    _compiled_here = True


def compiled_here() -> bool:
    """True once numba compiled a function of the package in this process.

    Returns
    -------
    bool
    """
    return _compiled_here


def announce_compilation(prefix: str | None) -> None:
    """Ask for (or, with None, stop) a one-line notice on stderr when numba compiles.

    :mod:`hasctl._jit` prints it at the first compilation of the package's code (a
    cache miss: first run after installation or after the sources changed, or a fresh
    ``NUMBA_CACHE_DIR``), so that ~20 s of compiling are not silent. The command line
    sets it; the library stays quiet.

    Parameters
    ----------
    prefix : str or None
        Start of the line, e.g. ``"hasctl simulate"``; None switches the notice off.
    """
    global _notice_prefix
    _notice_prefix = prefix


def compilation_notice() -> str | None:
    """The notice line to print at the first compilation, or None (not asked for).

    Returns
    -------
    str or None
    """
    if _notice_prefix is None:
        return None
    return (f"{_notice_prefix}: compiling the simulation engine and every other compiled "
            "entry point, once per installation (the compiled code is cached)")


def refresh(root: Path | str | None = None) -> bool:
    """Delete the numba cache of a package tree if any of its sources changed.

    Parameters
    ----------
    root : path, optional
        Package directory (default: the installed ``hasctl`` package).

    Returns
    -------
    bool
        True if cache files were deleted (sources changed since the last refresh).
    """
    root = Path(root) if root is not None else Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    digest = h.hexdigest()
    stamp = root / "__pycache__" / STAMP_NAME
    try:
        if stamp.read_text(encoding="ascii").strip() == digest:
            return False
    except OSError:
        pass
    deleted = False
    for pattern in ("*.nbi", "*.nbc"):
        for f in root.rglob(f"__pycache__/{pattern}"):
            try:
                f.unlink()
                deleted = True
            except OSError:  # pragma: no cover - read-only install: numba uses its own dir
                pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest + "\n", encoding="ascii")
    except OSError:  # pragma: no cover - read-only install
        pass
    return deleted
