"""A dependency-free progress display for long optimisation runs."""

from __future__ import annotations

import math
import sys
from typing import Any

__all__ = ["TerminalProgress"]


class TerminalProgress:
    """Progress callback ``progress(iteration, max_iter, best_cost)`` writing to stderr.

    On a terminal it redraws one line ``[#####.....]  12/60  best 1.234e-02``; when
    the stream is not a TTY (a log file, CI) it prints one plain line every
    ``every`` iterations and on the last one, so logs stay short.

    Parameters
    ----------
    label : str
        Text in front of the bar.
    stream : file-like, optional
        Defaults to ``sys.stderr`` (looked up when the object is created).
    every : int
        Line interval when not on a TTY, >= 1.
    width : int
        Bar width in characters.

    Use as a context manager (or call :meth:`close`) so that the bar ends with
    a newline also when the optimiser stops early.
    """

    def __init__(self, label: str = "PSO", stream: Any = None, every: int = 10, width: int = 30
                ) -> None:
        from ..errors import ParameterError, shorten
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ParameterError(f"TerminalProgress.every = {shorten(every)}; allowed an "
                                 "integer >= 1")
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.every = every
        self.width = width
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty()) if callable(isatty) else False
        self._open = False
        self.calls = 0

    def __call__(self, iteration: int, max_iter: int, best_cost: float) -> None:
        self.calls += 1
        best = f"{best_cost:.4e}" if math.isfinite(best_cost) else "inf (none feasible yet)"
        if self.tty:
            filled = int(round(self.width * iteration / max(max_iter, 1)))
            bar = "#" * filled + "." * (self.width - filled)
            self.stream.write(f"\r{self.label} [{bar}] {iteration:>4d}/{max_iter}  best {best}")
            self._open = True
            if iteration >= max_iter:
                self.close()
        elif iteration % self.every == 0 or iteration >= max_iter:
            self.stream.write(f"{self.label}: iteration {iteration}/{max_iter}, best {best}\n")
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line (no-op if nothing is drawn)."""
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
