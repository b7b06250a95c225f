"""Exception types of hasctl.

Every error raised for bad user input is a :class:`ParameterError` (a
``ValueError``) whose message names the quantity, the value, its unit and what
is allowed, so that the CLI can print it as one readable line.
"""

from __future__ import annotations

import contextlib
import contextvars
import difflib
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeGuard, TypeVar

if TYPE_CHECKING:
    import os
    from collections.abc import Iterable, Iterator, Sequence

    import numpy as np
    from _typeshed import DataclassInstance

_T = TypeVar("_T", bound="DataclassInstance")

__all__ = ["ParameterError", "SimulationError", "HasctlWarning", "suggest", "with_source",
           "check_choice", "check_text", "check_int", "check_real", "checked_replace",
           "shorten", "one_line", "in_words", "command_line_interface", "check_table",
           "check_file"]

MAX_ECHO = 80
"""Longest value echoed in a message [characters]; longer ones are shortened."""


def _printable(message) -> str:
    """The message with control characters (newlines included) escaped: one line always."""
    text = str(message)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class ParameterError(ValueError):
    """A user-supplied value is invalid (wrong type, non-finite, out of range, unknown key).

    The message is kept on one line: control characters echoed from the input (a key
    with a newline in it) are escaped.
    """

    def __init__(self, message: str = "", *args: Any) -> None:
        super().__init__(_printable(message), *args)


class SimulationError(RuntimeError):
    """A simulation or a solver failed (divergence, non-finite state, solver failure)."""

    def __init__(self, message: str = "", *args: Any) -> None:
        super().__init__(_printable(message), *args)


class HasctlWarning(UserWarning):
    """Something the user should know that does not stop the work (a capped worker count,
    an unstable corner of a gain envelope); the ``hasctl`` command prints each as one line."""


_CLI: contextvars.ContextVar[bool] = contextvars.ContextVar("hasctl_cli", default=False)


def in_words(library: str, cli: str) -> str:
    """A setting named in the words of the interface in use.

    Parameters
    ----------
    library : str
        Its name in the Python API (e.g. ``"resume=False"``).
    cli : str
        Its name on the command line (e.g. ``"without --resume"``).

    Returns
    -------
    str
        ``cli`` while the ``hasctl`` command runs (:func:`command_line_interface`),
        else ``library``.
    """
    return cli if _CLI.get() else library


@contextlib.contextmanager
def command_line_interface() -> Iterator[None]:
    """Context manager: messages name settings as command-line flags (:func:`in_words`)."""
    token = _CLI.set(True)
    try:
        yield
    finally:
        _CLI.reset(token)


