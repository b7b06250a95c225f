"""The one output layer: figures, number text, JSON and folder publishing of every writer.

Every command and library function that writes an output folder (``hasctl report``,
``frequency``, ``sweep``, ``simulate --out``, ``montecarlo``, ``sensitivity``) goes
through these:

- :func:`publish` (:func:`hasctl.fs.output_folder`): lock the folder, stage every file,
  move them into place only when all are written (all or nothing; a failed or interrupted
  run publishes nothing);
- :func:`save_figure`: one figure file, atomically, at the one resolution
  :data:`FIGURE_DPI`;
- :func:`write_json` and :func:`clean_json`: JSON through the one recursive cleaner
  (numpy scalars to Python numbers, non-finite floats to ``null``);
- :func:`fmt`: the one number formatter of reports and printed tables (one spelling for
  None, NaN and infinities: :data:`MISSING`, ``inf``, ``-inf``).

Nothing here computes a result; matplotlib is imported inside the figure functions.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .fs import atomic_write_text, output_folder

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIGURE_DPI", "MISSING", "fmt", "clean_json", "write_json", "save_figure",
           "check_figure_path", "publish"]

FIGURE_DPI = 100
"""Resolution of every raster figure the package writes [dots per inch]: report, frequency
report, faults, sweep, Monte Carlo, Sobol', ``simulate --out`` and ``fuzzy --out``."""

MISSING = "n/a"
"""How a report or printed table spells a value that is not there: None or NaN."""

publish = output_folder
"""The one folder publisher: :func:`hasctl.fs.output_folder` (stage, then publish all)."""


def fmt(v: Any, spec: str = ".4g") -> str:
    """A number as report text: the one spelling of None, NaN, infinities and booleans.

    Parameters
    ----------
    v : float, int, bool or None
        The value (any unit; the caller names it).
    spec : str
        Format specification of a finite number (:func:`format`), e.g. ``".3g"``.

    Returns
    -------
    str
        :data:`MISSING` (``"n/a"``) for None and NaN, ``"inf"`` / ``"-inf"`` for the
        infinities, ``"yes"`` / ``"no"`` for booleans, else ``format(v, spec)``.

    Examples
    --------
    >>> fmt(None), fmt(float("nan")), fmt(float("-inf")), fmt(1.23456, ".3g")
    ('n/a', 'n/a', '-inf', '1.23')
    """
    if v is None:
        return MISSING
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        if math.isnan(v):
            return MISSING
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
    return format(v, spec)


def clean_json(obj: object, path: str = "", bad: list | None = None) -> object:
    """JSON-ready copy of a nested result: the package's one recursive cleaner.

    Parameters
    ----------
    obj : object
        dicts, lists, tuples, numbers (Python or numpy scalars), strings, None.
    path : str
        Path of ``obj`` (for ``bad``), e.g. ``"loops.sha"``.
    bad : list, optional
        Collects the paths of the non-finite values replaced by None.

    Returns
    -------
    object
        Keys as str, tuples as lists, numpy booleans and integers as Python ones, other
        numbers as float (non-finite ones as None), anything else as its ``str``.
    """
    bad = [] if bad is None else bad
    if isinstance(obj, dict):
        return {str(k): clean_json(v, f"{path}.{k}" if path else str(k), bad)
                for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean_json(v, f"{path}[{i}]", bad) for i, v in enumerate(obj)]
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, float) or hasattr(obj, "__float__"):
        v = float(obj)
        if not math.isfinite(v):
            bad.append(path)
            return None
        return v
    return str(obj)


def write_json(path: str | Path, doc: object, indent: int = 1) -> None:
    """Write ``doc`` as JSON (through :func:`clean_json`, strict: no NaN) atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        The file (usually inside a :func:`publish` staging folder).
    doc : object
        The content (values in the units their keys name).
    indent : int
        Indentation of the JSON text.
    """
    atomic_write_text(path, json.dumps(clean_json(doc), indent=indent, allow_nan=False)
                      + "\n")


def check_figure_path(path: str | Path, what: str = "--out") -> str:
    """Refuse a figure file matplotlib cannot write, before any work.

    Parameters
    ----------
    path : str or pathlib.Path
        The figure file; its extension selects the format.
    what : str
        The option that named it, for the message.

    Returns
    -------
    str
        The format (the extension, lower case).

    Raises
    ------
    ParameterError
        No extension, an unsupported one, or a path that is a folder.
    """
    from matplotlib.backend_bases import FigureCanvasBase

    from .errors import ParameterError
    from .fs import check_file_target
    check_file_target(path, what)
    fmt_ = Path(path).suffix.lower().lstrip(".")
    allowed = sorted(FigureCanvasBase.get_supported_filetypes())
    if fmt_ not in allowed:
        raise ParameterError(f"{what} {path}: figure format {fmt_ or '(none)'!r} is not "
                             f"supported; allowed extensions: {', '.join(allowed)}")
    return fmt_


def save_figure(fig: Figure, path: str | Path, dpi: int = FIGURE_DPI) -> str:
    """Write a figure atomically (:func:`hasctl.fs.atomic_open`) and close it.

    The package's one figure saver, at its one resolution :data:`FIGURE_DPI` (100 dots
    per inch): the resolution changes the bytes of a PNG, never a number of a result.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed afterwards, whether drawn through pyplot or not).
    path : str or pathlib.Path
        Target file; the extension selects the format (:func:`check_figure_path`).
    dpi : int
        Resolution of raster formats [dots per inch]; keep the default (the policy).

    Returns
    -------
    str
        The file's name (``path``'s last part), as a report links it.
    """
    import matplotlib.pyplot as plt

    from .fs import atomic_open
    p = Path(path)
    try:
        kind = check_figure_path(p)
        with atomic_open(p, "wb") as f:
            fig.savefig(f, dpi=dpi, format=kind)
    finally:
        plt.close(fig)
    return p.name
