"""The stored PSO-tuned controller sets (package data) and the readers of tuned files.

The package ships, for each of three force-fight weights of the tuning cost
(:data:`WEIGHTS`), the PSO-tuned PID baseline (``data/pid_gains*.toml``) and the
PSO-tuned intelligent strategy (``data/intelligent_tuning*.toml``); the default
weight's sets are the package's defaults (``STRATEGIES["pid"]``,
``STRATEGIES["intelligent"]``, every analysis' default gains). The fair-comparison
protocol (:mod:`hasctl.tuning.run`) adds the classical strategy
(``data/classical_tuning.toml``, trajectory + feed-forward + fixed PIDs, written by
``hasctl tune --strategy classical``); until that file exists ``classical`` is the
``pid+traj+ff`` ablation of the stored intelligent file. The sets tuned on the step
alone before the fair protocol are kept as ``data/<file>_step_only.toml``
(:data:`PROTOCOLS`, strategies ``pid-step-only``, ``classical-step-only``,
``intelligent-step-only``). ``hasctl tune`` writes the files
(:mod:`hasctl.tuning.store`); this module reads them, with the checks a stored file
must pass.
"""

from __future__ import annotations

import functools
import math
import numbers
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from .._toml import read_toml
from ..errors import ParameterError, check_choice, shorten, suggest
from ..fs import display_path
from .gains import GainSet, gains_from_dict, with_file_source

if TYPE_CHECKING:
    from .strategies import Strategy

__all__ = ["WEIGHTS", "DEFAULT_WEIGHT", "DEFAULT_GAINS", "GAIN_SETS", "PROTOCOLS",
           "named_gains", "data_path", "read_tuned_gains", "read_intelligent_tuning",
           "read_strategy_tuning", "tuned_pid_gains", "tuned_intelligent", "tuned_classical"]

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


def _check_tuning(p, tuning):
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
    _check_tuning(p, tuning)
    gains = gains_from_dict(data, source=display_path(p))
    return with_file_source(gains, p), tuning


def read_strategy_tuning(path: str | Path, bases: dict | None = None) -> tuple[Strategy, dict]:
    """Read a tuned strategy file (``hasctl tune --strategy intelligent`` or ``classical``).

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file (strategy layout of :mod:`hasctl.controllers.strategies` + ``[tuning]``;
        gains in [A/m, V/m, ...], ``trajectory_params`` omega [rad/s], zeta [-]).
    bases : dict, optional
        Named strategies its ``base`` is looked up in (default: the structures with
        the hand-tuned gains, so that the file alone defines the tuned values).

    Returns
    -------
    (Strategy, dict)
        The tuned strategy and the ``[tuning]`` table.
    """
    return read_intelligent_tuning(path, bases)


def read_intelligent_tuning(path: str | Path, bases: dict | None = None) -> tuple[Strategy, dict]:
    """Read a tuned strategy file (written by ``hasctl tune --strategy intelligent``).

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file (strategy layout of :mod:`hasctl.controllers.strategies` + ``[tuning]``;
        gains in [A/m, V/m, ...]).
    bases : dict, optional
        Named strategies its ``base`` is looked up in (default: the structures with
        the hand-tuned gains, so that the file alone defines the tuned values).

    Returns
    -------
    (Strategy, dict)
        The tuned strategy and the ``[tuning]`` table.
    """
    from .strategies import _STRUCTURES, strategy_from_dict
    p = Path(path)
    data = read_toml(p, "intelligent tuning")
    tuning = data.pop("tuning", None)
    if not isinstance(tuning, dict):
        raise ParameterError(f"intelligent tuning file {p}: no [tuning] table")
    st = strategy_from_dict(data, source=display_path(p),
                            bases=_STRUCTURES if bases is None else bases)
    return st.replace(gains=with_file_source(st.gains, p)), tuning


@functools.cache
def tuned_classical(weight: str = "default", protocol: str = "fair") -> Strategy | None:
    """The stored PSO-tuned classical strategy, or None before its first fair tuning.

    Parameters
    ----------
    weight : str
        Tag of :data:`WEIGHTS`.
    protocol : str
        Tag of :data:`PROTOCOLS`.

    Returns
    -------
    Strategy or None
        ``pid+traj+ff`` with the tuned PID gains [A/m, V/m, ...] and omega_tr [rad/s],
        zeta_tr [-], named ``classical``; None if ``data/classical_tuning*.toml`` does not
        exist.
    """
    p = data_path("classical", weight, protocol)
    if not p.is_file():
        return None
    return read_strategy_tuning(p)[0].replace(name="classical")


@functools.cache
def tuned_pid_gains(weight: str = "default") -> GainSet:
    """The stored PSO-tuned PID gains (package data), the PID baseline of the comparison.

    Parameters
    ----------
    weight : str
        Tag of :data:`WEIGHTS` whose tuned set to read.

    Returns
    -------
    GainSet
        SHA [A/m, A/(m s), A s/m, rad/s] and EMA [V/m, V/(m s), V s/m, rad/s] gains,
        with the file as their ``source``.
    """
    gains, _meta = read_tuned_gains(data_path("pid", weight))
    return gains


@functools.cache
def tuned_intelligent(weight: str = "default") -> Strategy:
    """The stored PSO-tuned intelligent strategy (package data).

    Parameters
    ----------
    weight : str
        Tag of :data:`WEIGHTS`.

    Returns
    -------
    Strategy
        ``intelligent`` with tuned ranges (centred on the tuned PID gains), input
        gains and force ranges (paper Eq. 20-22; gains in [A/m, V/m, ...]).
    """
    return read_intelligent_tuning(data_path("intelligent", weight))[0]


DEFAULT_GAINS = tuned_pid_gains()
"""The package's default PID gains: the stored PSO-tuned set of the default weight
(``hasctl/data/pid_gains.toml``), used by ``STRATEGIES["pid"]`` and by every analysis
whose ``gains`` argument is omitted. :data:`~hasctl.controllers.gains.HAND_TUNED` stays
available by name."""

GAIN_SETS = {"pso-tuned": DEFAULT_GAINS, "hand-tuned": None, "pso-tuned-low": None,
             "pso-tuned-high": None}
"""Gain sets by name (``--gains NAME`` on the command line); see :func:`named_gains`."""


def named_gains(name: str) -> GainSet:
    """A gain set by name: ``pso-tuned`` (default weight), ``pso-tuned-low``,
    ``pso-tuned-high`` (the other stored weights) or ``hand-tuned``.

    Parameters
    ----------
    name : str
        A key of :data:`GAIN_SETS`.

    Returns
    -------
    GainSet
        Gains [A/m, V/m, ...] with their name and source.
    """
    from .gains import HAND_TUNED
    if name not in GAIN_SETS:
        raise ParameterError(f"gain set '{name}' is unknown{suggest(name, GAIN_SETS)}; "
                             f"allowed: {', '.join(GAIN_SETS)} or a gain file (.toml)")
    if name == "hand-tuned":
        return HAND_TUNED
    tag = name[len("pso-tuned-"):] if name.startswith("pso-tuned-") else "default"
    return tuned_pid_gains(tag)
