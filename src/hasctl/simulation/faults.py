"""Old path of :mod:`hasctl.simulation.fault_spec` (faults as scenario data).

"faults" named four modules meaning different things (the plant's compiled fault effects,
the fault study, its report, and this one); the scenario-data module is now
:mod:`hasctl.simulation.fault_spec`. Its names are importable from here until the next
release.
"""

from .fault_spec import (  # noqa: F401
    FAULT_KINDS,
    NO_FAULT,
    PRESSURE_FAULTS,
    Fault,
    fault_from_table,
    onset_sample,
    pack_fault,
)

__all__ = ["Fault", "FAULT_KINDS", "PRESSURE_FAULTS", "onset_sample", "pack_fault",
           "fault_from_table", "NO_FAULT"]
