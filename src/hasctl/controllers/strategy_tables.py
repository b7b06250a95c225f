"""Strategies from tables: the TOML layout of a strategy file, read into a :class:`Strategy`.

The layout is described in :mod:`hasctl.controllers.strategies` (the registry, whose
:func:`~hasctl.controllers.strategies.strategy_from_dict` and
:func:`~hasctl.controllers.strategies.load_strategy` are the public readers). Here:
:func:`strategy_from_table` (the reader, given where ``base`` names are looked up),
:func:`design_from_dict` (a ``[design]`` table) and :func:`tuned_file_as_strategy` (a file
written by ``hasctl tune`` as a strategy table).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._toml import read_toml, replace_from_table
from ..errors import ParameterError, check_file, check_table, shorten, suggest
from ..parameters import parameters_from_dict
from ..plant.options import PlantOptions
from .design import DesignModel
from .force import ForceLoopParams, PositionScaling
from .gains import GainSet, gains_from_dict, load_gains
from .lti import controller_from_table
from .ranges import GainRanges
from .strategy import Strategy
from .trajectory import TrajectoryParams
from .tuned_files import read_tuned_gains

if TYPE_CHECKING:
    from collections.abc import Callable

__all__ = ["strategy_from_table", "design_from_dict", "tuned_file_as_strategy", "KEYS"]

KEYS = ("base", "name", "trajectory", "feedforward", "fuzzy", "force_loop", "ff_load",
         "schedule_rate", "gains", "ranges", "trajectory_params", "scaling", "force", "design",
         "controllers")
"""Top-level keys of a strategy table."""
_DESIGN_KEYS = ("name", "params", "options")


def design_from_dict(data: dict, source: str = "design") -> DesignModel:
    """Build a design model from a ``[design]`` table.

    Parameters
    ----------
    data : dict
        ``name`` (str), ``params`` (a parameter table ``{sha: {...}, ema: {...},
        surface: {...}}`` in SI units overriding Table 5) and ``options``
        (``valve_law``, ``efficiency``, ``limits``).
    source : str
        Origin used in error messages.

    Returns
    -------
    DesignModel
    """
    check_table(data, source, "[design]", _DESIGN_KEYS, "design.{}")
    params = parameters_from_dict(data.get("params", {}), source=f"{source} [design.params]")
    opts = check_table(data.get("options", {}), source, "[design.options]",
                       ("valve_law", "efficiency", "limits"), "design.options.{}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise ParameterError(f"{source}: design.name = {shorten(name)} must be a string")
    return DesignModel(params, PlantOptions(**opts), name=name)




def _gains_file(name, base, source, base_dir) -> GainSet:
    """The gain set of ``gains = "file.toml"`` (relative to ``base_dir``)."""
    path = check_file(name, base_dir, f"{source}: gains",
                      'a [gains] table or the name of a gain file ("file.toml")',
                      "a gain file ([sha], [ema] as hasctl tune writes it)")
    data = read_toml(path, "gain")
    if isinstance(data.get("tuning"), dict):
        return read_tuned_gains(path)[0]
    return load_gains(path, base=base)


def _controllers(table, source, base_dir) -> dict:
    if not isinstance(table, dict):
        raise ParameterError(f"{source}: [controllers] must be a table with [controllers.sha], "
                             "[controllers.ema], [controllers.sha_force] and/or "
                             f"[controllers.ema_force], got {type(table).__name__}")
    out = {}
    loops = ("sha", "ema", "sha_force", "ema_force")
    for loop, t in table.items():
        if loop not in loops:
            raise ParameterError(f"{source}: unknown table [controllers.{shorten(loop)}]"
                                 f"{suggest(str(loop), loops)}; allowed: {', '.join(loops)}")
        out[f"{loop}_controller"] = controller_from_table(t, loop, source, base_dir)
    return out


def strategy_from_table(data: dict, source: str = "strategy", bases: Any = None,
                        base_dir: str | Path | None = None,
                        registry: Callable[[str], Strategy] | None = None) -> Strategy:
    """Build a strategy from a dict (the TOML layout of the module docstring).

    Parameters
    ----------
    data : dict
        Keys as in the module docstring; ``base`` names the starting strategy.
    source : str
        Origin used in error messages.
    bases : dict, optional
        Where ``base`` names are looked up (a mapping name -> Strategy; None: ``registry``).
    base_dir : str or pathlib.Path, optional
        Folder that file names (``gains = "file.toml"``, ``[controllers.<loop>] ss``) are
        relative to (the strategy file's folder; default the working directory).
    registry : callable, optional
        ``name -> Strategy`` for ``bases = None`` (the registry's ``get_strategy``, passed
        down by :func:`hasctl.controllers.strategies.strategy_from_dict`).

    Returns
    -------
    Strategy
        Values in the units of the TOML layout (SI; gains in [A/m], [V/m], ...).

    Raises
    ------
    ParameterError
        Unknown keys (with the close match) or invalid values.
    """
    data = check_table(data, source, "a strategy", KEYS)
    base_name = data.get("base", "pid")
    if bases is None and registry is not None:
        base = registry(base_name)
    elif bases is not None and isinstance(base_name, str) and base_name in bases:
        base = bases[base_name]
    else:
        names = bases or ()
        raise ParameterError(f"{source}: base {shorten(base_name)} is unknown"
                             f"{suggest(str(base_name), names)}; allowed: {', '.join(names)}")
    kw = {k: data[k] for k in ("name", "trajectory", "feedforward", "fuzzy", "force_loop",
                               "ff_load", "schedule_rate") if k in data}
    if isinstance(data.get("gains"), str):
        kw["gains"] = _gains_file(data["gains"], base.gains, source, base_dir)
    elif "gains" in data:
        kw["gains"] = gains_from_dict(data["gains"], base=base.gains, source=source)
    if "controllers" in data:
        kw.update(_controllers(data["controllers"], source, base_dir))
    for key, cls in (("ranges", GainRanges), ("trajectory_params", TrajectoryParams),
                     ("scaling", PositionScaling), ("force", ForceLoopParams)):
        if key in data:
            kw[key] = replace_from_table(cls, data[key], getattr(base, key), key, source)
    if "design" in data:
        kw["design"] = design_from_dict(data["design"], source)
    kw.setdefault("name", data.get("base", base.name) if "base" in data else "custom")
    return base.replace(**kw)


_GAIN_FILE_KEYS = ("name", "source", "sha", "ema")
"""Top-level keys of a gain file (``hasctl tune``'s PID output, ``solo_gains.toml``)."""


def tuned_file_as_strategy(data: dict) -> dict:
    """The strategy table of a file written by ``hasctl tune`` (or of any gain file).

    Parameters
    ----------
    data : dict
        The file's TOML content.

    Returns
    -------
    dict
        ``data`` without its ``[tuning]`` table (the record of the tuning, not a
        controller setting); a gain file (only ``name``, ``source``, ``[sha]``,
        ``[ema]`` besides ``[tuning]``) becomes ``base = "pid"`` with ``[gains]`` =
        the file's gains [A/m, V/m, ...]. Any other table is returned unchanged.
    """
    if not isinstance(data.get("tuning"), dict):
        return data
    out = {k: v for k, v in data.items() if k != "tuning"}
    if ("sha" in out or "ema" in out) and set(out) <= set(_GAIN_FILE_KEYS):
        return {"base": "pid", "name": "pid", "gains": out}
    return out
