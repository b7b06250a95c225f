"""Renderer of the frequency-response report: ``frequency_response.md``, PNGs, ``results.json``.

:func:`render_frequency_report` writes a computed
:class:`~hasctl.analysis.linear_study.LinearStudy` into a folder it is given
(no atomic write of its own, so it can share a folder with other renderers);
:func:`write_frequency_report` locks its output folder, computes the study and
publishes its files into it (:func:`hasctl.fs.output_folder`). ``hasctl frequency`` and
``analyses/frequency_response.py`` use the latter, ``hasctl report`` the former.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..analysis.envelope import STATEMENT
from ..analysis.feedforward_benefit import EVAL_FREQUENCIES_RAD_S
from ..analysis.linear_study import RESULT_KEYS, LinearStudy, linear_study
from ..analysis.margin_sensitivity import METRIC_LABELS, METRICS
from ..analysis.requirements import DEFAULT_REQUIREMENTS, Requirements
from ..controllers.gains import GainSet, gain_unit
from ..controllers.tuned import DEFAULT_GAINS
from ..output import fmt, publish, save_figure, write_json
from ..parameters import TABLE5, HASParameters
from ..simulation.scenarios import SCENARIOS

__all__ = ["render_frequency_report", "write_frequency_report", "RESULT_KEYS"]

_STEP_RAD = SCENARIOS["step"].command.amplitude  # the step command [rad] (30 mrad)


def _fmt(v, spec=".4g"):
    """A margin, crossover, bandwidth or time of this report as text (:func:`fmt`); a None
    here means unbounded (no crossing: an infinite margin), spelled as the infinity."""
    return fmt(math.inf if v is None else v, spec)


def _save(fig, out: Path, name: str) -> str:
    for ax in fig.axes:  # minor log ticks cost half the rendering time; not needed here
        ax.minorticks_off()
    return save_figure(fig, out / name)


def _loops_section(la, lines):
    d = la.to_dict()
    req = la.requirements
    lines += ["## Stability margins (loop at a time)", "",
              "Each PID loop is broken at its plant input with the other loop closed "
              "(`sha`, `ema`), with the other actuator detached and the surface free "
              "(`*_alone`), or with the other actuator attached but failed passive "
              "(`sha_ema_freewheel`: EMA unpowered, windings open, its rotor inertia and "
              "friction still on the surface; `ema_sha_damping`: SHA in damping mode, "
              "chambers bypassed, c_b = A_j^2 R_b; docs/model.md, 'Degraded modes "
              "(linear)'); all with the same gains. `L = C P`, `S = 1/(1+L)`. Margins "
              "come from the loop's frequency response on a dense grid with brentq "
              "refinement of the crossings "
              "(cross-checked against python-control `stability_margins` in the tests). "
              "Closed-loop stability is from the eigenvalues of the closed-loop A matrix.", "",
              "| loop | stable | GM [dB] | w_pc [rad/s] | PM [deg] | w_gc [rad/s] | "
              "delay margin [s] | Ms | disk margin alpha | disk PM [deg] | requirement |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, m in d["loops"].items():
        c = la.checks[k]
        lines.append(
            f"| {k} | {'yes' if m['closed_loop_stable'] else 'NO'} | "
            f"{_fmt(m['gain_margin_db'], '.2f')} | {_fmt(m['phase_crossover_rad_s'])} | "
            f"{_fmt(m['phase_margin_deg'], '.1f')} | {_fmt(m['gain_crossover_rad_s'])} | "
            f"{_fmt(m['delay_margin_s'])} | {_fmt(m['sensitivity_peak'], '.3f')} | "
            f"{_fmt(m['disk_margin'], '.3f')} | {_fmt(m['disk_phase_margin_deg'], '.1f')} | "
            f"{'PASS' if c.passed else 'FAIL: ' + '; '.join(c.reasons)} |")
    slow = d["closed_loop"]["slowest_pole_rad_s"]
    lines += ["", f"Requirement: GM >= {req.gain_margin_db:g} dB and PM >= "
              f"{req.phase_margin_deg:g} deg ({req.source}); the thresholds are configurable "
              "(`Requirements` in `hasctl.analysis`). This table is of the continuous-time "
              "loops; the robustness standard reads the discrete-time loop as implemented "
              "(section 'Validation against the nonlinear loop').", ""]
    failed = [c for c in la.checks.values() if not c.passed]
    if failed:
        for c in failed:
            lines.append(f"- **{c.loop} FAILS**: {'; '.join(c.reasons)}.")
    else:
        lines.append("All loops meet the requirement.")
    lines += ["", f"Coupled closed loop (both loops closed): "
              f"{'stable' if la.stable else 'UNSTABLE'}; rightmost pole "
              f"{slow[0]:.4g} {'+' if slow[1] >= 0 else '-'} {abs(slow[1]):.3g}j rad/s.", "",
              ]
    wc, wa = la.margins["sha"].gain_crossover_rad_s, la.margins["sha_alone"].gain_crossover_rad_s
    if math.isfinite(wc) and math.isfinite(wa) and wc < 0.2 * wa:
        lines += [
            "Why the SHA loop crosses over so low with the EMA loop closed "
            f"({wc:.3g} rad/s, against {wa:.3g} rad/s for the SHA alone on the free "
            "surface): the EMA loop holds the surface stiffly through the stiff attachments, "
            "so the SHA sees an almost blocked load. A blocked hydraulic cylinder does not "
            "integrate the valve flow into position; the flow goes into compressing oil and "
            "leakage (x_s/u_sv becomes a lag with a small DC gain, k_q k_sv A/(k_ce k_eff)), "
            "so the SHA's PID has little loop gain left.", ""]
    if la.stable and slow[0] > -1.0:
        lines += [
            f"The slow closed-loop pole ({slow[0]:.3g} rad/s) belongs to the SHA loop closing "
            "at its low crossover: the SHA's integrator slowly winds up against the EMA's "
            "integrator, which holds the surface; each removes its own small position error "
            "through the stiff coupling (the pole moves roughly in proportion to the SHA's "
            "k_i). It shows as a slowly decaying force fight, hardly in the surface "
            "position.", ""]


def _response_section(study, figs, tmp, lines):
    gof = study.gang_of_four
    lines += ["## Gang of four", "",
              "Loop at a time (other loop closed). `S` output disturbance -> position, `T` "
              "reference -> position, `PS` input disturbance -> position, `CS` reference/noise "
              "-> actuator command.", "",
              "| loop | max abs S | max abs T | max abs PS | max abs CS |", "|---|---|---|---|---|"]
    for k, g in gof.items():
        p = g.peaks()
        lines.append(" | ".join([f"| {k}"] + [
            f"{p[n][0]:.4g} {g.units[n]} at {p[n][1]:.3g} rad/s" for n in ("S", "T", "PS", "CS")])
            + " |")
    lines.append("")
    for k, g in gof.items():
        figs[f"gof_{k}"] = _save(g.plot().figure, tmp, f"gang_of_four_{k}.png")
        lines += [f"![gang of four {k}]({figs[f'gof_{k}']})", ""]
    lines += ["Low-frequency `CS` is large for the SHA: with the EMA loop holding the "
              "surface, moving x_s alone needs a large valve current (`CS -> 1/P` where "
              "`|L| >> 1`).", ""]
    cr = study.command
    d = cr.to_dict()
    si = d["step_info_theta"]
    figs["command"] = _save(cr.plot().figure, tmp, "command_response.png")
    lines += ["## Closed-loop command response", "",
              "Both loops closed, `x_ref = r_c theta_ref` to both PIDs, no trajectory filter "
              "and no feed-forward, F_air = 0.", ""]
    if not d["closed_loop_stable"]:
        lines += ["**The closed loop is UNSTABLE: bandwidths and step metrics are "
                  "meaningless and not reported.**", "", f"![command response]({figs['command']})",
                  ""]
        return
    lines += [
              "| quantity | value |", "|---|---|",
              f"| -3 dB bandwidth of theta_c/theta_ref | {_fmt(d['bandwidth_3db_rad_s'])} rad/s |",
              f"| -90 deg bandwidth | {_fmt(d['bandwidth_90deg_rad_s'])} rad/s |",
              f"| resonance peak | {d['resonance_peak_db']:.2f} dB |",
              f"| peak abs F_fight/theta_ref | {d['fight_peak_n_per_rad']:.4g} N/rad at "
              f"{d['fight_peak_rad_s']:.4g} rad/s |",
              f"| step rise time (10-90 %) | {_fmt(si['RiseTime'])} s |",
              f"| step settling time (2 %) | {_fmt(si['SettlingTime'])} s |",
              f"| step overshoot | {_fmt(si['Overshoot'], '.2f')} % |",
              f"| step peak abs F_fight | {d['fight_step_peak_n_per_rad']:.4g} N/rad "
              f"({d['fight_step_peak_n_per_rad'] * _STEP_RAD / 1e3:.3g} kN for a "
              f"{_STEP_RAD * 1e3:g} mrad step) |",
              f"| F_fight at end of step ({d['step_horizon_s']:g} s) | "
              f"{d['fight_step_final_n_per_rad']:.4g} N/rad (decays with the slowest "
              "closed-loop pole) |",
              "", f"![command response]({figs['command']})", ""]


def _ff_section(study, figs, tmp, lines):
    ffa = study.feedforward
    d = ffa.to_dict()
    figs["ff"] = _save(ffa.plot().figure, tmp, "feedforward.png")
    ws = [str(w) for w in EVAL_FREQUENCIES_RAD_S]
    lines += ["## Feed-forward (Eq. 18/19, corrected)", "",
              f"Command -> trajectory generator (Eq. 17, linear part, omega_tr = "
              f"{d['omega_tr_rad_s']:g} rad/s, zeta_tr = {d['zeta_tr']:g}) -> both PIDs, plus "
              "the linear feed-forward (plant inversion along the trajectory) on the PID "
              "outputs. The feed-forward's load terms are the predicted shares of the surface "
              "load (M_c x_tr'' + aero spring, split by the attachment stiffnesses), not "
              "measured forces, which would close a high-gain feedback path. Tracking error "
              "`(x_tr - x_c)/x_r` [-], force fight `F_fight/x_r` [N/m]. Perturbed rows: the "
              "plant parameter is off by the factor shown while the feed-forward keeps the "
              "nominal model; the attenuation is relative to PID only on the same plant.", "",
              "| case | " + " | ".join(f"error at {w} rad/s" for w in ws) + " | "
              + " | ".join(f"error att. [dB] at {w}" for w in ws) + " | "
              + " | ".join(f"F_fight [N/m] at {w}" for w in ws) + " | "
              + " | ".join(f"fight att. [dB] at {w}" for w in ws) + " |",
              "|---" * (1 + 4 * len(ws)) + "|"]
    for k, r in d["cases"].items():
        lines.append(f"| {k} | " + " | ".join(
            [f"{r['error_abs'][w]:.3g}" for w in ws]
            + [f"{r['error_attenuation_db'][w]:.1f}" for w in ws]
            + [f"{r['fight_n_per_m'][w]:.3g}" for w in ws]
            + [f"{r['fight_attenuation_db'][w]:.1f}" for w in ws]) + " |")
    worst = {}
    for k, r in d["cases"].items():
        if k in ("none", "ff"):
            continue
        name = k.rsplit(" x", 1)[0]
        worst[name] = max(worst.get(name, -1e9), max(r["fight_attenuation_db"].values()))
    top = sorted(worst, key=worst.get, reverse=True)[:2]
    lines += ["", "With the nominal model the feed-forward removes almost all of the force "
              "fight (the two actuators are driven along the same trajectory) and leaves "
              "only the attachment-compliance lag in the tracking error. The benefit "
              f"degrades most with errors in {' and '.join(top)}; worst force-fight "
              "attenuation per parameter over the perturbations and frequencies: "
              + ", ".join(f"{k} {v:+.1f} dB" for k, v in worst.items())
              + " (positive: the mismatched feed-forward makes the force fight worse than "
              "PID alone).", "", f"![feed-forward]({figs['ff']})", ""]


def _envelope_section(study, figs, tmp, lines):
    env = study.envelope
    d = env.to_dict()
    figs["envelope"] = _save(env.plot().figure, tmp, "envelope.png")
    lines += ["## Fuzzy gain envelope (frozen gains)", "",
              "Each scheduled gain K = (K_max - K_min) K' + K_min, K' in [0.1, 1.15] (Table 2), "
              f"K_min and K_max from {study.ranges_source}, so the applied gains span "
              "K_min + 0.1 (K_max - K_min) .. K_min + 1.15 (K_max - K_min). Analysed: all "
              f"{d['n_corners']} corners of K' in {{0.1, 1.15}}^6, the centre and "
              f"{d['n_points'] - d['n_corners'] - 1} interior Latin-hypercube points "
              f"({d['n_points']} frozen gain sets).", "",
              f"Every frozen closed loop stable: **{'yes' if d['all_frozen_stable'] else 'NO'}**"
              f" ({d['n_unstable']} unstable).", "",
              "| loop | worst GM [dB] | worst PM [deg] | worst Ms | meets requirement "
              "everywhere |", "|---|---|---|---|---|"]
    for k, r in d["worst"].items():
        lines.append(f"| {k} | {_fmt(r['gain_margin_db'], '.2f')} | "
                     f"{_fmt(r['phase_margin_deg'], '.1f')} | "
                     f"{_fmt(r['sensitivity_peak'], '.3f')} | "
                     f"{'yes' if r['meets_requirement_everywhere'] else 'NO'} |")
    rob = study.robustness.to_dict()
    lines += ["", "With the force loops closed at their frozen gains as well (the robustness "
              "standard of the time-domain comparison: "
              f"{rob['n_gain_sets']} gain sets, corners of the position gains x force loops "
              "at their lowest and highest reachable gains, centre, interior points):", "",
              "| loop | worst GM [dB] | worst PM [deg] | worst Ms |", "|---|---|---|---|"]
    for k in ("sha", "ema"):
        r = rob[k]
        lines.append(f"| {k} | {_fmt(r['gain_margin_db'], '.2f')} | "
                     f"{_fmt(r['phase_margin_deg'], '.1f')} | "
                     f"{_fmt(r['sensitivity_peak'], '.3f')} |")
    lines += ["", f"Stable everywhere: **{'yes' if rob['all_stable'] else 'NO'}**; meets the "
              f"requirement everywhere: **{'yes' if rob['meets_requirement'] else 'NO'}**.",
              "", f"**{STATEMENT}**", "", f"![envelope]({figs['envelope']})", ""]


def _sensitivity_section(study, figs, tmp, lines):
    sr = study.sensitivity
    requirements = study.requirements
    d = sr.to_dict()
    figs["tornado"] = _save(sr.plot().figure, tmp, "tornado.png")
    head = [f"{METRIC_LABELS[m][0]} [{METRIC_LABELS[m][1]}]" for m in METRICS]
    lines += ["## Parameter sensitivity", "",
              "One parameter group at a time (both attachment stiffnesses together; motor "
              "torque and back-EMF constants together), loops at a time with the other loop "
              "closed, bandwidth = -3 dB of theta_ref -> theta_c. `load_pressure` rows: orifice "
              "valve law linearised at the operating load pressure (fraction of supply "
              "pressure).", "",
              "| parameter | factor | " + " | ".join(head) + " | stable |",
              "|---" * (3 + len(head)) + "|",
              "| nominal | 1 | " + " | ".join(_fmt(d["nominal"][m], ".4g") for m in METRICS)
              + " | yes |"]
    for p, rows in d["cases"].items():
        for f, m in rows.items():
            lines.append(f"| {p} | {f} | " + " | ".join(_fmt(m[k], ".4g") for k in METRICS)
                         + f" | {'yes' if m['stable'] else 'NO'} |")
    # the verdict on the raw margins: the JSON table writes NaN and +-inf alike as None
    fails = []
    for (p, f), m in sr.cases.items():
        for loop in ("sha", "ema"):
            gm, pm = m[f"{loop}_gm_db"], m[f"{loop}_pm_deg"]
            if not (gm >= requirements.gain_margin_db and pm >= requirements.phase_margin_deg
                    and m["stable"]):
                fails.append(f"{loop} loop at {p} x{f:g}")
    lines += ["", "Requirement over the sensitivity cases: " + (
        "met in every case." if not fails else "NOT met for " + ", ".join(fails) + "."),
        "", f"![tornado]({figs['tornado']})", ""]


def render_frequency_report(study: LinearStudy, folder: str | Path) -> dict:
    """Write ``frequency_response.md`` and its PNG figures into ``folder``.

    Parameters
    ----------
    study : LinearStudy
        The computed analyses.
    folder : str or pathlib.Path
        Existing folder to write into (files are overwritten; nothing else is touched).

    Returns
    -------
    dict
        The ``results.json`` content: :meth:`LinearStudy.to_dict` plus ``meta``
        (``quick``, ``figures``, ``runtime_s`` of the computation [s]).
    """
    tmp = Path(folder)
    params, gains, la = study.params, study.gains, study.loops
    results = study.to_dict()
    lines = ["# Frequency-response report", "",
             f"Parameter set: {params.name}. Gains: {gains.name} ({gains.source}). "
             f"Linear model of Eq. 4-15 (corrected, docs/model.md), continuous time, SI "
             f"units. {'Quick mode (coarse grids). ' if study.quick else ''}", "",
             "Gain units: " + "; ".join(
                 f"{a.upper()} " + ", ".join(f"{t} [{gain_unit(a, t).replace('*', ' ')}]"
                                             for t in ("kp", "ki", "kd")) for a in ("sha", "ema"))
             + f"; omega_d [{gain_unit('sha', 'omega_d')}] (see docs/frequency_response.md).", "",
             "| loop | kp | ki | kd | omega_d |", "|---|---|---|---|---|"]
    for key in ("sha", "ema"):
        g = getattr(gains, key)
        lines.append(f"| {key} | {g.kp:g} | {g.ki:g} | {g.kd:g} | {g.omega_d:g} |")
    lines.append("")
    figs = {}
    figs["plant"] = _save(study.bode.plot().figure, tmp, "plant_bode.png")
    figs["loops"] = _save(la.plot().figure, tmp, "loops_bode_nyquist.png")
    lines += ["## Open-loop plant", "", f"![plant Bode]({figs['plant']})", ""]
    _loops_section(la, lines)
    lines += [f"![loops]({figs['loops']})", ""]
    _response_section(study, figs, tmp, lines)
    _ff_section(study, figs, tmp, lines)
    _envelope_section(study, figs, tmp, lines)
    _sensitivity_section(study, figs, tmp, lines)
    if study.validation is not None:
        from .sweep import sweep_figure, validation_lines
        fig = sweep_figure(list(study.validation.values()),
                           "pid loops: sine-stream estimate vs discrete-time linear")
        figs["validation"] = _save(fig, tmp, "validation_sweep.png")
        lines += validation_lines(study.validation,
                                  {k: results["loops"][k]["discrete"] for k in ("sha", "ema")},
                                  results["loops"], figs["validation"])
    if study.broadband is not None:
        from .broadband import comparison_figure, comparison_lines
        figs["broadband"] = _save(comparison_figure(study.broadband, study.validation), tmp,
                                  "broadband_fit.png")
        lines += comparison_lines(study.broadband, study.validation, figs["broadband"],
                                  study.quick)
    results["meta"] = {"quick": study.quick, "figures": figs, "runtime_s": study.runtime_s}
    (tmp / "frequency_response.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return results


def write_frequency_report(out_dir: str | Path, params: HASParameters = TABLE5,
                           gains: GainSet = DEFAULT_GAINS, quick: bool = False,
                           requirements: Requirements = DEFAULT_REQUIREMENTS,
                           broadband: bool = False) -> dict:
    """Run the linear analyses and publish the frequency-response report in ``out_dir``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output directory: locked while the command runs, its files replaced one by one
        at the end (:func:`hasctl.fs.output_folder`; a failed run changes nothing,
        files of others are kept).
    params : HASParameters
        Plant parameters (default Table 5).
    gains : GainSet
        PID gains.
    quick : bool
        Coarser grids and fewer envelope/sensitivity points (for tests).
    requirements : Requirements
        Margin limits (default gain margin >= 6 [dB], phase margin >= 45 [deg]).
    broadband : bool
        Add the noise study (typical sensors, 20 analysed periods per loop) to the section
        'Broadband estimate and fitted model', which every report has (one multisine run
        per loop, the fitted model's margins against the discrete analysis and the sine
        stream; ``results.json`` -> ``broadband``, figure ``broadband_fit.png``).

    Returns
    -------
    dict
        The content of ``results.json`` (:func:`render_frequency_report`).
    """
    with publish(out_dir, "frequency") as tmp:
        study = linear_study(params, gains, quick=quick, requirements=requirements,
                             noise_study=broadband)
        results = render_frequency_report(study, tmp)
        write_json(tmp / "results.json", results, indent=2)
    return results
