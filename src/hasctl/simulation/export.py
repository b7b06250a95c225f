"""File formats of a run's time series: CSV, NumPy ``.npz``, MATLAB ``.mat``, and the reader.

Every writer takes a :class:`~hasctl.simulation.timeseries.TimeSeries` (what
:meth:`SimulationResult.series <hasctl.simulation.results.SimulationResult.series>`
returns) and writes it atomically (:func:`hasctl.fs.atomic_open`: the whole file or
nothing). :func:`load_result` reads any of the three back into a ``TimeSeries`` with the
same names and units.

Layouts (names and units: :data:`hasctl.simulation.results.SIGNALS`; docs/results.md):

``.csv``
    Plain CSV: one header row ``name [unit],...``, then one row per sample (``%.9g``: 9
    significant digits); no comment line, so ``pandas.read_csv(path)`` and spreadsheet
    programs read every column as numbers. What was run is not repeated here: its home is
    ``metrics.json`` / ``scenario.toml`` beside the file (``hasctl simulate --out``) and
    the ``meta`` of ``.npz`` / ``.mat``. Files of hasctl 0.1.0.dev0 releases before this
    change carry a ``# <provenance>`` line after the header; :func:`load_result` still
    reads them (the provenance into ``meta``).
``.npz`` (:func:`numpy.savez_compressed`)
    One float64 array per signal, ``names`` and ``units`` (string arrays, in order),
    ``meta`` (a JSON string: :data:`~hasctl.simulation.timeseries.META_FIELDS` and
    ``format``). Exact float64; read with ``numpy.load(path)`` (no pickles).
``.mat`` (:func:`scipy.io.savemat`, MATLAB 5 format, compressed)
    One column vector (double) per signal, each a top-level variable named as the signal
    (valid MATLAB identifiers of at most 31 characters), a struct ``units`` (signal ->
    unit string, fields in signal order) and a struct ``meta``. Exact float64; in MATLAB
    ``load('timeseries.mat'); plot(t, theta_c)``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from ..errors import ParameterError, one_line, shorten
from ..fs import atomic_open
from .timeseries import META_FIELDS, TIME_NAME, TimeSeries

__all__ = ["FORMATS", "FORMAT_ID", "write", "write_csv", "write_npz", "write_mat",
           "load_result", "check_matlab_name"]

FORMATS = ("csv", "npz", "mat")
"""File formats of a time series (the file's suffix)."""
FORMAT_ID = "hasctl-timeseries/1"
"""``meta.format`` of the ``.npz`` and ``.mat`` files (what the reader accepts)."""
_RESERVED = ("names", "units", "meta")
"""Names of the ``.npz``/``.mat`` entries that are not signals."""
MATLAB_NAME_MAX = 31
"""Longest MATLAB variable name written [characters] (MATLAB 5 files, older releases)."""
_MATLAB_KEYWORDS = frozenset((
    "break", "case", "catch", "classdef", "continue", "else", "elseif", "end", "for",
    "function", "global", "if", "otherwise", "parfor", "persistent", "return", "spmd",
    "switch", "try", "while"))
_MATLAB_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_CSV_HEADER = re.compile(r"(\S+) \[([^\]]*)\]\Z")


def check_matlab_name(name: str) -> str:
    """Refuse a signal name that is not a MATLAB variable name (nothing renamed silently).

    The name's length is counted in characters [-].

    Parameters
    ----------
    name : str
        Signal name.

    Returns
    -------
    str
        ``name``.

    Raises
    ------
    ParameterError
        Not a letter followed by letters, digits and ``_``; longer than
        :data:`MATLAB_NAME_MAX` characters; a MATLAB keyword; or ``names``, ``units``,
        ``meta``.
    """
    if (not isinstance(name, str) or not _MATLAB_NAME.match(name)
            or len(name) > MATLAB_NAME_MAX or name in _MATLAB_KEYWORDS or name in _RESERVED):
        raise ParameterError(f"signal name {shorten(name)} is not a MATLAB variable name; "
                             f"allowed: a letter, then letters, digits or '_', at most "
                             f"{MATLAB_NAME_MAX} characters, not a MATLAB keyword nor "
                             f"{', '.join(_RESERVED)}")
    return name


# ------------------------------------------------------------------ writers

def write(series: TimeSeries, path: str | Path, fmt: str | None = None) -> Path:
    """Write ``series`` in ``fmt`` (default: from the suffix of ``path``).

    Parameters
    ----------
    series : TimeSeries
        Signals in their units (e.g. ``theta_c`` [mrad]).
    path : str or pathlib.Path
        Output file.
    fmt : {"csv", "npz", "mat"}, optional
        File format.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    fmt = _format_of(path) if fmt is None else fmt
    if fmt not in FORMATS:
        raise ParameterError(f"time-series format {shorten(fmt)} is not known; allowed: "
                             f"{', '.join(FORMATS)}")
    return {"csv": write_csv, "npz": write_npz, "mat": write_mat}[fmt](series, path)


def write_csv(series: TimeSeries, path: str | Path) -> Path:
    """Write the CSV layout (module docstring; 9 significant digits).

    Parameters
    ----------
    series : TimeSeries
        Signals in their units (e.g. ``t`` [s], ``theta_c`` [mrad]).
    path : str or pathlib.Path
        Output file.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    header = ",".join(f"{n} [{series.units[n]}]" for n in series.names)
    with atomic_open(path, "w") as f:
        np.savetxt(f, series.data.T, delimiter=",", header=header, comments="", fmt="%.9g")
    return path


def write_npz(series: TimeSeries, path: str | Path) -> Path:
    """Write the ``.npz`` layout (module docstring; exact float64, compressed).

    Parameters
    ----------
    series : TimeSeries
        Signals in their units (e.g. ``t`` [s], ``theta_c`` [mrad]).
    path : str or pathlib.Path
        Output file.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    for n in series.names:
        check_matlab_name(n)          # the same names as the .mat file
    arrays = {n: series.data[k] for k, n in enumerate(series.names)}
    meta = json.dumps({"format": FORMAT_ID, **series.meta})
    with atomic_open(path, "wb") as f:
        np.savez_compressed(f, names=np.array(series.names), units=np.array(
            [series.units[n] for n in series.names]), meta=np.array(meta), **arrays)
    return path


def write_mat(series: TimeSeries, path: str | Path) -> Path:
    """Write the ``.mat`` layout (module docstring; exact float64, compressed).

    Parameters
    ----------
    series : TimeSeries
        Signals in their units (e.g. ``t`` [s], ``theta_c`` [mrad]).
    path : str or pathlib.Path
        Output file.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ParameterError
        A signal name that is not a MATLAB variable name (:func:`check_matlab_name`).
    """
    from scipy.io import savemat
    path = Path(path)
    mdict = {check_matlab_name(n): series.data[k].reshape(-1, 1)
             for k, n in enumerate(series.names)}
    mdict["units"] = {n: series.units[n] for n in series.names}
    mdict["meta"] = {"format": FORMAT_ID, **{k: v for k, v in series.meta.items()}}
    with atomic_open(path, "wb") as f:
        savemat(f, mdict, do_compression=True, oned_as="column")
    return path


# ------------------------------------------------------------------ reader

def load_result(path: str | Path) -> TimeSeries:
    """Read a time series written by :func:`write` (``.npz``, ``.mat`` or ``.csv``).

    Parameters
    ----------
    path : str or pathlib.Path
        A file written by ``hasctl simulate --out DIR --format ...`` or
        ``SimulationResult.to_npz / to_mat / to_csv``.

    Returns
    -------
    TimeSeries
        The same names, units (e.g. ``theta_c`` [mrad]) and numbers (exact for ``.npz``
        and ``.mat``; 9 significant digits for ``.csv``); :attr:`~TimeSeries.meta` as
        written (``.csv``: none; a file with the older ``# provenance`` line gives that
        line as ``meta["provenance"]``).

    Raises
    ------
    ParameterError
        A missing file, an unknown suffix, a file that is not one of these layouts or is
        corrupt (one line naming the file and what is wrong).
    """
    path = Path(path)
    fmt = _format_of(path)
    if not path.is_file():
        raise ParameterError(f"time-series file {path}: "
                             + ("is a folder" if path.is_dir() else "not found")
                             + "; allowed an existing .npz, .mat or .csv file")
    reader = {"csv": _read_csv, "npz": _read_npz, "mat": _read_mat}[fmt]
    try:
        names, units, rows, meta = reader(path)
    except ParameterError as exc:
        raise ParameterError(f"time-series file {path}: {exc}") from None
    except Exception as exc:       # any parser failure of a corrupt file: one line
        raise ParameterError(f"time-series file {path}: not a readable .{fmt} file "
                             f"({type(exc).__name__}: {one_line(str(exc), 160)})") from None
    try:
        return _checked(names, units, rows, meta)
    except ParameterError as exc:
        raise ParameterError(f"time-series file {path}: {exc}") from None


def _format_of(path: Path) -> str:
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ParameterError(f"time-series file {path}: suffix {shorten(path.suffix)} is not "
                             f"known; allowed: {', '.join('.' + f for f in FORMATS)}")
    return fmt


def _read_csv(path: Path):
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ParameterError("is not UTF-8 text; allowed a CSV file written by hasctl") \
            from None
    lines = text.splitlines()
    # the older layout has one '# <provenance>' line after the header (still read)
    meta = {"provenance": lines[1][1:].strip()} if len(lines) > 1 and \
        lines[1].startswith("#") else {}
    first_row = 2 if meta else 1
    if len(lines) <= first_row:
        raise ParameterError("is not a hasctl CSV time series (a header 'name [unit],...', "
                             "then one row per sample)")
    names, units = [], []
    for col in lines[0].split(","):
        m = _CSV_HEADER.match(col)
        if m is None:
            raise ParameterError(f"header column {shorten(col)} is not 'name [unit]'")
        names.append(m.group(1))
        units.append(m.group(2))
    try:
        rows = np.loadtxt(lines[first_row:], delimiter=",", ndmin=2, dtype=float)
    except ValueError as exc:
        raise ParameterError(f"a row is not {len(names)} numbers ({one_line(str(exc), 120)})") \
            from None
    if rows.shape[1] != len(names):
        raise ParameterError(f"rows of {rows.shape[1]} values under {len(names)} header "
                             "columns; allowed one value per column")
    return names, units, list(rows.T), meta


def _read_npz(path: Path):
    with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
        missing = [k for k in _RESERVED if k not in z.files]
        if missing:
            raise ParameterError(f"has no {', '.join(missing)} entry; not a hasctl .npz "
                                 "time series")
        names = _strings(z["names"], "names")
        units = _strings(z["units"], "units")
        meta_arr = z["meta"]
        if meta_arr.ndim != 0 or meta_arr.dtype.kind != "U":
            raise ParameterError("meta is not a JSON string")
        meta = json.loads(str(meta_arr))
        absent = [n for n in names if n not in z.files]
        if absent:
            raise ParameterError(f"signals named in 'names' are missing: "
                                 f"{shorten(', '.join(absent))}")
        rows = [z[n] for n in names]
    return names, units, rows, _meta_checked(meta)


def _read_mat(path: Path):
    from scipy.io import loadmat
    d = loadmat(path, simplify_cells=True)
    for k in ("units", "meta"):
        if not isinstance(d.get(k), dict):
            raise ParameterError(f"has no struct '{k}'; not a hasctl .mat time series")
    units_map = d["units"]
    names = list(units_map)
    units = [units_map[n] for n in names]
    if not all(isinstance(u, str) for u in units):
        raise ParameterError("a field of the struct 'units' is not a string")
    absent = [n for n in names if n not in d]
    if absent:
        raise ParameterError(f"signals named in 'units' are missing: "
                             f"{shorten(', '.join(absent))}")
    rows = [np.atleast_1d(d[n]) for n in names]
    return names, units, rows, _meta_checked(d["meta"])


def _strings(arr, what) -> list:
    if arr.ndim != 1 or arr.dtype.kind != "U":
        raise ParameterError(f"'{what}' is not a list of strings")
    return [str(s) for s in arr]


def _meta_checked(meta) -> dict:
    """The meta fields of :data:`META_FIELDS` from a decoded ``meta`` (format checked)."""
    if not isinstance(meta, dict):
        raise ParameterError("meta is not a table of fields")
    if meta.get("format") != FORMAT_ID:
        raise ParameterError(f"meta.format = {shorten(meta.get('format'))}; allowed "
                             f"'{FORMAT_ID}'")
    out: dict[str, object] = {}
    for key, kind in META_FIELDS:
        if key not in meta:
            continue
        v = meta[key]
        if isinstance(v, np.generic) or (isinstance(v, np.ndarray) and v.size == 1):
            v = v.item()
        if kind is str and isinstance(v, str):
            out[key] = v
        elif kind is float and isinstance(v, (int, float)) and not isinstance(v, bool):
            out[key] = float(v)
        elif (kind is int and isinstance(v, (int, float)) and not isinstance(v, bool)
              and float(v).is_integer()):
            out[key] = int(v)
        else:
            raise ParameterError(f"meta.{key} = {shorten(v)} is not a {kind.__name__}")
    return out


def _checked(names, units, rows, meta) -> TimeSeries:
    """The decoded entries as a TimeSeries; refuse what a written series cannot be."""
    if not names or names[0] != TIME_NAME:
        raise ParameterError(f"the first signal is {shorten(names[:1])}; allowed "
                             f"'{TIME_NAME}' [s] first")
    for n, r in zip(names, rows, strict=True):
        if not isinstance(r, np.ndarray) or r.ndim != 1 or r.dtype.kind not in "fiu":
            raise ParameterError(f"signal {shorten(n)} is not a vector of real numbers")
    sizes = {len(r) for r in rows}
    if len(sizes) != 1 or 0 in sizes:
        raise ParameterError(f"signals of different or zero lengths ({sorted(sizes)}); "
                             "allowed one length >= 1 for all")
    t = np.asarray(rows[0], dtype=float)
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ParameterError("the times t [s] are not finite and strictly increasing")
    return TimeSeries(names, units, np.vstack([np.asarray(r, dtype=float) for r in rows]),
                      meta)
