"""Interrupting a running command at a known point (hasctl._testhooks).

Tests that send a signal to a child ``hasctl`` process synchronise on an event the
command signals itself (it writes a marker file at the pause point and waits there),
never on sleeps: on a loaded machine a sleep is either too short (the command has not
got there) or too long (the command has finished).

The child restores Python's Ctrl-C handler first: a test run started in the background
(``cmd &``, ``nohup``) hands its children SIGINT ignored, and Python then installs no
``KeyboardInterrupt`` handler - the case under test is a user's Ctrl-C in a terminal.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from pathlib import Path

WAIT_S = 300.0
"""Longest wait for the command to reach its pause point [s] (numba may compile first)."""

_CHILD = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
          "from hasctl.cli import main; sys.exit(main(sys.argv[1:]))")


def pause_env(point: str, marker: Path) -> dict:
    """The environment for a child that pauses at ``point`` and writes ``marker`` there."""
    return {**os.environ, "HASCTL_PAUSE_AT": point, "HASCTL_PAUSE_FILE": str(marker),
            "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1"}


def wait_for_pause(proc, marker: Path) -> str:
    """Wait until ``proc`` has written ``marker`` (it is then paused); return its line.

    Fails the test (AssertionError with the child's stderr) if the child exits first or
    does not get there within :data:`WAIT_S`.
    """
    t0 = time.monotonic()
    while not marker.exists():
        if proc.poll() is not None:
            _o, err = proc.communicate()
            raise AssertionError(f"the command ended (status {proc.returncode}) before its "
                                 f"pause point: {err[-2000:]}")
        if time.monotonic() - t0 > WAIT_S:
            raise AssertionError(f"the command did not reach its pause point in {WAIT_S} s")
        time.sleep(0.01)
    return marker.read_text()


@contextlib.contextmanager
def paused_command(argv: list[str], point: str, marker: Path):
    """Start ``hasctl ARGV`` paused at ``point``; yield the process once it is there.

    The process is killed and reaped on the way out if it is still running (a failed
    assertion leaves no child behind to trip a later test's ResourceWarning).
    """
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=pause_env(point, marker))
    try:
        wait_for_pause(proc, marker)
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
        with contextlib.suppress(ValueError, OSError):
            proc.communicate(timeout=60)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None and not stream.closed:
                stream.close()
