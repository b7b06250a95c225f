"""The fault study of the report: every fault x every strategy, with and without monitors.

Protocol (fixed before the study was run; docs/model.md, section 'Monitoring and
reconfiguration', "The report's fault study"):

- scenario: ``"dynamic"`` (the 30 mrad, 1 Hz sine with the 3.5 kN jerk load at 2.5 s,
  5 s), the fault at :data:`ONSET_S` (1.0 s, the surface moving), the **orifice** valve
  law for the simulated plant and the design model alike (pressures bounded by the
  supply, as a jam or a runaway needs);
- sizes (:data:`SIZES`): a position offset of 0.5 mm (2 % of the +-25 mm sensor range), a
  drift of 2 mm/s, a valve null offset of 0.05 A (a quarter of the 0.2 A current limit);
- an added small-offset study (:data:`SMALL_OFFSET`, 0.1 mm, both sensor-bias kinds), run
  after the first study showed that a 0.5 mm offset drives every strategy's steady force
  fight to what the SHA can hold with its valve at the 0.2 A current limit against its
  leakage (about 5.5 kN a lane), where the force loop cannot show what it does;
- strategies ``pid``, ``classical``, ``intelligent`` (the fair-protocol sets), active/
  active operation, monitors with :data:`hasctl.controllers.monitoring.DEFAULT_MONITOR`
  (``monitored``) or off (``unmonitored``); each faulted run paired with its healthy twin
  (:func:`hasctl.analysis.fault_metrics.run_fault_pair`).

A run that leaves the divergence envelope is a row with ``status =
"simulation-error"`` and its message, not a crash.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SimulationError
from ..parameters import TABLE5

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from ..parameters import HASParameters
    from ..simulation.scenarios import Scenario

__all__ = ["ONSET_S", "SIZES", "STRATEGIES", "FaultStudy", "fault_scenario",
           "run_fault_study", "SERIES", "steady_fight_reduction", "REDUCTION_MARGIN",
           "SMALL_OFFSET", "SMALL_KINDS", "strategy_summary"]

ONSET_S = 1.0
"""Fault onset of the study [s]."""
SIZES = {"m": 0.5e-3, "m/s": 2.0e-3, "A": 0.05}
"""Fault size by unit: offset [m], drift [m/s], valve offset [A]."""
SMALL_OFFSET = {"m": 0.1e-3}
"""Sizes of the added small-offset study [m] (module docstring)."""
SMALL_KINDS = ("sha-sensor-bias", "ema-sensor-bias")
"""Kinds of the small-offset study."""
STRATEGIES = ("pid", "classical", "intelligent")
"""Strategies of the study."""
SERIES = ("theta_c", "F_fight", "F_s", "F_m")
"""Signals kept for the figures (display units: mrad, kN)."""
REDUCTION_MARGIN = 0.01
"""A steady fight counts as reduced when more than 1 % lower: below that the difference is
within what the last 0.5 s of a run still carries of its transients."""
_DECIMATE = 20
"""Every 20th sample (2 ms) of the series is kept for the figures."""


@dataclass
class FaultStudy:
    """Result of :func:`run_fault_study`.

    Attributes
    ----------
    table : dict
        ``{kind: {strategy: {"monitored" | "unmonitored": row}}}``; a row is ``{"status":
        "ok", **fault metrics, "events": {...}}`` or ``{"status": "simulation-error",
        "error": message}``.
    series : dict
        ``{kind: {strategy: {case: {"t": [s], signal: values}}}}`` (decimated), for the
        figures; ``{"healthy": ...}`` under each strategy holds the healthy twin.
    protocol : dict
        The protocol's numbers (onset [s], sizes, scenario, valve law, monitor settings).
    """

    table: dict
    series: dict
    protocol: dict


def fault_scenario(kind: str, monitor: bool, quick: bool = False, sizes: dict | None = None
                  ) -> Scenario:
    """The study's scenario for one fault (module docstring).

    Parameters
    ----------
    kind : str
        Fault kind (:data:`hasctl.simulation.fault_spec.FAULT_KINDS`).
    monitor : bool
        Monitors on or off.
    quick : bool
        Shorter run for tests: 2.0 s without the load (the fault still at 1.0 s).
    sizes : dict, optional
        Size by unit (default :data:`SIZES`: [m], [m/s], [A]).

    Returns
    -------
    Scenario
    """
    from ..simulation.fault_spec import FAULT_KINDS, Fault
    from ..simulation.scenarios import JerkLoad, get_scenario
    unit = FAULT_KINDS[kind][0]
    sc = get_scenario("dynamic")
    if quick:
        sc = sc.replace(duration=2.0, load=JerkLoad(enabled=False))
    sizes = SIZES if sizes is None else sizes
    size = None if unit is None else sizes.get(unit)
    return sc.replace(name=f"dynamic, {kind}", fault=Fault(kind, ONSET_S, size, monitor=monitor))


def _series(r):
    out = {"t": r.t[::_DECIMATE].tolist()}
    for name in SERIES:
        out[name] = r.signal(name)[::_DECIMATE].tolist()
    return out


def run_fault_study(strategies: dict, params: HASParameters = TABLE5, quick: bool = False,
                    kinds: Sequence[str] | None = None, progress: Callable[..., Any] | None = None,
                    sizes: dict | None = None) -> FaultStudy:
    """Run the fault study (module docstring).

    Parameters
    ----------
    strategies : dict
        Name -> Strategy; :data:`STRATEGIES` are taken from it.
    params : HASParameters
        Simulated plant (SI; default Table 5).
    quick : bool
        Short runs (:func:`fault_scenario`).
    kinds : sequence of str, optional
        Fault kinds (default all of :data:`hasctl.simulation.fault_spec.FAULT_KINDS`).
    progress : callable, optional
        ``progress(message)`` once per fault kind.
    sizes : dict, optional
        Size by unit (default :data:`SIZES`: offset [m], drift [m/s], valve offset [A]).

    Returns
    -------
    FaultStudy
    """
    from ..analysis.fault_metrics import fault_metrics, run_fault_pair
    from ..controllers.monitoring import DEFAULT_MONITOR
    from ..plant.options import PlantOptions
    from ..simulation.fault_spec import FAULT_KINDS
    options = PlantOptions(valve_law="orifice")
    kinds = tuple(FAULT_KINDS) if kinds is None else tuple(kinds)
    sizes = dict(SIZES) if sizes is None else {**SIZES, **sizes}
    table: dict[str, dict] = {}
    series: dict[str, dict] = {}
    for kind in kinds:
        if progress is not None:
            progress(f"fault study: {kind}")
        table[kind], series[kind] = {}, {}
        for name in STRATEGIES:
            st = strategies[name]
            rows: dict[str, dict] = {}
            ser: dict[str, dict] = {}
            for case, monitored in (("monitored", True), ("unmonitored", False)):
                sc = fault_scenario(kind, monitored, quick, sizes)
                try:
                    faulted, healthy = run_fault_pair(sc, st, params, options)
                except SimulationError as exc:
                    rows[case] = {"status": "simulation-error", "error": str(exc)}
                    continue
                rows[case] = {"status": "ok", **fault_metrics(faulted, healthy),
                              "events": faulted.events}
                ser[case] = _series(faulted)
                ser.setdefault("healthy", _series(healthy))
            table[kind][name] = rows
            series[kind][name] = ser
    mon = DEFAULT_MONITOR
    protocol = {"scenario": "dynamic", "onset_s": ONSET_S, "valve_law": "orifice",
                "sizes": {"offset_m": sizes["m"], "drift_m_per_s": sizes["m/s"],
                          "valve_offset_A": sizes["A"]},
                "operation": "active-active", "quick": bool(quick),
                "monitor": {"force_fight_N": mon.force_fight,
                            "force_fight_time_s": mon.force_fight_time,
                            "discrepancy_m": mon.discrepancy,
                            "discrepancy_time_s": mon.discrepancy_time,
                            "lane_m": mon.lane, "lane_time_s": mon.lane_time,
                            "confirm_time_s": mon.confirm_time, "primary": mon.primary}}
    return FaultStudy(table=table, series=series, protocol=protocol)


def steady_fight_reduction(study: FaultStudy) -> dict:
    """Whether the force loop reduces the steady sensor-offset force fight (unmonitored).

    Parameters
    ----------
    study : FaultStudy
        With the ``*-sensor-bias`` kinds.

    Returns
    -------
    dict
        ``{kind: {"pid", "classical", "intelligent": steady fight [kN], "reduced": bool}}``
        for the sensor-bias kinds in the study (``reduced``: the intelligent strategy's
        ``|steady fight|`` more than :data:`REDUCTION_MARGIN` below the classical one's,
        the same feed-forward and trajectory without the force loop; ``change_percent``:
        ``100 (|i| - |c|) / |c|``).
    """
    out: dict[str, dict] = {}
    for kind in ("sha-sensor-bias", "ema-sensor-bias"):
        if kind not in study.table:
            continue
        row = {}
        for s in STRATEGIES:
            r = study.table[kind][s]["unmonitored"]
            row[s] = r.get("steady_force_fight_kN") if r["status"] == "ok" else None
        c, i = row["classical"], row["intelligent"]
        if c is not None and i is not None and c != 0.0:
            row["change_percent"] = 100.0 * (abs(i) - abs(c)) / abs(c)
            row["reduced"] = bool(abs(i) < (1.0 - REDUCTION_MARGIN) * abs(c))
        else:
            row["change_percent"] = None
            row["reduced"] = None
        out[kind] = row
    return out


def strategy_summary(study: FaultStudy) -> dict:
    """Per strategy and monitor case, over the fault kinds whose run completed: the median
    and the largest surface deviation [mrad] and force-fight peak [kN].

    Parameters
    ----------
    study : FaultStudy
        The computed study.

    Returns
    -------
    dict
        ``{strategy: {case: {"n", "deviation_median_mrad", "deviation_max_mrad",
        "fight_peak_median_kN", "fight_peak_max_kN"}}}``.
    """
    out: dict[str, dict] = {}
    for s in STRATEGIES:
        out[s] = {}
        for case in ("monitored", "unmonitored"):
            rows = [r[s][case] for r in study.table.values() if r[s][case]["status"] == "ok"]
            dev = np.array([r["fault_transient_deviation_mrad"] for r in rows])
            ff = np.array([r["fault_force_fight_peak_kN"] for r in rows])
            out[s][case] = {"n": len(rows),
                            "deviation_median_mrad": float(np.median(dev)) if rows else None,
                            "deviation_max_mrad": float(np.max(dev)) if rows else None,
                            "fight_peak_median_kN": float(np.median(ff)) if rows else None,
                            "fight_peak_max_kN": float(np.max(ff)) if rows else None}
    return out
