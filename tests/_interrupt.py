"""Interrupting a running command at a known point (hasctl._testhooks).

Tests that send a signal to a child ``hasctl`` process synchronise on an event the
command signals itself (it writes a marker file at the pause point and waits there),
never on sleeps: on a loaded machine a sleep is either too short (the command has not
got there) or too long (the command has finished).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

WAIT_S = 300.0
"""Longest wait for the command to reach its pause point [s] (numba may compile first)."""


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
            proc.kill()
            raise AssertionError(f"the command did not reach its pause point in {WAIT_S} s")
        time.sleep(0.01)
    return marker.read_text()
