"""Deprecated path of :mod:`hasctl.analysis.margin_sensitivity` (renamed: "sensitivity" also
names the Sobol' study, ``hasctl sensitivity``, and the sensitivity function S of the gang
of four). Each name read from here warns (DeprecationWarning); the path will be removed in
the next release."""

from __future__ import annotations

from .._deprecation import moved_module_getattr

__getattr__ = moved_module_getattr(__name__, "hasctl.analysis.margin_sensitivity")
