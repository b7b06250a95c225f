"""The progress convention of long commands: a tqdm bar on a terminal, quiet otherwise.

One home for the rule the Monte Carlo study introduced (:func:`hasctl.montecarlo.monte_carlo`)
and every long-running analysis follows (``hasctl frequency``'s linear study, ``hasctl
sweep``'s sine streams): ``progress=None`` draws a tqdm bar on ``stderr`` when it is a
terminal and stays quiet otherwise (a log file, CI, the tests), ``progress=False`` is
always quiet, and a callable receives the count of finished steps instead.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

__all__ = ["progress_bar"]


def progress_bar(progress: Callable[..., Any] | bool | None, total: int, initial: int = 0,
                 desc: str = "", unit: str = "step"
                 ) -> tuple[Callable[[int], None], Callable[[], None]]:
    """A callable ``update(done)`` and its ``close``.

    Parameters
    ----------
    progress : callable, bool or None
        None: a tqdm bar on a terminal (``sys.stderr.isatty()``), else quiet; False: quiet;
        a callable: called as ``progress(done)`` with the steps finished so far.
    total : int
        Steps in all.
    initial : int
        Steps already finished (a resumed study).
    desc, unit : str
        The bar's label and the name of one step.

    Returns
    -------
    update : callable
        ``update(done)``: ``done`` steps are finished (absolute count, not an increment).
    close : callable
        Ends the bar (no-op when quiet).
    """
    if callable(progress):
        return progress, lambda: None
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return (lambda _d: None), (lambda: None)
    from tqdm import tqdm
    bar = tqdm(total=total, initial=initial, unit=unit, desc=desc, file=sys.stderr)
    state = {"n": initial}

    def update(done: int) -> None:
        bar.update(done - state["n"])
        state["n"] = done
    return update, bar.close
