"""Notebook displays: the compact HTML tables behind the ``_repr_html_`` methods.

One renderer per object (parameter sets, plants, strategies, simulation results, loaded
time series, loop margins, the comparison), all built from :func:`table`; every text is
escaped (:func:`html.escape`). The objects' ``_repr_html_`` methods only call these
(computation apart from rendering). It imports neither numba nor matplotlib; the plant's
table computes its modes with python-control.
"""

from __future__ import annotations

import html
import math
from typing import TYPE_CHECKING

from .output import fmt

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence

    from .analysis.margins import LoopMargins
    from .controllers.strategies import Strategy
    from .parameters import HASParameters
    from .plant.coupled import Plant
    from .simulation.results import SimulationResult
    from .simulation.timeseries import TimeSeries
    from .study.comparison import ComparisonResult

__all__ = ["table", "parameters_html", "plant_html", "strategy_html", "result_html",
           "series_html", "margins_html", "comparison_html", "signals_markdown"]


def _text(v) -> str:
    """A value as escaped text (numbers through the one formatter :func:`hasctl.output.fmt`:
    floats with 6 significant digits, None and NaN as n/a, booleans yes/no)."""
    if v is None or isinstance(v, (bool, float)):
        return fmt(v, ".6g")
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_text(x) for x in v) + "]"
    return html.escape(str(v))


def table(rows: Iterable[Sequence[object]], header: Sequence[str],
          caption: str | None = None) -> str:
    """An HTML table.

    Parameters
    ----------
    rows : iterable of sequence
        Cells (any values; floats shown with 6 significant digits).
    header : sequence of str
        Column titles.
    caption : str, optional
        Table caption.

    Returns
    -------
    str
        ``<table>...</table>`` with every text escaped.
    """
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_text(c)}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _details(summary: str, inner: str) -> str:
    return f"<details><summary>{html.escape(summary)}</summary>{inner}</details>"


def parameters_html(params: HASParameters) -> str:
    """Parameter set: every field (section.name, symbol, value, unit) and the derived
    quantities (:func:`hasctl.parameters.derived_quantities`).

    Parameters
    ----------
    params : HASParameters
        The parameter set (SI units).

    Returns
    -------
    str
        HTML (escaped text).
    """
    from .parameters import derived_quantities
    rows = []
    for key in ("sha", "ema", "surface"):
        section = getattr(params, key)
        for name, symbol, unit, _doc in section.describe():
            rows.append((f"{key}.{name}", symbol, getattr(section, name), unit))
    derived = [(name, v, unit) for name, unit, v, _f in derived_quantities(params)]
    return (table(rows, ("parameter", "symbol", "value", "unit"),
                  f"HASParameters: {params.name} (SI units)")
            + _details("derived quantities", table(derived, ("quantity", "value", "unit"))))


def plant_html(plant: Plant) -> str:
    """Plant: its parameter set and options, and the linear plant's eigen-modes.

    Parameters
    ----------
    plant : Plant
        The plant.

    Returns
    -------
    str
        HTML (escaped text).
    """
    opts = plant.options.to_dict()
    facts = [("parameters", plant.params.name, "")] + [(k, v, "") for k, v in opts.items()]
    modes = [(m.natural_frequency, m.natural_frequency / (2 * math.pi), m.damping)
             for m in plant.modes()]
    return (table(facts, ("", "value", "unit"), "Plant")
            + table(modes, ("natural frequency [rad/s]", "[Hz]", "damping [-]"),
                    "modes of the linear plant (zero load pressure)"))


def strategy_html(strategy: Strategy) -> str:
    """Strategy: components, rates, the position PIDs (units from
    :func:`hasctl.controllers.gains.gain_unit`) and, when scheduled, the gain ranges.

    Parameters
    ----------
    strategy : Strategy
        The strategy.

    Returns
    -------
    str
        HTML (escaped text).
    """
    from .controllers.gains import gain_unit
    g = strategy.gains
    facts = [("components", ", ".join(strategy.components) or "none (PID only)", ""),
             ("gain set", f"{g.name} ({g.source})" if g.source else g.name, ""),
             ("feed-forward load", strategy.ff_load, ""),
             ("schedule rate", strategy.schedule_rate, "Hz")]
    terms = ("kp", "ki", "kd", "omega_d")
    pid = [(a, *[f"{_text(getattr(getattr(g, a), t))} {html.escape(gain_unit(a, t))}"
                 for t in terms]) for a in ("sha", "ema")]
    out = (table(facts, ("", "value", "unit"), f"Strategy: {strategy.name}")
           + _table_raw(pid, ("loop", *terms), "position PID gains"))
    if strategy.fuzzy:
        rows = []
        for name, (lo, hi) in strategy.ranges.to_dict().items():
            a, _sep, t = name.partition("_")
            unit = gain_unit(a, t) if a in ("sha", "ema") and t in terms else ""
            rows.append((name, lo, hi, unit))
        out += _details("scheduled gain ranges (Eq. 21)",
                        table(rows, ("gain", "min", "max", "unit")))
    return out


