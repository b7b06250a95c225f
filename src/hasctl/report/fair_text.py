"""Markdown of the fair comparison: protocol, three-strategy headline, claims re-judged,
component chain, imperfect models, noisy sensors, effort and worst-case margins.

Renders a computed :class:`~hasctl.study.comparison.ComparisonResult`; computes nothing
but ratios and counts of what it is given.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..controllers.tuned import DEFAULT_WEIGHT
from ..metric_lists import EFFORT_METRICS, HEADLINE_METRICS, LOAD_INDUCED_METRICS
from ..output import fmt
from ..requirement_limits import GAIN_MARGIN_DB, PHASE_MARGIN_DEG, limits_text
from ..simulation.scenarios import SCENARIOS
from ..study.comparison import NOISE_SEED, OUT_OF_SAMPLE
from ..study.fair import FAIR, STEP_ONLY
from ..tuning.settings import DEFAULT_SETTINGS, TUNE_SCENARIO

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from ..study.comparison import ComparisonResult

__all__ = ["HEADLINE_METRICS", "EFFORT_METRICS", "metric_label", "protocol_lines",
           "scenario_tables", "headline_lines", "verdict_lines", "contribution_lines",
           "robustness_lines",
           "mismatch_lines", "mismatch_verdict_lines", "noise_lines", "scheduler_noise_lines",
           "out_of_sample_lines",
           "step_only_lines"]

INDUCED = LOAD_INDUCED_METRICS

_LABELS = {
    "initial_force_fight_peak_kN": "initial force fight peak [kN]",
    "load_force_fight_peak_kN": "force fight peak under the load [kN]",
    "load_max_deviation_mrad": "max deviation under the load (raw) [mrad]",
    "tracking_error_rms_before_load_mrad": "tracking error RMS before the load [mrad]",
    "tracking_error_rms_after_load_mrad": "tracking error RMS after the load onset [mrad]",
    "force_fight_rms_kN": "force fight RMS [kN]",
    "load_induced_deviation_mrad": "load-induced deviation [mrad]",
    "load_induced_force_fight_peak_kN": "load-induced force fight peak [kN]",
}


def metric_label(metric: str, scenario: str) -> str:
    """Readable label of a metric in a scenario (a moving command's pre-load force-fight
    peak is its start at t = 0, not steady tracking).

    Parameters
    ----------
    metric : str
        Metric key (unit in the name, e.g. ``_kN``, ``_mrad``).
    scenario : str
        Scenario name.

    Returns
    -------
    str
    """
    if metric == "initial_force_fight_peak_kN" and scenario != "step":
        # a moving command starts at t = 0 with full velocity: the pre-load peak is that
        # start (t ~ 0.01 s), not steady tracking
        return "pre-load force fight peak (at the command's start, not steady tracking) [kN]"
    return _LABELS.get(metric, f"`{metric}`")


def _f(v, spec=".3g"):
    return fmt(v, spec)     # the one formatter (None, NaN: n/a; booleans: yes/no)


def protocol_lines() -> list[str]:
    """The protocol in brief (the full text: docs/assumptions.md of the package).

    Returns
    -------
    list of str
    """
    return [
        "## Protocol (fixed before the runs)", "",
        "- **Strategies**: `pid` (the paper's baseline, PID on the raw command), `classical` "
        "(the intelligent strategy's trajectory generator and feed-forward with fixed-gain "
        "PIDs, no fuzzy scheduling, no force loop), `intelligent` (all components).",
        "- **Each at its best, same budget**: the same seeded PSO "
        f"({DEFAULT_SETTINGS.n_particles} particles x {DEFAULT_SETTINGS.max_iter} "
        f"iterations, seed {DEFAULT_SETTINGS.seed}) on the same cost, sum over the step and "
        f"the dynamic scenario (each with the jerk load, cut at {TUNE_SCENARIO.duration:g} s) "
        f"of ITAE + {DEFAULT_WEIGHT:g} mrad s/kN x IAF. For "
        "the trajectory strategies omega_tr and zeta_tr are design variables, omega_tr "
        "bounded by what both actuators can follow (rate authority, the feed-forward's "
        "current and voltage demand on the step, the slower loop's bandwidth). Tuning "
        "order pid -> classical -> intelligent; the intelligent ranges are centred on the "
        "tuned classical gains (a head start the others do not have).",
        f"- **One robustness standard**: every candidate must keep GM >= {GAIN_MARGIN_DB:g} "
        f"dB and PM >= {PHASE_MARGIN_DEG:g} deg in both loops (broken at u_sv and at u_m) "
        "at every frozen gain set it can reach (for the scheduled strategy: the ranges "
        "through the scheduler's whole output universe, corners, centre and interior "
        "points, force loops included).",
        "- **Load rejection apart from tracking**: the load-induced metrics compare each "
        "run with a paired run without the load.",
        "- **Meaningful**: a difference between two strategies is called meaningful only "
        "when it exceeds the change of that metric between the fair and the step-only "
        "tuning of either strategy (how much the tuning protocol alone moves it).",
        f"- **Out of sample**: the {OUT_OF_SAMPLE} command ("
        f"{', '.join(f'{f:g}' for f in SCENARIOS[OUT_OF_SAMPLE].command.frequencies)} Hz); "
        "**imperfect models**: "
        "seven mismatch cases, controller on the nominal model; **sensors**: typical LVDT "
        f"and load-cell noise and 16-bit quantisation (seed {NOISE_SEED}).", ""]


def scenario_tables(comp: ComparisonResult, metrics: Iterable[str], heading: str = "###",
                    label: Callable[..., Any] | None = None) -> list[str]:
    """One table per scenario: the metrics down, the compared strategies across.

    Parameters
    ----------
    comp : ComparisonResult
        The comparison (``time_domain``: scenario -> strategy -> metrics).
    metrics : iterable of str
        Metric keys (units in the names).
    heading : str
        Markdown heading of each scenario.
    label : callable, optional
        ``label(metric, scenario)`` (default :func:`metric_label`).

    Returns
    -------
    list of str
    """
    label = metric_label if label is None else label
    keys = [k for k in FAIR if k in comp.strategies]
    lines = []
    for sc in comp.time_domain:
        lines += [f"{heading} {sc}", "", "| metric | " + " | ".join(keys) + " |",
                  "|---|" + "---|" * len(keys)]
        for m in metrics:
            lines.append(f"| {label(m, sc)} | " + " | ".join(
                _f(comp.time_domain[sc][k].get(m)) for k in keys) + " |")
        lines.append("")
    return lines


def headline_lines(comp: ComparisonResult) -> list[str]:
    """The three-strategy headline: metrics per scenario, effort, worst-case margins.

    Parameters
    ----------
    comp : ComparisonResult
        The comparison.

    Returns
    -------
    list of str
    """
    keys = [k for k in FAIR if k in comp.strategies]
    lines = scenario_tables(comp, HEADLINE_METRICS)
    lines += ["### Effort and limits", "",
              "Peak against the limit (`*_over_limit` = peak command / limit; above 1: the "
              "controller asks for more than the actuator has), RMS against heating, time "
              "at each limit [s].", ""]
    lines += scenario_tables(comp, EFFORT_METRICS, "####", lambda m, _sc: f"`{m}`")
    if comp.robustness:
        lines += robustness_lines(comp.robustness, keys)
    return lines


def robustness_lines(table: dict, keys: Iterable[str], title: str = "### Worst-case margins"
                    ) -> list[str]:
    """Worst-case margins over every frozen gain set each strategy can reach.

    Parameters
    ----------
    table : dict
        strategy -> ``{"sha": {...}, "ema": {...}, "n_gain_sets", "meets_requirement"}``
        (GM [dB], PM [deg], Ms [-]).
    keys : iterable of str
        Strategies, in order.
    title : str
        Heading.

    Returns
    -------
    list of str
    """
    lines = [title, "", "| strategy | gain sets | SHA GM [dB] | SHA PM [deg] | SHA Ms | "
             "EMA GM [dB] | EMA PM [deg] | EMA Ms | stable everywhere | "
             f"meets {limits_text()} everywhere |", "|---|" + "---|" * 9]
    for k in keys:
        r = table[k]
        lines.append(
            f"| {k} | {r['n_gain_sets']} | {_f(r['sha']['gain_margin_db'])} | "
            f"{_f(r['sha']['phase_margin_deg'])} | {_f(r['sha']['sensitivity_peak'])} | "
            f"{_f(r['ema']['gain_margin_db'])} | {_f(r['ema']['phase_margin_deg'])} | "
            f"{_f(r['ema']['sensitivity_peak'])} | {_f(r['all_stable'])} | "
            f"{_f(r['meets_requirement'])} |")
    return lines + ["", "An infinite gain margin is printed n/a (no phase crossover).", ""]


def verdict_lines(verdicts: dict) -> list[str]:
    """The paper's claims re-judged for classical and intelligent against pid, raw and
    induced, and intelligent against classical.

    Parameters
    ----------
    verdicts : dict
        name -> :func:`hasctl.study.paper.judge_claims` output.

    Returns
    -------
    list of str
    """
    lines = []
    titles = {"classical": "classical against pid", "intelligent": "intelligent against pid",
              "intelligent_vs_classical": "intelligent against classical (what fuzzy "
                                          "scheduling and the force loops add)"}
    for name, rows in verdicts.items():
        counted = [c for c in rows if c.get("counted", True)]
        n = sum(c["holds"] for c in counted)
        lines += [f"### {titles.get(name, name)}: {n} of {len(counted)} hold", "",
                  "| claim | kind | scenario | baseline | strategy | ratio | tuning spread "
                  "| lower | meaningful | holds |", "|---|" + "---|" * 9]
        for c in rows:
            verdict = f"**{'yes' if c['holds'] else 'no'}**"
            if not c.get("counted", True):
                verdict = f"({'yes' if c['holds'] else 'no'}: raw, not counted)"
            lines.append(
                f"| {c['statement']} | {c['kind']} | {c['scenario']} | "
                f"{_f(c['ours_baseline'])} | {_f(c['ours_strategy'])} | "
                f"{_f(c['ours_ratio'], '.2f')} | {_f(c['spread'])} | {_f(c['lower'])} | "
                f"{_f(c['meaningful'])} | {verdict} |")
        lines.append("")
    lines += ["A claim holds when the strategy's value is strictly lower than the "
              "baseline's **and** the difference exceeds the tuning spread (the larger change "
              "of that metric between the fair and the step-only tuning of the two "
              "strategies; it is often set by the PID's own change between the two "
              "protocols). The two load-rejection claims are judged on the induced metrics "
              "(kind `induced`); their raw versions, which contain tracking lag, are shown "
              "and not counted. A spread printed nan means a value was missing: no "
              "difference is then called meaningful.", ""]
    return lines


def contribution_lines(rows: list) -> list[str]:
    """The component chain pid -> classical -> intelligent.

    Parameters
    ----------
    rows : list of dict
        :func:`hasctl.study.fair.contributions`.

    Returns
    -------
    list of str
    """
    lines = ["| step | scenario | metric | before | after | change | tuning spread | "
             "meaningful |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['from']} -> {r['to']} (+ {r['adds']}) | {r['scenario']} | "
                     f"{metric_label(r['metric'], r['scenario'])} | {_f(r['before'])} | "
                     f"{_f(r['after'])} | {_f(r['change'], '+.3g')} | {_f(r['spread'])} | "
                     f"{_f(r['meaningful'])} |")
    n = sum(r["meaningful"] for r in rows)
    return lines + ["", f"{n} of {len(rows)} changes are larger than the tuning spread; "
                    "the others are within what the tuning protocol alone moves.", ""]


def _row(cells: Iterable[str]) -> str:
    """One markdown table row."""
    return "| " + " | ".join(cells) + " |"


def _header(lead: Iterable[str], metrics: Iterable[str], scenario: str,
            tail: Iterable[str] = ()) -> list[str]:
    """Header and rule of a table: the ``lead`` columns, one per metric (labelled for the
    scenario), the ``tail`` columns."""
    cols = [*lead, *(metric_label(m, scenario) for m in metrics), *tail]
    return [_row(cols), "|" + "---|" * len(cols)]


def _row_value(row, m):
    if row.get("status", "ok") != "ok":
        return row.get("status")
    return _f(row.get(m))


def mismatch_lines(mismatch: dict, nominal: dict, metrics: Iterable[str] = HEADLINE_METRICS
                  ) -> list[str]:
    """Imperfect models: each case x strategy x scenario, the headline metrics, and in how
    many of them each strategy is still lower than pid.

    Parameters
    ----------
    mismatch : dict
        case -> strategy -> scenario -> row (``status`` and metrics).
    nominal : dict
        scenario -> strategy -> metrics of the nominal plant (first rows).
    metrics : iterable of str
        Metrics shown.

    Returns
    -------
    list of str
    """
    metrics = tuple(metrics)
    lines = []

    def row(case, k, sc):
        return nominal[sc][k] if case == "nominal" else mismatch[case][k][sc]

    for sc in nominal:
        lines += [f"### {sc}", "", *_header(("case", "strategy"), metrics, sc,
                                            ("lower than pid",))]
        for case in ("nominal", *mismatch):
            for k in FAIR:
                r, base = row(case, k, sc), row(case, "pid", sc)
                ok = r.get("status", "ok") == "ok" and base.get("status", "ok") == "ok"
                held = ("-" if k == "pid" or not ok else
                        f"{sum(r[m] < base[m] for m in metrics)} of {len(metrics)}")
                lines.append(_row([case, k, *(_row_value(r, m) for m in metrics), held]))
        lines.append("")
    return lines


def mismatch_verdict_lines(verdicts: dict, nominal: dict) -> list[str]:
    """Which claims still hold on each mismatch case (against pid, beyond the nominal
    tuning spread).

    Parameters
    ----------
    verdicts : dict
        case -> strategy -> :func:`hasctl.study.paper.judge_claims` output (or None).
    nominal : dict
        strategy -> the nominal verdicts (first row).

    Returns
    -------
    list of str
    """
    def held(rows):
        counted = [c for c in rows if c.get("counted", True)]
        ids = [c["id"] for c in counted if c["holds"]]
        return f"{len(ids)} of {len(counted)}" + (f" ({', '.join(ids)})" if ids else "")
    keys = [k for k in ("classical", "intelligent") if k in nominal]
    lines = ["### Claims still holding on each case (against pid)", "",
             "| case | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys),
             "| nominal | " + " | ".join(held(nominal[k]) for k in keys) + " |"]
    for case, v in verdicts.items():
        lines.append(f"| {case} | " + (" | ".join(held(v[k]) for k in keys) if v else
                                        " | ".join("a run failed" for _k in keys)) + " |")
    return lines + [""]


def noise_lines(noise: dict, ideal: dict, metrics: Iterable[str] = HEADLINE_METRICS) -> list[str]:
    """Noisy sensors against ideal ones, each strategy and scenario.

    Parameters
    ----------
    noise : dict
        strategy -> scenario -> metrics (typical sensors).
    ideal : dict
        scenario -> strategy -> metrics (ideal sensors).
    metrics : iterable of str
        Metrics shown.

    Returns
    -------
    list of str
    """
    metrics = tuple(metrics)
    lines = []
    for sc in ideal:
        lines += [f"### {sc}", "", *_header(("strategy", "sensors"), metrics, sc)]
        for k in FAIR:
            if k not in noise:
                continue
            lines.append(_row([k, "ideal", *(_f(ideal[sc][k].get(m)) for m in metrics)]))
            lines.append(_row([k, "typical", *(_row_value(noise[k][sc], m) for m in metrics)]))
        lines.append("")
    return lines


def scheduler_noise_lines(table: dict) -> list[str]:
    """What the noise does to the fuzzy schedulers (intelligent strategy).

    Parameters
    ----------
    table : dict
        scenario -> :func:`hasctl.study.fair.scheduler_noise`.

    Returns
    -------
    list of str
    """
    if not table:
        return []
    lines = ["### The fuzzy schedulers under noise (intelligent)", "",
             "The position scheduler's derivative input is the filtered error rate (Tustin, "
             "omega_d = 1000 rad/s) times g_de: white position noise enters it amplified by "
             "the differentiator. Jitter = RMS of (noisy - ideal) scheduled gain over its "
             "mean.", "",
             "| scenario | g_de [s/m] | predicted de noise RMS [universe units of +-50] | "
             "Kp_sha jitter [%] | Kp_ema jitter [%] | Kp_fsha jitter [%] | Kp_fema jitter "
             "[%] | samples at an input limit (ideal -> noisy) |",
             "|---|---|---|---|---|---|---|---|"]
    for sc, r in table.items():
        lim = sum(v[0] for v in r["inputs_limited"].values()), \
            sum(v[1] for v in r["inputs_limited"].values())
        lines.append(f"| {sc} | {_f(r['g_de_s_per_m'])} | "
                     f"{_f(r['de_noise_rms_predicted'])} | " +
                     " | ".join(_f(r[g]["jitter_rms_percent"]) for g in
                                ("Kp_sha", "Kp_ema", "Kp_fsha", "Kp_fema")) +
                     f" | {lim[0]:g} -> {lim[1]:g} |")
    return lines + [""]


def out_of_sample_lines(oos: dict, metrics: Iterable[str] = HEADLINE_METRICS) -> list[str]:
    """The command never in a cost (multisine), each strategy.

    Parameters
    ----------
    oos : dict
        strategy -> scenario -> metrics.
    metrics : iterable of str
        Metrics shown.

    Returns
    -------
    list of str
    """
    metrics = tuple(metrics)
    scen = sorted({sc for v in oos.values() for sc in v})
    lines = []
    for sc in scen:
        lines += _header(("strategy",), metrics, sc)
        for k in FAIR:
            if k in oos:
                lines.append(_row([k, *(_row_value(oos[k][sc], m) for m in metrics)]))
        lines.append("")
    return lines


def step_only_lines(comp: ComparisonResult) -> list[str]:
    """The previous protocol's sets (step-only cost, stability-only constraint) as a
    sensitivity row, with their worst-case margins.

    Parameters
    ----------
    comp : ComparisonResult
        The comparison.

    Returns
    -------
    list of str
    """
    lines = []
    for sc, row in comp.step_only.items():
        lines += [f"#### {sc}", "", *_header(("strategy", "tuning"), HEADLINE_METRICS, sc)]
        for k in FAIR:
            lines.append(_row([k, "fair", *(_f(comp.time_domain[sc][k].get(m))
                                            for m in HEADLINE_METRICS)]))
            lines.append(_row([k, f"step-only (`{STEP_ONLY[k]}`)",
                               *(_row_value(row[k], m) for m in HEADLINE_METRICS)]))
        lines.append("")
    if comp.robustness_step_only:
        lines += robustness_lines(comp.robustness_step_only, FAIR,
                                  "#### Worst-case margins of the step-only sets")
    return lines
