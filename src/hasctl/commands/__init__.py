"""Subcommands of the ``hasctl`` command line, one module each (see :mod:`hasctl.cli`)."""

from __future__ import annotations

import argparse

from ..parameters import TABLE5, load_parameters

__all__ = ["add_params_option", "params_from_args"]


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


def params_from_args(args):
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
