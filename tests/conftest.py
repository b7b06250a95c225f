"""Shared fixtures."""

import os
import sys

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def no_slycot(monkeypatch):
    """Make python-control behave as if slycot were not installed."""
    import control
    monkeypatch.setattr(control.exception, "slycot_installed", False, raising=False)
    monkeypatch.setitem(sys.modules, "slycot", None)
    yield
