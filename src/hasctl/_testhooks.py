"""Synchronisation points for tests that interrupt a running command.

A test that sends a signal to a ``hasctl`` command must send it while the command is at
a known point of its work, not after a guessed sleep (on a loaded machine the command
may not have got there yet, or may have finished). Such a test sets two environment
variables for the child process:

``HASCTL_PAUSE_AT``
    ``<point>`` or ``<point>:<count>`` - the point to stop at (and, for a counted point,
    the least count, e.g. ``montecarlo.rows:10``: once at least 10 runs are written);
``HASCTL_PAUSE_FILE``
    a path the command writes (``<point> <count>``) when it gets there; it then waits,
    for at most :data:`PAUSE_LIMIT_S`, so that the test's signal arrives at that point.

Points: ``output.staged`` (:func:`hasctl.fs.output_folder`, the staging folder just
made), ``montecarlo.rows`` (:mod:`hasctl.montecarlo.study`, after each flush of rows and
``state.json``; the count is the runs done). Without ``HASCTL_PAUSE_AT`` a point costs
one dictionary look-up and does nothing; each point pauses once per process.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

__all__ = ["pause_point", "PAUSE_LIMIT_S"]

PAUSE_LIMIT_S = 120.0
"""Longest wait at a pause point [s]; the command then goes on."""

_paused: set[str] = set()


def pause_point(name: str, count: int | None = None) -> None:
    """Stop here if a test asked for it (module docstring); otherwise return at once.

    Parameters
    ----------
    name : str
        The point's name, e.g. ``"montecarlo.rows"``.
    count : int, optional
        The point's progress count (e.g. runs done); compared with the ``:<count>`` of
        ``HASCTL_PAUSE_AT``.
    """
    at = os.environ.get("HASCTL_PAUSE_AT")
    if not at or name in _paused:
        return
    point, _, least = at.partition(":")
    if point != name or (least and (count is None or count < int(least))):
        return
    _paused.add(name)
    marker = os.environ.get("HASCTL_PAUSE_FILE")
    if marker:
        tmp = Path(marker + ".tmp")
        tmp.write_text(f"{name} {count}\n")
        os.replace(tmp, marker)           # the test sees the whole line or nothing
    deadline = time.monotonic() + PAUSE_LIMIT_S
    while time.monotonic() < deadline:
        time.sleep(0.01)
