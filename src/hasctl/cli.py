"""The ``hasctl`` command.

Each subcommand lives in its own module under :mod:`hasctl.commands` and
exposes ``register(subparsers)``; :data:`COMMANDS` lists them in the order
shown by ``hasctl --help``. Errors from bad input or failed runs are printed
as one line (exit status 2); ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import signal
import sys
import threading
import warnings

from . import __version__
from .errors import (
    HasctlWarning,
    ParameterError,
    SimulationError,
    command_line_interface,
    one_line,
    shorten,
    suggest,
)

__all__ = ["main", "build_parser", "COMMANDS"]

COMMANDS = ["model", "frequency", "fuzzy", "simulate", "sweep", "tune", "montecarlo",
            "sensitivity", "report"]


_CHOICE = re.compile(r"invalid choice: '(?P<v>[^']*)' \(choose from (?P<c>.*)\)")
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$",
                              re.IGNORECASE)


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM, so that every clean-up runs as on Ctrl-C."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are ONE line, with the close match of a bad choice.

    Negative numbers in e-notation (``--at -1e-3 0``) are values, not options.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        """Print ``<prog>: error: <message>`` as one line and exit with status 2."""
        m = _CHOICE.search(message)
        if m:
            choices = re.findall(r"'([^']*)'", m.group("c"))
            message = message.replace(f"'{m.group('v')}'",
                                      f"'{m.group('v')}'{suggest(m.group('v'), choices)}", 1)
        message = one_line(message)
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
    parser.add_argument("--validate-only", action="store_true", help=argparse.SUPPRESS)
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
        Exit status: 0 success, 2 bad input, a failed run or an internal error (one line
        on stderr; ``--debug`` shows the traceback), 130 interrupted (Ctrl-C), 141 standard
        output closed by the reader (``hasctl model | head -1``: quietly, as a process
        ended by SIGPIPE), 143 terminated (SIGTERM).

    Notes
    -----
    Every command checks all of its input (files, values, output paths) in its
    ``prepare(args)`` step before any long work; the hidden option
    ``--validate-only`` stops after it (used by the reliability campaign).
    Warnings are printed as one line each, ``hasctl <command>: warning: ...``, each
    message once per run.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    name = f"hasctl {args.command}"
    with _one_line_warnings(name), _sigterm_raises(), _compilation_notice(name) as notice, \
            command_line_interface():
        status = _run(args, name)
        notice["succeeded"] = status == 0
        return status


def _run(args: argparse.Namespace, name: str) -> int:
    """Run the parsed command; every failure is one stderr line and an exit status."""
    try:
        if args.validate_only:
            args.prepare(args)
            print(f"{name}: arguments valid")
            return 0
        return int(args.func(args) or 0)
    except BrokenPipeError:
        return _closed_pipe()
    except (ParameterError, SimulationError, OSError) as exc:
        if args.debug:
            raise
        print(f"{name}: error: {_error_text(exc)}", file=sys.stderr)
        return 2
    except Terminated:
        if args.debug:
            raise
        print(f"{name}: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: still one line, never a traceback
        if args.debug:
            raise
        print(f"{name}: internal error: {type(exc).__name__}: {one_line(exc, 400)} "
              "(a bug in hasctl; rerun with --debug for the traceback and report it)",
              file=sys.stderr)
        return 2


_SIGPIPE_STATUS = 128 + 13
"""Exit status of a process ended by SIGPIPE (signal 13), as a shell reports it."""


def _closed_pipe() -> int:
    """End quietly after the reader closed standard output (``hasctl model | head -1``).

    Python ignores SIGPIPE, so writing to a closed pipe raises BrokenPipeError; the
    interpreter would raise it again when it flushes ``sys.stdout`` at exit. Standard
    output is pointed at the null device so that the final flush succeeds.
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # no real file descriptor (stdout replaced): nothing to do
        pass
    return _SIGPIPE_STATUS


def _error_text(exc: BaseException) -> str:
    """One line for an error; an OSError names its (shortened) file and its reason."""
    if isinstance(exc, OSError) and exc.strerror:
        files = [f for f in (exc.filename, exc.filename2) if f is not None]
        where = " -> ".join(shorten(str(f)) for f in files)
        return one_line(f"{where}: {exc.strerror}" if where else exc.strerror, 2000)
    return one_line(exc, 2000)


@contextlib.contextmanager
def _sigterm_raises():
    """SIGTERM raises :class:`Terminated` in the main thread while a command runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated()
    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _compilation_notice(name: str):
    """Announce on stderr, while the command runs, that numba compiles (a cache miss); after
    a command that compiled, compile every other entry point too
    (:func:`hasctl._warmup.compile_entry_points`), so that the notice's "once per
    installation" holds for every command."""
    from . import _numba_cache
    _numba_cache.announce_compilation(name)
    notice = {"succeeded": False}
    try:
        yield notice
        # only after a command that succeeded: a refused command ends at once
        if notice["succeeded"] and _numba_cache.compiled_here():
            from ._warmup import compile_entry_points
            compile_entry_points()
    finally:
        _numba_cache.announce_compilation(None)


@contextlib.contextmanager
def _one_line_warnings(name: str):
    """Show each warning as ``<name>: warning: <message>`` on one stderr line, once per
    run (a message repeated by later runs of the same command is not printed again)."""
    shown: set[str] = set()

    def show(message, category, filename, lineno, file=None, line=None):
        text = one_line(message, 2000)
        if text in shown:
            return
        shown.add(text)
        print(f"{name}: warning: {text}", file=sys.stderr)
    with warnings.catch_warnings():
        warnings.simplefilter("always", HasctlWarning)
        warnings.showwarning = show
        yield


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
