"""What identifies the code and the inputs of a computation (for checkpoints and manifests).

The version string does not change between builds of a working copy, so a result
that must not be mixed with one from other code (a tuning checkpoint) records
:func:`source_digest`, a SHA-256 over the package's own sources and data files.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

__all__ = ["source_digest", "digest"]

_PACKAGE = Path(__file__).resolve().parent
_SUFFIXES = (".py", ".toml")


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 (hex) of every ``.py`` and ``.toml`` file of the installed package.

    Paths (relative, POSIX) and contents enter the hash in sorted order, so the digest
    changes with any edit, addition, removal or rename of a source or data file and
    with nothing else (not with the install location, timestamps or caches).

    Returns
    -------
    str
        64 hexadecimal characters.
    """
    h = hashlib.sha256()
    files = sorted(p for p in _PACKAGE.rglob("*")
                   if p.suffix in _SUFFIXES and p.is_file() and "__pycache__" not in p.parts)
    for p in files:
        rel = p.relative_to(_PACKAGE).as_posix().encode()
        data = p.read_bytes()
        h.update(len(rel).to_bytes(8, "little") + rel + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def digest(data: object) -> str:
    """SHA-256 (hex, first 16 characters) of JSON-ready data, keys sorted.

    Parameters
    ----------
    data : object
        Dicts, lists, str, int, float (repr round-trips, so equal floats give equal
        digests and different ones different digests), bool, None.

    Returns
    -------
    str
    """
    text = json.dumps(data, sort_keys=True, allow_nan=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]
