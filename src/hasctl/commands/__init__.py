"""Subcommands of the ``hasctl`` command line, one module each (see :mod:`hasctl.cli`).

Every subcommand module has the same three functions (the protocol :mod:`hasctl.cli`
calls; documented here once):

``register(sub)``
    Add the subcommand's parser to ``sub`` (the ``hasctl`` subparsers,
    ``argparse._SubParsersAction``) with ``func=run`` and ``prepare=prepare`` as defaults.
``prepare(args)``
    Check every input of the parsed ``args`` (``argparse.Namespace``: files, values,
    output paths) before any long work, raising a one-line
    :class:`~hasctl.errors.ParameterError`; returns what ``run`` needs (the module's
    docstring says what). ``hasctl --validate-only`` stops after it.
``run(args)``
    Parse, call the library, print: returns the exit status (0 on success).

The option groups several subcommands share are defined here once (``add_*_option``).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ..parameters import TABLE5, load_parameters

if TYPE_CHECKING:
    from ..controllers.gains import GainSet
    from ..parameters import HASParameters

__all__ = ["add_params_option", "add_study_options", "add_uncertainty_option",
           "add_local_workers_option", "params_from_args", "gains_from_arg", "add_dask_options",
           "check_dask_options"]


def add_params_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--params FILE`` (a TOML parameter file overriding Table 5) to a subcommand.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--params", metavar="FILE",
                        help="TOML parameter file ([sha], [ema], [surface]; SI units) "
                             "overriding Table 5")


def add_study_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--scenario NAME|FILE`` and ``--strategy A,B,C`` of a study (``montecarlo``,
    ``sensitivity``; read by :func:`study_spec`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--scenario", metavar="NAME|FILE", default=None,
                        help="scenario name or TOML file (default: step)")
    parser.add_argument("--strategy", metavar="A,B,C", default=None,
                        help="comma-separated strategy names (default: "
                             "pid,classical,intelligent)")


def add_uncertainty_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--uncertainty FILE`` (the parameter tolerances of a study, :func:`study_spec`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--uncertainty", metavar="FILE", default=None,
                        help="uncertainty TOML (default: the packaged "
                             "uncertainty_default.toml)")


def add_local_workers_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--workers N`` defaulting to the CPUs available (checked by
    :func:`hasctl.simulation.workers.local_workers`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="local worker processes (default: the CPUs available; "
                             "1 = serial)")


def add_dask_options(parser: argparse.ArgumentParser, what: str) -> None:
    """Add ``--dask ADDRESS`` and ``--dask-local N`` to a subcommand.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    what : str
        What runs on the cluster, for the help text (e.g. ``"the runs"``).
    """
    parser.add_argument("--dask", metavar="ADDRESS", default=None,
                        help=f"run {what} on an existing Dask scheduler (tcp://host:8786)")
    parser.add_argument("--dask-local", type=int, default=None, metavar="N",
                        help=f"run {what} on a local Dask cluster of N worker processes")


def check_dask_options(args: argparse.Namespace) -> bool:
    """Check ``--dask`` / ``--dask-local`` (:func:`add_dask_options`).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.

    Returns
    -------
    bool
        Whether a Dask cluster is asked for.

    Raises
    ------
    ParameterError
        Both given, an empty address, a worker count outside [1, 256], or
        dask.distributed not installed.
    """
    from ..errors import ParameterError, check_int
    if args.dask is not None and args.dask_local is not None:
        raise ParameterError("--dask and --dask-local exclude each other; allowed one")
    if args.dask_local is not None:
        check_int("--dask-local", args.dask_local, low=1, high=256)
    if args.dask is not None and not args.dask.strip():
        raise ParameterError("--dask '' is empty; allowed a scheduler address such as "
                             "tcp://host:8786")
    if args.dask is None and args.dask_local is None:
        return False
    import importlib.util
    if importlib.util.find_spec("distributed") is None:
        raise ParameterError("--dask/--dask-local need dask.distributed: pip install "
                             "'hasctl[dask]'")
    return True


def params_from_args(args: argparse.Namespace) -> HASParameters:
    """Return the parameter set selected by ``--params`` (Table 5 if absent).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments of a subcommand that called :func:`add_params_option`.

    Returns
    -------
    HASParameters
    """
    return load_parameters(args.params) if getattr(args, "params", None) else TABLE5


def gains_from_arg(value: str | None) -> GainSet:
    """The gain set named by ``--gains``: a name (``pso-tuned``, ``pso-tuned-low``,
    ``pso-tuned-high``, ``hand-tuned``) or a TOML gain file; None gives the default
    (the stored PSO-tuned set).

    Parameters
    ----------
    value : str or None
        The option's value.

    Returns
    -------
    GainSet
        Gains [A/m, V/m, ...] with their name and source file.
    """
    from ..controllers.gains import load_gains
    from ..controllers.tuned import DEFAULT_GAINS, GAIN_SETS, named_gains
    if value is None:
        return DEFAULT_GAINS
    if value in GAIN_SETS or not value.endswith(".toml"):
        return named_gains(value)
    return load_gains(value)


def study_spec(args, noise: str, linear: bool):
    """The study definition of ``hasctl montecarlo`` and ``hasctl sensitivity`` from
    ``--scenario`` (a name or a TOML file), ``--strategy`` (comma-separated),
    ``--uncertainty`` and ``--seed``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    noise : {"ideal", "typical"}
        Sensor model of the study.
    linear : bool
        Whether the study computes the linear margins of each sample (GM [dB], PM [deg]).

    Returns
    -------
    StudySpec
        Scenario (times [s]), strategies, seed, uncertainty, noise, linear.
    """
    from pathlib import Path

    from ..errors import ParameterError, suggest
    from ..montecarlo.study import _new_spec
    from ..montecarlo.uncertainty import load_uncertainty
    from ..simulation.scenarios import SCENARIOS, get_scenario, load_scenario
    sc_arg = args.scenario or "step"
    if sc_arg in SCENARIOS:
        sc = get_scenario(sc_arg)
    elif sc_arg.endswith(".toml") or Path(sc_arg).exists():
        sc = load_scenario(sc_arg)
    else:
        raise ParameterError(f"--scenario {sc_arg!r} is neither a known name"
                             f"{suggest(sc_arg, SCENARIOS)} nor a file; names: "
                             f"{', '.join(SCENARIOS)}")
    strategies = [s.strip() for s in (args.strategy or "pid,classical,intelligent").split(",")]
    unc = load_uncertainty(args.uncertainty)
    seed = 0 if args.seed is None else args.seed
    return _new_spec(sc, strategies, seed, unc, noise, linear)
