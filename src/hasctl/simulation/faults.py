"""Deprecated path of :mod:`hasctl.simulation.fault_spec` (faults as scenario data).

"faults" named four modules meaning different things (the plant's compiled fault effects,
the fault study, its report, and this one); the scenario-data module is now
:mod:`hasctl.simulation.fault_spec`. Each name read from here warns (DeprecationWarning);
the path will be removed in the next release.
"""

from __future__ import annotations

from .._deprecation import moved_module_getattr

__getattr__ = moved_module_getattr(__name__, "hasctl.simulation.fault_spec")