def _table_raw(rows, header, caption) -> str:
    """A table whose cells are already escaped HTML text."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c if isinstance(c, str) else _text(c)}</td>"
                                    for c in row) + "</tr>" for row in rows)
    return (f"<table><caption>{html.escape(caption)}</caption><thead><tr>{head}</tr>"
            f"</thead><tbody>{body}</tbody></table>")


def _signal_rows(names, units, values):
    return [(n, units[n], float(v[-1]) if len(v) else None) for n, v in zip(names, values,
                                                                              strict=True)]


def result_html(res: SimulationResult) -> str:
    """Simulation result: what was run, the metrics (units in their names) and, folded,
    every signal with its unit and final value.

    Parameters
    ----------
    res : SimulationResult
        The run.

    Returns
    -------
    str
        HTML (escaped text).
    """
    sc = res.scenario
    fs = float(sc.sample_rate)
    facts = [("scenario", sc.name, ""), ("strategy", res.strategy.name, ""),
             ("duration", float(sc.duration), "s"), ("loop rate", fs, "Hz"),
             ("log rate", fs / res.log_every if res.log_every else None, "Hz"),
             ("loop wall time", float(res.wall_time), "s")]
    met = res.metrics()
    out = (table(facts, ("", "value", "unit"), "SimulationResult")
           + table(met.items(), ("metric (unit in the name)", "value")))
    if res.log is not None:
        names = tuple(res.units)
        rows = _signal_rows(names, res.units, [res.signal(n) for n in names])
        out += _details(f"{len(names)} signals (res['name'], to_mat, to_npz)",
                        table(rows, ("signal", "unit", "final value")))
    return out


def series_html(ts: TimeSeries) -> str:
    """Loaded time series: its facts and every signal with its unit and final value.

    Parameters
    ----------
    ts : TimeSeries
        A loaded time series.

    Returns
    -------
    str
        HTML (escaped text).
    """
    facts = [(k, v) for k, v in ts.meta.items()] + [("samples", len(ts))]
    rows = _signal_rows(ts.names, ts.units, list(ts.data))
    return (table(facts, ("", "value"), "TimeSeries")
            + table(rows, ("signal", "unit", "final value")))


def margins_html(m: LoopMargins) -> str:
    """Loop margins: classical, delay, sensitivity-peak and disk margins with units.

    Parameters
    ----------
    m : LoopMargins
        Margins of one loop.

    Returns
    -------
    str
        HTML (escaped text).
    """
    rows = [("gain margin", m.gain_margin_db, "dB"),
            ("phase margin", m.phase_margin_deg, "deg"),
            ("gain crossover", m.gain_crossover_rad_s, "rad/s"),
            ("phase crossover", m.phase_crossover_rad_s, "rad/s"),
            ("delay margin", m.delay_margin_s, "s"),
            ("sensitivity peak Ms", m.sensitivity_peak, "-"),
            ("at", m.sensitivity_peak_rad_s, "rad/s"),
            ("disk margin alpha", m.disk_margin, "-"),
            ("disk gain margin", tuple(m.disk_gain_margin_db), "dB"),
            ("disk phase margin", m.disk_phase_margin_deg, "deg"),
            ("closed loop stable", m.stable, "")]
    caption = f"LoopMargins: {m.name}"
    if m.stable is False:
        caption += " (closed loop UNSTABLE: margins meaningless)"
    return table(rows, ("", "value", "unit"), caption)


def comparison_html(c: ComparisonResult) -> str:
    """The comparison: the six headline metrics per scenario and strategy, and the paper's
    claims (paper and our intelligent/PID ratios, whether each holds here).

    Parameters
    ----------
    c : ComparisonResult
        The comparison.

    Returns
    -------
    str
        HTML (escaped text).
    """
    from .study.paper import SIX_METRICS
    cols = [(sc, st) for sc in c.time_domain for st in c.time_domain[sc]]
    rows = [(k, *[c.time_domain[sc][st].get(k) for sc, st in cols]) for k in SIX_METRICS]
    out = table(rows, ("metric (unit in the name)", *[f"{sc} / {st}" for sc, st in cols]),
                "ComparisonResult: time-domain metrics")
    if c.claims:
        claims = [(x["id"], x["statement"], x["paper_ratio"], x["ours_ratio"], x["holds"])
                  for x in c.claims]
        out += table(claims, ("claim", "statement", "paper int/PID [-]", "ours int/PID [-]",
                              "holds"), "the paper's claims")
    return out


def signals_markdown() -> str:
    """The Markdown table of every exported signal (docs/results.md): name, unit and the
    result attribute holding it, from :data:`hasctl.simulation.results.SIGNALS`."""
    from .simulation.results import INPUT_LABELS, SIGNALS, STATE_LABELS
    lines = ["| signal | unit | in |", "|---|---|---|"]
    for name, unit, _src, _scale in SIGNALS:
        where = ("`time`" if name == "t" else "`states`" if name in STATE_LABELS
                 else "`inputs`" if name in INPUT_LABELS else "`outputs`")
        lines.append(f"| `{name}` | {unit} | {where} |")
    return "\n".join(lines)
