"""Markdown of the report: ``time_domain.md`` and the index ``README.md``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..controllers.gains import gain_unit
from ..controllers.tuned import WEIGHTS
from ..output import fmt
from ..simulation.scenarios import SCENARIOS
from ..study.comparison import ABLATION, LOAD_FACTORS
from ..study.paper import SIX_METRICS, evaluate_claims
from ..tuning.problems import INTELLIGENT_SPACE, PID_FACTOR
from ..tuning.settings import TUNE_SCENARIO
from . import fair_text

if TYPE_CHECKING:
    from ..study.comparison import ComparisonResult

__all__ = ["claims_table", "time_domain_lines", "readme_lines", "EXPLANATIONS"]

_STEP = SCENARIOS["step"]
_DYNAMIC = SCENARIOS["dynamic"]


def _mrad(angle_rad: float) -> str:
    return f"{angle_rad * 1e3:g} mrad"


def _unit(actuator: str, term: str) -> str:
    """A position-loop gain unit as the text writes it (``A/(m s)``)."""
    return gain_unit(actuator, term).replace("*", " ")


EXPLANATIONS = {
    "step_initial_ff": (
        f"The PID loops see the raw {_mrad(_STEP.command.amplitude)} step, so both actuators "
        "are driven hard at once "
        "and their different dynamics (SHA ~ first order in current, EMA through the motor "
        "inertia and inductance) open a position gap; the trajectory generator and the "
        "model-inversion feed-forward make both follow the same smooth reference."),
    "step_load_ff": (
        "Under the load both actuators stiffen against the same surface; the fight is set by "
        "how the two loops share the disturbance. The force loop shares it, so intelligent is "
        "expected lower; if not, the force loop's ranges are too weak against the tuned PID "
        "gains (both tuned on the same cost)."),
    "step_load_dev": (
        "The deviation under the load is a disturbance-rejection property of the position "
        "loops. Both strategies use PID position loops of similar strength (the intelligent "
        "ranges are centred on the tuned PID gains); the fuzzy scheduling raises the gains "
        "only while the error is large, the trajectory and feed-forward do not act on the "
        f"load at all. The load size is ours ({_STEP.load.amplitude / 1e3:g} kN, sized for "
        "~3 mrad with the hand-tuned "
        "PID), so the absolute numbers are not the paper's."),
    "step_err_before": (
        "Measured against the raw command (as the paper's Fig. 7): the intelligent strategy "
        "follows the trajectory generator, which deliberately rounds the step (omega_tr, "
        "zeta_tr are ours); that lag counts as tracking error before the load. The PID on "
        f"the raw step reaches {_mrad(_STEP.command.amplitude)} faster. The paper's figure "
        "shows the opposite; with "
        "the trajectory as reference the intelligent error would be smaller."),
    "step_err_after": (
        "After the load onset the error is the load deviation and its recovery, "
        "a position-loop property as for the maximum deviation."),
    "dyn_err_before": (
        f"For the {_DYNAMIC.command.frequency:g} Hz sine (our choice of the paper's unnamed "
        "dynamic signal) the trajectory "
        "generator's second-order filter (omega_tr, zeta_tr: documented choices, not tuned - "
        "the PSO cost is on the step only) lags the raw command; the feed-forward makes the "
        "surface follow the *trajectory*, not the command, so the generator's own lag stays in "
        "the error. The paper's figure shows the intelligent error lower, which implies a "
        "much faster generator than ours, or an error measured against the trajectory."),
    "dyn_err_after": ("As before the load: the trajectory generator's lag dominates."),
    "dyn_ff": (
        "On a smooth command the feed-forward moves both actuators in step and the force loop "
        "equalises the remaining force difference."),
}
"""Mechanism behind each claim (printed beside the verdict)."""


def _f(v, spec=".3g"):
    return fmt(v, spec)     # the one formatter, at this text's default precision


def claims_table(claims: list[dict]) -> list[str]:
    """Markdown table of the paper's claims against ours.

    Parameters
    ----------
    claims : list of dict
        From :func:`hasctl.study.paper.evaluate_claims`.

    Returns
    -------
    list of str
        Lines.
    """
    lines = ["| claim (paper: intelligent lower) | scenario | paper PID | paper intelligent "
             "| paper ratio | ours PID | ours intelligent | our ratio | holds here |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c in claims:
        unit = c["metric"].rsplit("_", 1)[1]
        lines.append(
            f"| {c['statement']} (`{c['metric']}`) | {c['scenario']} | "
            f"{_f(c['paper_pid'])} | {_f(c['paper_intelligent'])} | {_f(c['paper_ratio'], '.2f')}"
            f" | {_f(c['ours_pid'])} {unit} | {_f(c['ours_intelligent'])} {unit} | "
            f"{_f(c['ours_ratio'], '.2f')} | {'**yes**' if c['holds'] else '**no**'} |")
    return lines


def _metric_table(rows, header) -> list[str]:
    lines = ["| " + " | ".join(header) + " | " + " | ".join(SIX_METRICS) + " |",
             "|" + "---|" * (len(header) + len(SIX_METRICS))]
    for labels, m in rows:
        lines.append("| " + " | ".join(labels) + " | " +
                     " | ".join(_f(m.get(k)) for k in SIX_METRICS) + " |")
    return lines


def _tuning_lines(tuning, figs) -> list[str]:
    f = tuning["files"]
    sides = [k for k in ("pid", "classical", "intelligent") if f"{k}_default" in f]
    lines = ["## How much tuning each side got", "",
             "Every side was tuned by the same seeded constriction PSO (Clerc & Kennedy 2002) "
             "on the same cost (sum over the step and the dynamic scenario, each with the jerk "
             f"load and cut at {TUNE_SCENARIO.duration:g} s, of ITAE of surface tracking + "
             "weight x integral |F_fight|, "
             f"weight {tuning['weight_default']:g} mrad s/kN) with the same swarm budget and "
             "under the same robustness constraint. Costs below are recomputed in this run "
             "[mrad s^2].", "",
             "| side | what is searched | start point | cost at start | cost tuned | "
             "evaluations | rejected (constraint) | non-finite | iterations | stop | file |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    gains = f"kp, ki, kd of both loops in [g/{PID_FACTOR:g}, {PID_FACTOR:g} g] (log10)"
    what = {"pid": gains + ", omega_d fixed",
            "classical": gains + ", omega_tr, zeta_tr",
            "intelligent": ", ".join(INTELLIGENT_SPACE.names) + ", omega_tr, zeta_tr"}
    for side in sides:
        m = f[f"{side}_default"]
        lines.append(
            f"| {side} | {what[side]} | {tuning['start_points'][side]} | "
            f"{_f(tuning['cost_before'][side]['cost'], '.4g')} | "
            f"{_f(tuning['cost_after'][side]['cost'], '.4g')} | {m['n_evaluations']} | "
            f"{m['n_rejected']} | {m['n_nonfinite']} | {m['n_iter']} | {m['stop_reason']} | "
            f"`{m['file']}` |")
    lines += ["", "Regenerate: `hasctl tune --all --out-dir src/hasctl/data` (pid, then "
              "classical, then intelligent centred on the tuned classical gains).", ""]
    for side in sides:
        v = tuning.get(side, {})
        if "omega_tr" in v:
            lines.append(f"- {side}: omega_tr = {v['omega_tr']:.4g} rad/s, "
                         f"zeta_tr = {v['zeta_tr']:.4g}")
    lines.append("")
    if "tuning_convergence" in figs:
        lines += [f"![tuning convergence]({figs['tuning_convergence']})", ""]
    if tuning["retuned"]:
        lines += ["This report was made with `--retune`: the default-weight sets were "
                  "re-optimised in this run (the weight-sensitivity rows use the stored sets).",
                  ""]
    return lines


def time_domain_lines(comp: ComparisonResult, claims: list[dict], tuning: dict, figs: dict,
                      quick: bool) -> list[str]:
    """Markdown lines of ``time_domain.md``.

    Parameters
    ----------
    comp : ComparisonResult
        From :func:`hasctl.study.comparison.run_comparison`.
    claims : list of dict
        Claim verdicts.
    tuning : dict
        Tuning summary.
    figs : dict
        Figure stem -> file.
    quick : bool
        Quick mode.

    Returns
    -------
    list of str
    """
    sc = comp.scenarios
    lines = ["# Time-domain comparison: pid, classical and intelligent, each at its best", "",
             "Paper: Ur Rehman et al., Mathematics 2023, 11, 1576, Section 5 (Figures 6-11). "
             "Nonlinear plant (corrected Eq. 4-15, limits on), sampled-data controllers at "
             f"{sc['step'].sample_rate:g} Hz. Step: {_mrad(sc['step'].command.amplitude)} at "
             f"t = {sc['step'].command.start_time:g}; dynamic: "
             f"{_mrad(sc['dynamic'].command.amplitude)} {sc['dynamic'].command.frequency:g} Hz "
             f"sine; jerk load {sc['step'].load.amplitude / 1e3:g} kN at "
             f"{sc['step'].load.start_time:g} s for {sc['step'].load.hold_time:g} s "
             "(docs/assumptions.md).", ""]
    if quick:
        lines += [f"**Quick mode**: {sc['step'].duration:g}-s runs with a "
                  f"{sc['step'].load.hold_time:g}-s load hold; numbers are not the "
                  "default report's.", ""]
    lines += fair_text.protocol_lines()
    if comp.verdicts:
        lines += ["## Headline: three strategies", ""] + fair_text.headline_lines(comp)
        lines += ["## The paper's claims re-judged (raw and load-induced metrics)", ""]
        lines += fair_text.verdict_lines(comp.verdicts)
        lines += ["## Per-component contributions", "",
                  "pid -> classical adds the trajectory generator and the feed-forward; "
                  "classical -> intelligent adds fuzzy scheduling and the force loops.", ""]
        lines += fair_text.contribution_lines(comp.contributions)
        lines += ["## Out of sample: the multisine command (in no tuning cost)", ""]
        lines += fair_text.out_of_sample_lines(comp.out_of_sample)
        lines += ["## Imperfect models (controllers on the nominal Table 5 model)", ""]
        lines += fair_text.mismatch_verdict_lines(comp.mismatch_verdicts, comp.verdicts)
        lines += fair_text.mismatch_lines(comp.mismatch, comp.time_domain)
        lines += ["## Noisy sensors (typical LVDT and load-cell noise, 16-bit quantisation)",
                  ""]
        lines += fair_text.noise_lines(comp.noise, comp.time_domain)
        lines += fair_text.scheduler_noise_lines(comp.scheduler_noise)
        lines += ["## Sensitivity row: the previous (step-only, stability-only) tuning", ""]
        lines += fair_text.step_only_lines(comp)
    lines += ["## The paper's claims against ours (intelligent against pid, raw metrics)", ""]
    lines += claims_table(claims) + [""]
    lines += ["Ratios are intelligent / PID. The paper prints numbers only for the first "
              "three claims; the others are statements read from its figures.", ""]
    lines += ["### Why a claim holds or does not hold here", ""]
    for c in claims:
        verdict = "holds" if c["holds"] else "does NOT hold"
        chain = " -> ".join(_f(comp.ablation[c["scenario"]][k][c["metric"]])
                            for k, _l in ABLATION)
        extra = ""
        if c["id"].startswith("dyn_err"):
            extra = " " + _trajectory_lag_text(comp)
        lines.append(f"- **{c['statement']}** - {verdict} "
                     f"(ratio {_f(c['ours_ratio'], '.2f')}). {EXPLANATIONS[c['id']]}{extra} "
                     f"Along the ablation chain ({', '.join(lab for _k, lab in ABLATION)}): "
                     f"{chain}.")
    lines += ["", "No scenario was adjusted to make a claim hold: the scenarios, load and "
              "cost were fixed before these runs (docs/assumptions.md).", ""]
    lines += ["## Figures (cf. paper Figures 6-11)", "",
              "Shaded: initial region (blue), jerk load (orange), after the load (green).", ""]
    for stem, name in figs.items():
        if stem.startswith("fig"):
            lines += [f"![{stem}]({name})", ""]
    lines += ["## Ablation", "",
              "Each row adds one component to the row above (same tuned gains, ranges and "
              "input gains throughout; without fuzzy scheduling the fixed tuned PID gains are "
              "used).", ""]
    for s in ("step", "dynamic"):
        rows: list[tuple[tuple[str, ...], dict]] = [((lab,), comp.ablation[s][k])
                                                    for k, lab in ABLATION]
        lines += [f"### {s}", ""] + _metric_table(rows, ["strategy"]) + [""]
    lines += [f"![ablation]({figs['ablation']})", ""]
    lines += ["## Sensitivity of the conclusions", "",
              "### PSO force-fight weight", "",
              "The default weight's sets are the fair-protocol ones; the other weights keep "
              "their stored step-only-protocol sets (not re-tuned; classical there = their "
              "trajectory + feed-forward with their PID gains).", ""]
    for s in ("step", "dynamic"):
        rows = []
        for tag in WEIGHTS:
            for k in comp.weights[tag][s]:
                rows.append(((f"{tag} ({WEIGHTS[tag]:g})", k), comp.weights[tag][s][k]))
        lines += [f"#### {s}", ""] + _metric_table(rows, ["weight [mrad s/kN]", "strategy"])
        lines.append("")
    lines += _verdict_lines(comp, "weights", list(WEIGHTS))
    lines += ["### Jerk-load size", "", "Same tuned sets, load amplitude scaled.", ""]
    for s in ("step", "dynamic"):
        rows = []
        for f in LOAD_FACTORS:
            for k in comp.loads[f][s]:
                rows.append(((f"x{f:g}", k), comp.loads[f][s][k]))
        lines += [f"#### {s}", ""] + _metric_table(rows, ["load factor", "strategy"]) + [""]
    lines += _verdict_lines(comp, "loads", list(LOAD_FACTORS))
    lines += _tuning_lines(tuning, figs)
    return lines


def _trajectory_lag_text(comp) -> str:
    """Predicted RMS error of a perfect follower of the trajectory on the dynamic sine."""
    import cmath
    import math
    tp = comp.strategies["intelligent"].trajectory_params
    cmd = comp.scenarios["dynamic"].command
    s = 1j * 2 * math.pi * cmd.frequency
    g = tp.omega ** 2 / (s * s + 2 * tp.zeta * tp.omega * s + tp.omega ** 2)
    rms = abs(1 - g) * abs(cmd.amplitude) * 1e3 / math.sqrt(2)
    return (f"Check: with omega_tr = {tp.omega:g} rad/s, zeta_tr = {tp.zeta:g}, a surface "
            f"that followed the trajectory perfectly would still have an RMS error of "
            f"|1 - G_tr(j 2 pi {cmd.frequency:g} Hz)| x {abs(cmd.amplitude) * 1e3:g} mrad / "
            f"sqrt 2 = {rms:.3g} mrad against the command (phase "
            f"{math.degrees(cmath.phase(g)):.1f} deg).")


def _verdict_lines(comp, key, tags) -> list[str]:
    lines = ["Claims holding (intelligent lower) per setting:", "",
             "| setting | " + " | ".join(c["id"] for c in evaluate_claims(
                 getattr(comp, key)[tags[0]])) + " |", "|---|" + "---|" * 8]
    for t in tags:
        cl = evaluate_claims(getattr(comp, key)[t])
        lab = f"x{t:g}" if key == "loads" else f"{t} ({WEIGHTS[t]:g})"
        lines.append(f"| {lab} | " + " | ".join("yes" if c["holds"] else "no" for c in cl)
                     + " |")
    return lines + [""]


def readme_lines(model: dict, results: dict, comp: ComparisonResult, claims: list[dict],
                 tuning: dict, figs: dict, quick: bool) -> list[str]:
    """Markdown lines of the report index ``README.md``.

    Parameters
    ----------
    model : dict
        :func:`hasctl.plant.summary.model_summary`.
    results : dict
        results.json content so far (linear analyses).
    comp : ComparisonResult
        The comparison.
    claims : list of dict
        Claim verdicts.
    tuning : dict
        Tuning summary.
    figs : dict
        Figure files.
    quick : bool
        Quick mode.

    Returns
    -------
    list of str
    """
    n_hold = sum(c["holds"] for c in claims)
    verdicts = getattr(comp, "verdicts", None) or {}
    lines = ["# hasctl report", "",
             "Generated by `hasctl report --quick` (the committed `reports/` folder is "
             "regenerated by `hasctl report --montecarlo --out reports`; `--retune` re-runs "
             "the PSO). Quick mode." if quick else
             "Generated by `hasctl report` (the committed `reports/` folder is regenerated "
             "by `hasctl report --montecarlo --out reports`; `--retune` re-runs the PSO).",
             "",
             f"Parameter set: {model['parameters']['name']}. Open-loop modes: "
             + ", ".join(f"{m['natural_frequency_rad_s']:.4g} rad/s" for m in model["modes"]
                         if m["natural_frequency_rad_s"] > 1e-6) + ".", "",
             "## Headline: three strategies, each at its best under one robustness "
             "standard", ""]
    if verdicts:
        for name, rows in verdicts.items():
            lines.append(f"- {name.replace('_vs_', ' against ')}"
                         f"{' against pid' if '_vs_' not in name else ''}: "
                         f"{sum(c['holds'] for c in rows if c['counted'])} of "
                         f"{sum(c['counted'] for c in rows)} claims hold (the load claims "
                         "on the induced metrics; lower and beyond the tuning spread)")
        lines.append("")
        lines += fair_text.scenario_tables(comp, fair_text.HEADLINE_METRICS)
        if comp.robustness:
            lines += fair_text.robustness_lines(comp.robustness, list(comp.robustness))
    lines += ["### The paper's claims, intelligent against pid (raw metrics)", "",
              f"{n_hold} of {len(claims)} claims hold here.", ""] + claims_table(claims)
    lines += ["", "Details, explanations, ablation and sensitivity: "
              "[time_domain.md](time_domain.md).", ""]
    loops = results.get("loops", {})
    lines += ["## Linear analyses of the PID baseline (tuned gains)", "",
              "| loop | GM [dB] | PM [deg] | crossover [rad/s] | Ms |", "|---|---|---|---|---|"]
    for key in ("sha", "ema"):
        m = loops.get(key, {})
        lines.append(f"| {key} | {_f(m.get('gain_margin_db'))} | "
                     f"{_f(m.get('phase_margin_deg'))} | {_f(m.get('gain_crossover_rad_s'))} |"
                     f" {_f(m.get('sensitivity_peak'))} |")
    lines += ["", "Full linear report: [frequency_response.md](frequency_response.md).", "",
              "## Key figures", "",
              f"![step force fight]({figs['fig08_step_force_fight']})", "",
              f"![step tracking error]({figs['fig07_step_tracking_error']})", "",
              f"![dynamic force fight]({figs['fig11_dynamic_force_fight']})", "",
              "## Files", "",
              "- [time_domain.md](time_domain.md): comparison, figures 6-11, ablation, "
              "sensitivity, tuning budget",
              "- [frequency_response.md](frequency_response.md): margins, responses, "
              "envelope, parameter sensitivity",
              "- [faults.md](faults.md): every fault x strategy with and without the fault "
              "monitors, one figure per fault",
              *(["- [montecarlo/README.md](montecarlo/README.md): the Monte Carlo study over "
                 "the parameter uncertainty (`hasctl report --montecarlo`)"]
                if "montecarlo" in results else []),
              "- `results.json`: every number (keys `loops`, `time_domain`, `claims`, "
              "`verdicts`, `contributions`, `out_of_sample`, `step_only`, `mismatch`, "
              "`noise`, `robustness`, `ablation`, `sensitivity`, `tuning`, `faults`, "
              "`gains`)",
              "- `manifest.json`: versions, parameters, scenarios, strategies, gains, seeds, "
              "git revision", ""]
    g = results["gains"]
    lines += [f"PID baseline gains ({results['gains_source']}): "
              + "; ".join(f"{a.upper()} " + ", ".join(
                  f"{t} {g[a][t]:.4g} {_unit(a, t)}" for t in ("kp", "ki", "kd"))
                  for a in ("sha", "ema")) + ".", ""]
    return lines
