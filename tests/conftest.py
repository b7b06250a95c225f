"""Shared fixtures: the slycot switch and the Table 5 plant."""

from __future__ import annotations

import os
import sys

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_configure(config):
    # matplotlib < 3.9 (the supported minimum is 3.8) calls pyparsing's camelCase API,
    # which pyparsing >= 3.3 deprecates with a warning on every font or mathtext lookup
    # ("'parseString' deprecated", "'endQuoteChar' argument is deprecated"); under the
    # suite's filterwarnings = error that failed 38 test modules at collection in the
    # oldest environment (matplotlib 3.8.4 + pyparsing 3.3.4, 2026-12-24). The warning is
    # about matplotlib's calls, not ours: that category is ignored where it exists.
    try:
        from pyparsing.warnings import PyparsingDeprecationWarning  # noqa: F401
    except ImportError:  # pyparsing < 3.3: no such warning
        return
    config.addinivalue_line(
        "filterwarnings", "ignore::pyparsing.warnings.PyparsingDeprecationWarning")


@pytest.fixture(params=["with_slycot", "without_slycot"])
def slycot_mode(request, monkeypatch):
    """Run a test twice: with slycot importable (if installed) and with it hidden.

    Hiding works by making ``import slycot`` fail and resetting python-control's
    cached ``slycot_check()`` flag, which forces its scipy code paths.
    """
    import control.exception

    if request.param == "without_slycot":
        monkeypatch.setitem(sys.modules, "slycot", None)
        monkeypatch.setattr(control.exception, "slycot_installed", False)
    else:
        try:
            import slycot  # noqa: F401
        except ImportError:
            pytest.skip("slycot not installed")
        monkeypatch.setattr(control.exception, "slycot_installed", True)
    return request.param


@pytest.fixture(scope="session")
def plant():
    """The Table 5 plant with default options."""
    import hasctl

    return hasctl.Plant()
@pytest.fixture
def no_slycot(monkeypatch):
    """Make python-control behave as if slycot were not installed."""
    import control
    monkeypatch.setattr(control.exception, "slycot_installed", False, raising=False)
    monkeypatch.setitem(sys.modules, "slycot", None)
    yield
