"""A minimal TOML writer for the package's own data objects (strategies, scenarios).

Writes nested dicts of str, bool, int, float (finite) and lists of those as TOML
that :mod:`tomllib` reads back to the same dict. Floats use ``repr`` (shortest
round-trip form).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

from .errors import ParameterError, suggest

__all__ = ["dumps", "read_toml", "replace_from_table"]


def read_toml(path, kind: str, empty: str | None = None) -> dict:
    """Read a TOML file; every failure is a ParameterError naming the file.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    kind : str
        What the file is, for messages (``"scenario"`` gives "scenario file ...").
    empty : str, optional
        If given, an empty file (no keys) is rejected with this explanation.

    Returns
    -------
    dict
        The parsed table (values in the units of the file's layout).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"{kind} file {p}: cannot be read ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{kind} file {p}: invalid TOML ({exc})") from None
    if not data and empty is not None:
        raise ParameterError(f"{kind} file {p}: {empty}")
    return data


def replace_from_table(cls, data, base, section: str, source: str):
    """``dataclasses.replace(base, **data)`` after checking ``data`` is a table of known keys.

    Parameters
    ----------
    cls : type
        Dataclass whose field names are the allowed keys.
    data : object
        The TOML table (lists become tuples).
    base : cls
        Instance supplying every value the table does not set.
    section : str
        Table name for messages, e.g. ``"load"``.
    source : str
        Origin for messages (file path).

    Returns
    -------
    cls
        Validated again by the dataclass (values in its fields' units).
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: [{section}] must be a table")
    names = [f.name for f in dataclasses.fields(cls)]
    for k in data:
        if k not in names:
            raise ParameterError(f"{source}: unknown key {section}.{k}{suggest(k, names)}; "
                                 f"allowed: {', '.join(names)}")
    vals = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
    return dataclasses.replace(base, **vals)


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