def suggest(name: str, candidates: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest candidate, or ``""``.

    Parameters
    ----------
    name : str
        The misspelt key.
    candidates : iterable of str
        The allowed keys.
    """
    if not isinstance(name, str):
        return ""
    close = difflib.get_close_matches(name, [str(c) for c in candidates], n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def check_choice(name: str, value: object, allowed: Iterable[str]) -> None:
    """Refuse ``value`` unless it is one of ``allowed``, naming the close match.

    Parameters
    ----------
    name : str
        What the value is, for the message (e.g. ``"tuning weight tag"``).
    value : object
        The value given.
    allowed : iterable of str
        The allowed values (a dict's keys count).

    Raises
    ------
    ParameterError
        ``"<name> 'x' is not allowed (did you mean 'y'?); allowed: a, b"``.
    """
    allowed = list(allowed)
    try:
        ok = value in allowed
    except TypeError:       # unhashable, e.g. a list given for a name
        ok = False
    if not ok:
        raise ParameterError(f"{name} {shorten(value)}{suggest(str(value), allowed)} is not "
                             f"allowed; allowed: {', '.join(map(str, allowed))}")


def with_source(exc: ParameterError, source: str | os.PathLike[str]) -> ParameterError:
    """Return ``exc`` as a ParameterError whose message names the file it came from.

    Parameters
    ----------
    exc : ParameterError
        An error raised while building an object from a file's contents.
    source : str or os.PathLike
        The file (or other origin); prefixed as ``"<source>: "`` unless the
        message already names it.

    Returns
    -------
    ParameterError
    """
    msg = str(exc)
    return exc if str(source) in msg else ParameterError(f"{source}: {msg}")


def shorten(value: object, limit: int = MAX_ECHO) -> str:
    """``repr(value)``, shortened to ``limit`` characters with the middle elided.

    Parameters
    ----------
    value : object
        Anything echoed in a message.
    limit : int
        Longest result [characters].

    Returns
    -------
    str
    """
    try:
        text = repr(value)
    except Exception:  # pragma: no cover - a broken __repr__ must not hide the error
        text = f"<{type(value).__name__}>"
    if len(text) <= limit:
        return text
    keep = (limit - 5) // 2
    return f"{text[:keep]} ... {text[-keep:]}"


def one_line(message: object, limit: int = 400) -> str:
    """A message as one line (whitespace collapsed), at most ``limit`` characters.

    Parameters
    ----------
    message : object
        The message (an exception: its text).
    limit : int
        Longest result [characters].

    Returns
    -------
    str
    """
    text = " ".join(str(message).split())
    if len(text) <= limit:
        return text
    keep = (limit - 5) // 2
    return f"{text[:keep]} ... {text[-keep:]}"


def check_table(data: object, source: str, table: str, keys: Sequence[str],
                key_format: str = "'{}'") -> dict:
    """``data`` if it is a table (dict) with no key outside ``keys``, else a one-line
    ParameterError (the close match of an unknown key suggested).

    Parameters
    ----------
    data : object
        A TOML table.
    source : str
        Origin for messages (a file path).
    table : str
        What the table is, for the message: ``"[fault]"``, ``"a strategy"``.
    keys : sequence of str
        The allowed keys.
    key_format : str
        How a key is named in the message: ``"fault.{}"``; default quoted, ``"'{}'"``.

    Returns
    -------
    dict
        ``data``.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: {table} must be a table, not "
                             f"{type(data).__name__} {shorten(data)}")
    for k in data:
        if k not in keys:
            raise ParameterError(f"{source}: unknown key {key_format.format(k)}"
                                 f"{suggest(k, keys)}; allowed: {', '.join(keys)}")
    return data


def check_file(name: object, base_dir: str | os.PathLike[str] | None, key: str,
               expected: str, allowed: str) -> Path:
    """The existing file a TOML value names, relative to ``base_dir``, else a one-line
    ParameterError.

    Parameters
    ----------
    name : object
        The value: a non-empty file name.
    base_dir : str, os.PathLike or None
        The folder ``name`` is relative to (the TOML file's); None: the working folder.
    key : str
        Where the value stands, for the message: ``"controllers.sha.ss"``.
    expected : str
        What the value must be: ``'a file name ("file.npz", relative to the TOML file)'``.
    allowed : str
        What the file must be: ``"an .npz file with arrays A, B, C, D"``.

    Returns
    -------
    pathlib.Path
        The file.
    """
    if not isinstance(name, str) or not name:
        raise ParameterError(f"{key} = {shorten(name)} must be {expected}")
    path = Path(name) if base_dir is None else Path(base_dir) / name
    if not path.is_file():
        raise ParameterError(f"{key}: file {shorten(str(path))} not found; allowed: {allowed}")
    return path


def check_text(name: str, value: object) -> str:
    """Refuse a non-string where text belongs (names, labels, sources).

    Parameters
    ----------
    name : str
        Qualified field name for the message.
    value : object
        The value.

    Returns
    -------
    str
    """
    if not isinstance(value, str):
        raise ParameterError(f"{name} = {shorten(value)} has the wrong type "
                             f"{type(value).__name__}; expected text (a string)")
    return value


def checked_replace(obj: _T, changes: dict) -> _T:
    """``dataclasses.replace`` that names an unknown field with its close match.

    Parameters
    ----------
    obj : dataclass instance
        The object to copy.
    changes : dict
        Field name -> new value (validated again by the dataclass).

    Returns
    -------
    object
        The validated copy.
    """
    import dataclasses
    names = [f.name for f in dataclasses.fields(obj)]
    for k in changes:
        if k not in names:
            raise ParameterError(f"{type(obj).__name__}.replace(): unknown field {shorten(k)}"
                                 f"{suggest(k, names)}; allowed: {', '.join(names)}")
    return dataclasses.replace(obj, **changes)


def check_real(name: str, value: object, unit: str, *, low: float | None = None,
               high: float | None = None, low_open: bool = True, high_open: bool = False) -> float:
    """Validate one real number and return it as ``float``.

    Parameters
    ----------
    name : str
        Qualified field name used in the message, e.g. ``"sha.bulk_modulus"``.
    value : object
        The value to check; ``bool`` is rejected, other reals are accepted.
    unit : str
        Unit shown in the message, e.g. ``"Pa"`` (``"-"`` for dimensionless).
    low, high : float, optional
        Bounds of the allowed interval; ``None`` means unbounded.
    low_open, high_open : bool
        Whether the respective bound is excluded.

    Raises
    ------
    ParameterError
        If the value is not a finite real number inside the interval.
    """
    allowed = _interval_text(low, high, low_open, high_open)
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not _is_np_real(value):
        raise ParameterError(
            f"{name} = {shorten(value)} has the wrong type {type(value).__name__}; "
            f"expected a real number in {unit}, allowed {allowed}")
    try:
        v = float(value)
    except OverflowError:
        raise ParameterError(f"{name} = {shorten(value)} {unit} is too large for a "
                             f"floating-point number; allowed {allowed}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {v} {unit} is not finite; allowed {allowed}")
    bad_low = low is not None and (v <= low if low_open else v < low)
    bad_high = high is not None and (v >= high if high_open else v > high)
    if bad_low or bad_high:
        raise ParameterError(f"{name} = {v:g} {unit} is out of range; allowed {allowed}")
    return v


def check_int(name: str, value: object, unit: str = "-", *, low: int | None = None,
              high: int | None = None) -> int:
    """Validate one integer (a count, a seed, a decimation) and return it as ``int``.

    Parameters
    ----------
    name : str
        Qualified name for the message (e.g. ``"--particles"``).
    value : object
        The value; ``bool`` and non-integral values are refused.
    unit : str
        Unit shown in the message (``"-"`` for a count).
    low, high : int, optional
        Inclusive bounds (``None``: unbounded).

    Raises
    ------
    ParameterError
        Not an integer, or outside ``[low, high]``.
    """
    allowed = ("any integer" if low is None and high is None else
               f"an integer >= {low}" if high is None else
               f"an integer <= {high}" if low is None else f"an integer in [{low}, {high}]")
    if isinstance(value, bool) or not isinstance(value, int) and not (
            _is_np_real(value) and float(value).is_integer()):
        raise ParameterError(f"{name} = {shorten(value)} has the wrong type "
                             f"{type(value).__name__}; allowed {allowed}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        raise ParameterError(f"{name} = {shorten(v)} {unit} is out of range; allowed {allowed}"
                             .replace(" - is", " is"))
    return v


def _is_np_real(value: object) -> TypeGuard[np.integer | np.floating]:
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        return False
    return isinstance(value, (np.floating, np.integer))


def _interval_text(low, high, low_open, high_open) -> str:
    if low is None and high is None:
        return "any finite value"
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    if low is None:
        return f"{'<' if high_open else '<='} {high:g}"
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
