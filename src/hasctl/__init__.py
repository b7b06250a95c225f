"""hasctl - analysis and simulation of a hybrid aircraft actuation system (SHA + EMA).

Public API
----------
TABLE5, HASParameters, SHAParameters, EMAParameters, SurfaceParameters
    Validated parameter sets (SI units); ``TABLE5`` is the source paper's Table 5.
load_parameters
    Read a parameter set from TOML (partial files override Table 5).
Plant, PlantOptions
    The coupled plant as python-control linear and nonlinear systems.
simulate, simulate_many
    Sampled-data simulation of a scenario with a control strategy (and batches).
ParameterError, SimulationError, HasctlWarning
    Errors for bad input and failed runs; warnings that do not stop the work.
"""

from ._version import __version__
from .errors import HasctlWarning, ParameterError, SimulationError
from .parameters import (
    TABLE5,
    TABLE5_CITATION,
    EMAParameters,
    HASParameters,
    SHAParameters,
    SurfaceParameters,
    load_parameters,
)
from .plant.options import PlantOptions

_LAZY = {"Plant": "hasctl.plant.coupled", "ss_to_tf": "hasctl.plant.tf",
         "simulate": "hasctl.simulation.engine", "simulate_many": "hasctl.simulation.batch"}


def __getattr__(name):
    # python-control, numba and the compiled engine load when first used, so that
    # ``import hasctl`` and ``hasctl --help`` stay fast
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'hasctl' has no attribute {name!r}")

__all__ = [
    "TABLE5",
    "TABLE5_CITATION",
    "HASParameters",
    "SHAParameters",
    "EMAParameters",
    "SurfaceParameters",
    "load_parameters",
    "Plant",
    "PlantOptions",
    "ss_to_tf",
    "simulate",
    "simulate_many",
    "ParameterError",
    "SimulationError",
    "HasctlWarning",
    "__version__",
]
