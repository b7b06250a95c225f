"""What the monitors need from a design-model run: the lane positions it predicts.

The per-lane monitors (:mod:`hasctl.controllers.kernels.monitor`) compare each lane's
measured position with the position the controller's *design model* predicts for the
command: the same strategy and operation run on the design model (no load, ideal sensors,
no fault). It depends on the command, the strategy and the design model only, so a
flight-control computer could run it alongside; computing it before the run, where the
run is prepared (:func:`hasctl.simulation.job.prepare`), is the same thing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..plant.sensor_model import SensorModel
from .job import prepare
from .runner import run_job
from .scenarios import JerkLoad

if TYPE_CHECKING:
    from ..controllers.design import DesignModel
    from ..controllers.strategies import Strategy
    from .scenarios import Scenario

__all__ = ["reference_positions"]


def reference_positions(scenario: Scenario, strategy: Strategy, design: DesignModel) -> np.ndarray:
    """The lane positions the design model predicts for the scenario's command.

    Parameters
    ----------
    scenario : Scenario
        The run (its command, duration, rate and operation are used).
    strategy : Strategy
        The controller.
    design : DesignModel
        The controller's design model (parameters and options it believes in).

    Returns
    -------
    ndarray, shape (n_samples, 2)
        ``x_hat_s, x_hat_m`` [m] at every sample: the strategy on the design model with no
        load, ideal sensors and no fault, in the scenario's operation. Read-only.
    """
    ref_sc = scenario.replace(name=f"{scenario.name} (design reference)",
                              load=JerkLoad(enabled=False), sensors=SensorModel(), fault=None,
                              monitor=False)
    job = prepare(ref_sc, strategy, design.params, design.options, design)
    r = run_job(job, 1, 600.0, 100_000_000)     # simulate()'s defaults
    out = np.ascontiguousarray(np.column_stack([r.raw("x_s"), r.raw("x_m")]))
    out.setflags(write=False)
    return out
