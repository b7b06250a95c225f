"""The ``hasctl`` command.

Each subcommand lives in its own module under :mod:`hasctl.commands` and
exposes ``register(subparsers)``; :data:`COMMANDS` lists them in the order
shown by ``hasctl --help``. Errors from bad input or failed runs are printed
as one line (exit status 2); ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from . import __version__
from .errors import ParameterError, SimulationError, suggest

__all__ = ["main", "build_parser", "COMMANDS"]

COMMANDS = ["model", "frequency", "fuzzy", "simulate", "tune", "report"]


_CHOICE = re.compile(r"invalid choice: '(?P<v>[^']*)' \(choose from (?P<c>.*)\)")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are ONE line, with the close match of a bad choice."""

    def error(self, message):
        """Print ``<prog>: error: <message>`` as one line and exit with status 2."""
        m = _CHOICE.search(message)
        if m:
            choices = re.findall(r"'([^']*)'", m.group("c"))
            message = message.replace(f"'{m.group('v')}'",
                                      f"'{m.group('v')}'{suggest(m.group('v'), choices)}", 1)
        message = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every registered subcommand.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(
        prog="hasctl",
        description="Analyse and simulate the SHA/EMA hybrid actuation system "
                    "(Ur Rehman et al., Mathematics 2023, 11, 1576).")
    parser.add_argument("--version", action="version", version=f"hasctl {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"hasctl.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``hasctl`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 success, 2 bad input or failed run.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (ParameterError, SimulationError, OSError) as exc:
        if args.debug:
            raise
        print(f"hasctl {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hasctl {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
