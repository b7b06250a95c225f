"""A minimal TOML writer for the package's own data objects (strategies, scenarios).

Writes nested dicts of str, bool, int, float (finite) and lists of those as TOML
that :mod:`tomllib` reads back to the same dict. Floats use ``repr`` (shortest
round-trip form).
"""

from __future__ import annotations

import math

__all__ = ["dumps"]


def _value(v, key):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"{key} = {v} cannot be written to TOML (not finite)")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, key) for x in v) + "]"
    raise TypeError(f"{key}: cannot write {type(v).__name__} to TOML")


def dumps(data: dict, _prefix: str = "") -> str:
    """Return TOML text for a nested dict (tables after the plain keys).

    Parameters
    ----------
    data : dict
        Keys to str, bool, int, finite float, lists of those, or nested dicts.
    _prefix : str
        Dotted table prefix (internal, for the recursion).

    Returns
    -------
    str
        TOML text.
    """
    lines = []
    tables = []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_value(v, _prefix + k)}")
    out = "\n".join(lines)
    for k, v in tables:
        name = f"{_prefix}{k}"
        body = dumps(v, name + ".")
        head = f"[{name}]"
        out += ("\n\n" if out else "") + head + ("\n" + body if body else "")
    return out.replace("\n\n\n", "\n\n")
