"""The stored folder of a Monte Carlo study: ``state.json`` and ``runs.csv``, written and
read back (layout: :mod:`hasctl.montecarlo.study`).

Below the runner (:mod:`.study`), the statistics (:mod:`.stats`) and the renderer
(:mod:`.readme`), which all read the folder through it; it imports none of them.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from ..errors import ParameterError, check_int, shorten
from .runs import StudySpec, columns

__all__ = ["STATE_KIND", "STATE_VERSION", "load_study", "read_runs", "spec_from_state"]

STATE_KIND = "hasctl-montecarlo"
STATE_VERSION = 1


def _csv_cell(v) -> str:
    """One cell of ``runs.csv``: the shortest round-trip text of a number (``repr``), None
    empty, booleans 1/0 (data, not report text: :func:`hasctl.output.fmt` is not used)."""
    if v is None:
        return ""
    import numpy as np
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def _csv_text(rows, cols) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for r in rows:
        w.writerow([_csv_cell(r.get(c)) for c in cols])
    return buf.getvalue()


def _spec_state(spec: StudySpec, n: int) -> dict:
    return {"kind": STATE_KIND, "version": STATE_VERSION, "n": n, "seed": spec.seed,
            "strategies": list(spec.strategies), "noise": spec.noise, "linear": spec.linear,
            "metrics": list(spec.metrics), "columns": columns(spec),
            "scenario": spec.scenario.to_toml(), "uncertainty": spec.uncertainty.to_toml(),
            "uncertainty_source": spec.uncertainty.source}


def spec_from_state(state: dict) -> tuple[StudySpec, int]:
    """The study of a ``state.json`` document.

    Parameters
    ----------
    state : dict
        The parsed state file.

    Returns
    -------
    tuple
        ``(spec, n)``.

    Raises
    ------
    ParameterError
        Not a state file of this version, or invalid contents.
    """
    import tomllib

    from ..simulation.scenarios import scenario_from_dict
    from .uncertainty import uncertainty_from_dict
    if not isinstance(state, dict) or state.get("kind") != STATE_KIND:
        raise ParameterError(f"not a hasctl montecarlo state file (kind {shorten(state.get('kind') if isinstance(state, dict) else state)}); allowed kind '{STATE_KIND}'")  # noqa: E501
    if state.get("version") != STATE_VERSION:
        raise ParameterError(f"state file version {shorten(state.get('version'))}; allowed "
                             f"{STATE_VERSION}")
    try:
        sc = scenario_from_dict(tomllib.loads(state["scenario"]), source="state scenario")
        unc = uncertainty_from_dict(tomllib.loads(state["uncertainty"]),
                                    source=str(state.get("uncertainty_source", "state")))
        spec = StudySpec(sc, tuple(state["strategies"]), unc, int(state["seed"]),
                         state["noise"], bool(state["linear"]), tuple(state["metrics"]))
        n = check_int("state n", state["n"], low=1)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, ParameterError):
            raise
        raise ParameterError(f"state file is incomplete or invalid ({shorten(str(exc))})") \
            from None
    if columns(spec) != state.get("columns"):
        raise ParameterError("state file: its columns do not match its study definition")
    return spec, n


def load_study(out: str | Path) -> tuple[StudySpec, int, dict]:
    """Read the study in folder ``out``.

    Parameters
    ----------
    out : str or pathlib.Path
        A Monte Carlo output folder.

    Returns
    -------
    tuple
        ``(spec, n, state)``.

    Raises
    ------
    ParameterError
        No state file, or an invalid one.
    """
    p = Path(out) / "state.json"
    try:
        state = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"{out}: no Monte Carlo study here (no state.json); allowed a "
                             "folder written by hasctl montecarlo") from None
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{p}: cannot be read as JSON ({shorten(str(exc))})") from None
    try:
        spec, n = spec_from_state(state)
    except ParameterError as exc:
        raise ParameterError(f"{p}: {exc}") from None
    return spec, n, state


def read_runs(out: str | Path, spec: StudySpec | None = None) -> dict:
    """Read ``runs.csv`` into columns.

    Parameters
    ----------
    out : str or pathlib.Path
        The output folder.
    spec : StudySpec, optional
        The study (default: read from ``state.json``).

    Returns
    -------
    dict
        Column name -> list (``index`` and ``noise_seed`` int, ``strategy``, ``status``,
        ``message`` str, every other column float [its unit], NaN where empty).
    """
    if spec is None:
        spec = load_study(out)[0]
    cols = columns(spec)
    data: dict[str, list] = {c: [] for c in cols}
    text_cols = ("strategy", "status", "message")
    with open(Path(out) / "runs.csv", newline="", encoding="utf-8") as f:
        r = csv.reader(f)
        header = next(r)
        if header != cols:
            raise ParameterError(f"{out}/runs.csv: header does not match the study's columns")
        for row in r:
            for c, v in zip(cols, row, strict=True):
                if c in text_cols:
                    data[c].append(v)
                elif c in ("index", "noise_seed"):
                    data[c].append(int(v))
                else:
                    data[c].append(float(v) if v != "" else math.nan)
    return data


def _write_state(out: Path, state: dict) -> None:
    from ..fs import atomic_write_text
    atomic_write_text(out / "state.json", json.dumps(state, indent=1) + "\n")
