"""Counting what the reliability campaign tried; printed at the end of the session."""

from __future__ import annotations

import collections

TRIED: collections.Counter = collections.Counter()


def pytest_terminal_summary(terminalreporter):
    if TRIED:
        terminalreporter.section("reliability campaign: cases tried")
        for k, v in sorted(TRIED.items()):
            terminalreporter.write_line(f"{k}: {v}")
