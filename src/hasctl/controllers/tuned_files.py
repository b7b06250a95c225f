"""Where the stored tuned files are (package data) and the reader of a tuned gain file.

The names of the stored files (:func:`data_path`: strategy x force-fight weight x tuning
protocol; :func:`solo_path`, the survivors' solo gains) and :func:`read_tuned_gains` with
the checks a tuned gain file must pass. The strategies read from those files are in
:mod:`hasctl.controllers.tuned`; the registry of named strategies is
:mod:`hasctl.controllers.strategies`.
"""

from __future__ import annotations

import math
import numbers
from importlib import resources
from pathlib import Path

from .._toml import read_toml
from ..errors import ParameterError, check_choice, shorten
from ..fs import display_path
from .gains import GainSet, gains_from_dict, load_gains, with_file_source

__all__ = ["WEIGHTS", "DEFAULT_WEIGHT", "PROTOCOLS", "data_path", "read_tuned_gains",
           "check_tuning_table", "solo_path", "solo_gains"]

DEFAULT_WEIGHT = 1.0
"""Force-fight weight of the tuning cost [mrad s/kN]: with HAND_TUNED the two terms are 4.8
and 3.2."""

WEIGHTS = {"low": 0.25, "default": DEFAULT_WEIGHT, "high": 4.0}
"""Named force-fight weights [mrad s/kN] of the stored tuned sets (tag -> weight)."""

_FILES = {"pid": "pid_gains", "classical": "classical_tuning",
          "intelligent": "intelligent_tuning"}
PROTOCOLS = {"fair": "", "step-only": "_step_only"}
"""Tuning protocols of the stored files (tag -> file-name suffix): ``fair`` (the defaults:
step + dynamic cost, robustness constraint, classical tuned too) and ``step-only`` (the
sets tuned on the step alone, kept for comparison)."""
# key -> type required when reading [tuning]
_TUNING_TYPES = {"seed": int, "cost": float, "cost_definition": str, "command": str, "date": str,
                 "bounds": list, "n_iter": int, "n_evaluations": int, "n_rejected": int,
                 "n_nonfinite": int, "stop_reason": str, "x_best": list, "pso": dict}


def data_path(strategy: str = "pid", weight: str = "default", protocol: str = "fair") -> Path:
    """Path of a stored tuning file in the package data.

    Parameters
    ----------
    strategy : {"pid", "classical", "intelligent"}
        Which strategy of the comparison.
    weight : str
        Tag of :data:`WEIGHTS` (``"default"`` -> ``pid_gains.toml``; others get a suffix).
    protocol : {"fair", "step-only"}
        Tag of :data:`PROTOCOLS` (``"step-only"`` -> ``pid_gains_step_only.toml``).

    Returns
    -------
    pathlib.Path
        ``src/hasctl/data/<file>.toml`` (inside the installed package; its gains in
        [A/m], [V/m], ...); the file need not exist (``classical`` before its first
        fair tuning).
    """
    check_choice("tuning strategy", strategy, _FILES)
    check_choice("tuning weight tag", weight, WEIGHTS)
    check_choice("tuning protocol", protocol, PROTOCOLS)
    suffix = ("" if weight == "default" else f"_{weight}") + PROTOCOLS[protocol]
    return Path(str(resources.files("hasctl") / "data" / f"{_FILES[strategy]}{suffix}.toml"))


def check_tuning_table(p: object, tuning: object) -> None:
    """Raise a one-line ParameterError unless ``tuning`` is a complete ``[tuning]`` table.

    Parameters
    ----------
    p : object
        The file (for messages).
    tuning : object
        The file's ``[tuning]`` table: each key of the tuning record with its type
        (``cost`` a finite real [-], ``seed``, counts, ``bounds``, ``x_best``, ...).
    """
    if not isinstance(tuning, dict):
        raise ParameterError(f"tuned file {p}: no [tuning] table; this is a plain gain or "
                             "strategy file")
    for k, typ in _TUNING_TYPES.items():
        if k not in tuning:
            raise ParameterError(f"tuned file {p}: [tuning] lacks '{k}'")
        v = tuning[k]
        ok = (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
              if typ is float else isinstance(v, typ) and not isinstance(v, bool))
        if not ok:
            raise ParameterError(f"tuned file {p}: tuning.{k} = {shorten(v)} must be "
                                 f"{'a finite real' if typ is float else 'a ' + typ.__name__}")


def read_tuned_gains(path: str | Path) -> tuple[GainSet, dict]:
    """Read a tuned gain file (written by :func:`hasctl.tuning.store.write_tuned_gains`).

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file: ``[sha]``, ``[ema]`` with ``kp`` [A/m or V/m], ``ki``, ``kd``,
        ``omega_d`` [rad/s], and ``[tuning]``.

    Returns
    -------
    (GainSet, dict)
        The gains (named by the file, with the file as their source) and the
        ``[tuning]`` table (with its ``pso`` sub-table).

    Raises
    ------
    ParameterError
        Unreadable or invalid TOML, no ``[tuning]`` table, a gain missing from
        ``[sha]``/``[ema]`` (a tuned file must be complete, nothing is filled in
        from defaults), or a metadata entry missing or of the wrong type.
    """
    p = Path(path)
    data = read_toml(p, "tuned gain")
    tuning = data.get("tuning")
    if not isinstance(tuning, dict):
        raise ParameterError(f"tuned gain file {p}: no [tuning] table; this is a plain gain "
                             "file (read it with hasctl.controllers.load_gains)")
    for sec in ("sha", "ema"):
        got = data.get(sec)
        missing = [k for k in ("kp", "ki", "kd", "omega_d")
                   if not isinstance(got, dict) or k not in got]
        if missing:
            raise ParameterError(f"tuned gain file {p}: [{sec}] lacks {', '.join(missing)}; "
                                 "a tuned file must give every gain")
    check_tuning_table(p, tuning)
    gains = gains_from_dict(data, source=display_path(p))
    return with_file_source(gains, p), tuning


def solo_path() -> Path:
    """Path of the stored solo gains, ``src/hasctl/data/solo_gains.toml`` [A/m, V/m, ...].

    Returns
    -------
    pathlib.Path
    """
    return Path(str(resources.files("hasctl") / "data" / "solo_gains.toml"))


def solo_gains(path: str | Path | None = None) -> GainSet:
    """The stored solo gains as a :class:`GainSet` (``sha``: SHA survivor, ``ema``: EMA survivor).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        TOML file (default :func:`solo_path`); gains in [A/m], [V/m], ...

    Returns
    -------
    GainSet
    """
    return load_gains(solo_path() if path is None else path)
