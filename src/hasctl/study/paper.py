"""The source paper's published figures and claims (Section 5), and how we judge them.

One home for every number taken from the paper's results: :data:`CLAIMS` (each
states that the intelligent strategy is lower than the PID baseline in one
metric, with the paper's values where it prints them) and :data:`PAPER_METRICS`
derived from it.
"""

from __future__ import annotations

from ..metric_lists import SIX_METRICS

__all__ = ["SIX_METRICS", "CLAIMS", "INDUCED_CLAIMS", "RAW_LOAD_CLAIMS", "PAPER_METRICS",
           "evaluate_claims", "judge_claims"]


CLAIMS = (
    # (id, scenario, metric, paper PID, paper intelligent, statement)
    ("step_initial_ff", "step", "initial_force_fight_peak_kN", 16.3, 3.7,
     "initial force fight (region 1 of Fig. 8) lower with intelligent"),
    ("step_load_ff", "step", "load_force_fight_peak_kN", 9.7, 8.0,
     "force fight under the jerk load (region 2 of Fig. 8) lower with intelligent"),
    ("step_load_dev", "step", "load_max_deviation_mrad", 3.0, 1.0,
     "maximum deviation under the jerk load (Fig. 6) lower with intelligent"),
    ("step_err_before", "step", "tracking_error_rms_before_load_mrad", None, None,
     "step tracking error before the load (Fig. 7) lower with intelligent"),
    ("step_err_after", "step", "tracking_error_rms_after_load_mrad", None, None,
     "step tracking error after the load (Fig. 7) lower with intelligent"),
    ("dyn_err_before", "dynamic", "tracking_error_rms_before_load_mrad", None, None,
     "dynamic tracking error before the load (region 1 of Fig. 10) lower with intelligent"),
    ("dyn_err_after", "dynamic", "tracking_error_rms_after_load_mrad", None, None,
     "dynamic tracking error after the load (region 2 of Fig. 10) lower with intelligent"),
    ("dyn_ff", "dynamic", "force_fight_rms_kN", None, None,
     "dynamic-signal force fight (Fig. 11) lower with intelligent"),
)
"""The paper's claims: each says intelligent < PID for one metric (numbers where printed)."""

INDUCED_CLAIMS = (
    # (id, scenario, metric, statement): the paper's two load-rejection claims judged on
    # the paired loaded-minus-unloaded run (tracking lag removed,
    # hasctl.analysis.load_rejection); their raw versions in CLAIMS are shown, not counted
    ("step_load_ff_induced", "step", "load_induced_force_fight_peak_kN",
     "force fight induced by the jerk load (step) lower"),
    ("step_load_dev_induced", "step", "load_induced_deviation_mrad",
     "surface deviation induced by the jerk load (step) lower"),
)
"""Load rejection measured apart from tracking: each says strategy < baseline for one
induced metric and replaces the raw claim of :data:`RAW_LOAD_CLAIMS` in the tally."""

RAW_LOAD_CLAIMS = ("step_load_ff", "step_load_dev")
"""Ids of :data:`CLAIMS` judged on the induced metrics instead (shown, not counted)."""

PAPER_METRICS = {
    side: {key: (p_pid if side == "pid" else p_int)
           for _id, sc, key, p_pid, p_int, _t in CLAIMS if sc == "step" and p_pid is not None}
    for side in ("pid", "intelligent")}
"""The paper's step-command figures (Section 5.1): strategy -> metric -> value."""


def evaluate_claims(time_domain: dict) -> list[dict]:
    """Check each claim of :data:`CLAIMS` on our metrics.

    Parameters
    ----------
    time_domain : dict
        scenario -> ``{"pid", "intelligent"}`` -> metrics (units in the key names).

    Returns
    -------
    list of dict
        Per claim: ``id, statement, metric, scenario, paper_pid, paper_intelligent,
        paper_ratio`` (intelligent / PID [-] or None), ``ours_pid, ours_intelligent,
        ours_ratio`` [-], ``holds`` (intelligent strictly lower here).
    """
    out = []
    for cid, sc, key, p_pid, p_int, text in CLAIMS:
        a = time_domain[sc]["pid"][key]
        b = time_domain[sc]["intelligent"][key]
        out.append({"id": cid, "statement": text, "metric": key, "scenario": sc,
                    "paper_pid": p_pid, "paper_intelligent": p_int,
                    "paper_ratio": (p_int / p_pid) if p_pid and p_int is not None else None,
                    "ours_pid": a, "ours_intelligent": b,
                    "ours_ratio": (b / a) if a else None, "holds": bool(b < a)})
    return out


def judge_claims(time_domain: dict, strategy: str, baseline: str = "pid",
                 spread: dict | None = None, induced: bool = True) -> list[dict]:
    """Judge every claim for one strategy against a baseline, raw and induced.

    Parameters
    ----------
    time_domain : dict
        scenario -> strategy -> metrics (units in the key names, e.g. [kN], [mrad]).
    strategy, baseline : str
        Keys of ``time_domain[scenario]`` (e.g. ``"classical"`` against ``"pid"``).
    spread : dict, optional
        scenario -> metric -> the tuning spread [metric unit]: a difference counts as
        meaningful only when ``|strategy - baseline|`` is larger (docs/assumptions.md,
        "Fair comparison protocol"). None: no spread given, ``meaningful`` is None.
    induced : bool
        Also judge :data:`INDUCED_CLAIMS` (needs the induced metrics).

    Returns
    -------
    list of dict
        Per claim: ``id, statement, metric, scenario, kind`` (``"paper"`` or
        ``"induced"``), ``strategy, baseline, ours_baseline, ours_strategy`` [metric
        unit], ``ours_ratio`` [-] (None at a zero baseline), ``holds`` (strictly lower
        and, with a spread, meaningful), ``lower`` (strictly lower), ``spread``,
        ``meaningful`` and ``counted``: False for the raw load claims when the induced
        ones are judged (:data:`RAW_LOAD_CLAIMS`: their raw metric holds tracking lag).
    """
    rows = [(cid, sc, key, text.replace("with intelligent", f"with {strategy}"), "paper")
            for cid, sc, key, _a, _b, text in CLAIMS]
    if induced:
        rows += [(cid, sc, key, f"{text} with {strategy}", "induced")
                 for cid, sc, key, text in INDUCED_CLAIMS]
    out = []
    for cid, sc, key, text, kind in rows:
        a = time_domain[sc][baseline][key]
        b = time_domain[sc][strategy][key]
        lower = bool(b < a)
        width = None if spread is None else spread[sc][key]
        meaningful = None if width is None else bool(abs(b - a) > width)
        out.append({"id": cid, "statement": text, "metric": key, "scenario": sc,
                    "kind": kind, "strategy": strategy, "baseline": baseline,
                    "ours_baseline": a, "ours_strategy": b,
                    "ours_ratio": (b / a) if a else None, "lower": lower,
                    "spread": width, "meaningful": meaningful,
                    "holds": lower and meaningful is not False,
                    "counted": not (induced and cid in RAW_LOAD_CLAIMS)})
    return out
