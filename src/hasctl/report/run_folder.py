"""One simulation run and its folder: what ``hasctl simulate`` computes and ``--out`` writes.

:func:`simulate_run` runs one scenario with one strategy (and, with a fault, its healthy
twin for the fault metrics, :mod:`hasctl.analysis.fault_metrics`); given a folder it
publishes ``metrics.json``, ``timeseries.<format>``, ``figure.png``, ``scenario.toml`` and
``strategy.toml`` through the one output layer (:mod:`hasctl.output`: all or nothing, the
folder locked before the run starts). The command only parses, calls and prints.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..controllers.design import DesignModel
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from ..simulation.results import SimulationResult
    from ..simulation.scenarios import Scenario

__all__ = ["SingleRun", "simulate_run", "RUN_FILES"]

RUN_FILES = ("metrics.json", "timeseries.{format}", "figure.png", "scenario.toml",
             "strategy.toml")
"""The files of a run folder (``{format}``: csv, npz or mat)."""


@dataclass
class SingleRun:
    """One run, its metrics document and (with a fault) its fault metrics.

    Attributes
    ----------
    result : SimulationResult
        The run (signals in their units, e.g. ``theta_c`` [mrad]).
    document : dict
        :meth:`SimulationResult.to_dict` without the series (``metrics.json``).
    fault_metrics : dict or None
        Against the healthy twin (delays [s] from the onset; units in the names), or
        None without a fault.
    fault : dict or None
        The scenario's fault (:meth:`Fault.to_dict`), or None.
    """

    result: SimulationResult
    document: dict
    fault_metrics: dict | None
    fault: dict | None = None

    def to_json(self) -> dict:
        """What ``hasctl simulate --json`` prints: the provenance, the metrics (the fault
        metrics joined to the run's own and listed apart under ``fault_metrics``), the
        fault and the monitors' ``events``."""
        met = self.document
        doc = {**met["provenance"], "metrics": met["metrics"]}
        if self.fault_metrics is not None:
            # the fault metrics join the run's metrics (and stay listed apart, so a reader
            # sees which ones come from the paired healthy run)
            doc["metrics"] = {**met["metrics"], **self.fault_metrics}
            doc["fault"] = self.fault
            doc["fault_metrics"] = self.fault_metrics
        if "events" in met:
            doc["events"] = met["events"]
        return doc


def simulate_run(scenario: Scenario, strategy: Strategy, params: HASParameters,
                 options: PlantOptions, log_every: int = 1, design: DesignModel | None = None,
                 out: str | Path | None = None, fmt: str = "csv") -> SingleRun:
    """Run one scenario with one strategy; publish its folder when ``out`` is given.

    Parameters
    ----------
    scenario : Scenario
        The case (times [s]; with a ``fault``, the fault metrics are computed too).
    strategy : Strategy
        The controller (gains [A/m, V/m, ...]).
    params : HASParameters
        The simulated plant (SI units).
    options : PlantOptions
        Its options.
    log_every : int
        Keep every N-th sample [-].
    design : DesignModel, optional
        The controller's design model (default: the plant itself).
    out : str or pathlib.Path, optional
        Output folder (locked before the run; its files published when all are written).
    fmt : {"csv", "npz", "mat"}
        File format of the time series.

    Returns
    -------
    SingleRun
    """
    from ..output import publish
    folder: contextlib.AbstractContextManager[Any] = (
        publish(out, "simulate") if out is not None else contextlib.nullcontext())
    with folder as stage:
        run = _simulate(scenario, strategy, params, options, log_every, design)
        if stage is not None:
            _write(stage, run, scenario, strategy, fmt)
    return run


def _simulate(sc, st, params, opts, log_every, design) -> SingleRun:
    from ..simulation.engine import simulate
    res = simulate(sc, st, params, opts, log_every=log_every, design=design)
    fmet = _fault_metrics(res, sc, st, params, opts) if sc.fault is not None else None
    return SingleRun(res, res.to_dict(series=False), fmet,
                     None if sc.fault is None else sc.fault.to_dict())


def _fault_metrics(res, sc, st, params, opts) -> dict:
    """The fault metrics of a faulted run against its healthy twin (both at every sample)."""
    from ..analysis.fault_metrics import fault_metrics, healthy_scenario
    from ..simulation.engine import simulate
    faulted = res if res.log_every == 1 else simulate(sc, st, params, opts, log_every=1,
                                                      design=res.design)
    healthy = simulate(healthy_scenario(sc), st, params, opts, log_every=1, design=res.design)
    return fault_metrics(faulted, healthy)


def _write(stage: Path, run: SingleRun, sc, st, fmt: str) -> None:
    import matplotlib
    matplotlib.use("Agg")

    from ..output import save_figure, write_json
    from ..simulation.export import write as write_series
    res = run.result
    write_json(stage / "metrics.json", run.document, indent=2)
    write_series(res.series(), stage / f"timeseries.{fmt}", fmt)
    (stage / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
    (stage / "strategy.toml").write_text(st.to_toml(), encoding="utf-8")
    save_figure(res.plot().figure, stage / "figure.png")
