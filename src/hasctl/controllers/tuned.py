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
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._toml import read_toml
from ..errors import ParameterError, suggest
from ..fs import display_path
from .gains import GainSet, with_file_source
from .strategy import STRUCTURES
from .strategy_tables import strategy_from_table
from .tuned_files import DEFAULT_WEIGHT, PROTOCOLS, WEIGHTS, data_path, read_tuned_gains  # noqa: F401  (their old path)
from .tuned_files import check_tuning_table as _check_tuning  # noqa: F401

if TYPE_CHECKING:
    from .strategy import Strategy

__all__ = ["WEIGHTS", "DEFAULT_WEIGHT", "DEFAULT_GAINS", "GAIN_SETS", "PROTOCOLS",
           "named_gains", "data_path", "read_tuned_gains", "read_intelligent_tuning",
           "read_strategy_tuning", "tuned_pid_gains", "tuned_intelligent", "tuned_classical"]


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
    p = Path(path)
    data = read_toml(p, "intelligent tuning")
    tuning = data.pop("tuning", None)
    if not isinstance(tuning, dict):
        raise ParameterError(f"intelligent tuning file {p}: no [tuning] table")
    st = strategy_from_table(data, source=display_path(p),
                             bases=STRUCTURES if bases is None else bases)
    return st.replace(gains=with_file_source(st.gains, p)), tuning


read_intelligent_tuning = read_strategy_tuning
"""The reader of ``hasctl tune --strategy intelligent``'s file (:func:`read_strategy_tuning`)."""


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


_GAIN_SET_NAMES = ("pso-tuned", "hand-tuned", "pso-tuned-low", "pso-tuned-high")


def __getattr__(name: str) -> Any:
    # the stored sets are read when first asked for, not when the package is imported
    if name == "DEFAULT_GAINS":
        return tuned_pid_gains()
    if name == "GAIN_SETS":
        return _gain_sets()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@functools.cache
def _gain_sets() -> dict:
    return {"pso-tuned": tuned_pid_gains(), "hand-tuned": None, "pso-tuned-low": None,
            "pso-tuned-high": None}


DEFAULT_GAINS: GainSet
"""The package's default PID gains: the stored PSO-tuned set of the default weight
(``hasctl/data/pid_gains.toml``, read when first used), used by ``STRATEGIES["pid"]`` and
by every analysis whose ``gains`` argument is omitted.
:data:`~hasctl.controllers.gains.HAND_TUNED` stays available by name."""

GAIN_SETS: dict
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
    if name not in _GAIN_SET_NAMES:
        raise ParameterError(f"gain set '{name}' is unknown{suggest(name, _GAIN_SET_NAMES)}; "
                             f"allowed: {', '.join(_GAIN_SET_NAMES)} or a gain file (.toml)")
    if name == "hand-tuned":
        return HAND_TUNED
    tag = name[len("pso-tuned-"):] if name.startswith("pso-tuned-") else "default"
    return tuned_pid_gains(tag)
