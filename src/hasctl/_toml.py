"""Reading and writing TOML: :func:`read_toml` (``tomllib``), :func:`dumps` (``tomli_w``).

Every TOML file the package writes (echoed scenarios and strategies, tuned
gain files, tuned strategies) goes through :func:`dumps`; reading goes through
:func:`read_toml`, which turns every failure into a one-line
:class:`~hasctl.errors.ParameterError` naming the file.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

from .errors import ParameterError, one_line, shorten, suggest

__all__ = ["dumps", "read_toml", "replace_from_table"]


def read_toml(path: str | Path, kind: str, empty: str | None = None) -> dict:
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
    if p.is_dir():
        raise ParameterError(f"{kind} file {p}: is a directory; expected a TOML file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ParameterError(f"{kind} file {p}: cannot be read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{kind} file {p}: is not UTF-8 text (byte {exc.start}); "
                             f"expected a TOML file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{kind} file {p}: invalid TOML ({one_line(exc)})") from None
    if not data and empty is not None:
        raise ParameterError(f"{kind} file {p}: {empty}")
    return data


def replace_from_table(cls: type, data: object, base: Any, section: str, source: str) -> Any:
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
        raise ParameterError(f"{source}: [{section}] must be a table, not "
                             f"{type(data).__name__} {shorten(data)}")
    names = [f.name for f in dataclasses.fields(cls)]
    for k in data:
        if k not in names:
            raise ParameterError(f"{source}: unknown key {section}.{k}{suggest(k, names)}; "
                                 f"allowed: {', '.join(names)}")
    vals = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
    return dataclasses.replace(base, **vals)


def _check(v, key):
    if isinstance(v, float) and not math.isfinite(v):
        raise ValueError(f"{key} = {v} cannot be written to TOML (not finite)")
    if isinstance(v, dict):
        for k, x in v.items():
            _check(x, f"{key}.{k}" if key else str(k))
    elif isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            _check(x, f"{key}[{i}]")


def dumps(data: dict, header: str = "") -> str:
    """TOML text for a nested dict, written by ``tomli_w`` (the package's one TOML writer).

    Parameters
    ----------
    data : dict
        Keys to str, bool, int, finite float, lists of those, or nested dicts
        (values in the units of the file's layout).
    header : str
        Comment lines put before the data (each prefixed with ``"# "``).

    Returns
    -------
    str
        TOML text that :mod:`tomllib` reads back to ``data`` (tuples become lists).

    Raises
    ------
    ValueError
        A non-finite float (the package's loaders accept only finite numbers).
    """
    import tomli_w
    _check(data, "")
    head = "".join(f"# {_comment(line)}".rstrip() + "\n" for line in header.splitlines())
    return head + tomli_w.dumps(data)


def _comment(line: str) -> str:
    """A line made legal in a TOML comment: control characters (other than tab) escaped."""
    return "".join(f"\\x{ord(c):02x}" if (ord(c) < 0x20 and c != "\t") or ord(c) == 0x7F
                   else c for c in line)
