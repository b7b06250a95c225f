"""Rendering of sine-stream estimates: the estimate against the linear prediction.

:func:`sweep_figure` draws records of :func:`hasctl.analysis.sweep.sweep_record`;
:func:`validation_lines` writes the frequency report's validation section;
:func:`write_sweep` publishes ``hasctl sweep``'s folder. Nothing here computes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..output import fmt as _fmt

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.figure import Figure

__all__ = ["sweep_figure", "validation_lines", "sweep_lines", "write_sweep"]


def sweep_figure(records: list, title: str = "") -> Figure:
    """Bode of each record's estimate (markers) and linear prediction (line), and their
    difference [dB, deg].

    Parameters
    ----------
    records : list of dict
        :func:`hasctl.analysis.sweep.sweep_record` results.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from .._plotting import legend_outside
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for i, rec in enumerate(records):
        c = f"C{i}"
        w = np.asarray(rec["frequency_rad_s"])
        lab = f"{rec['loop']}, {rec['amplitude']:g}"
        ax[0].semilogx(w, rec["estimate"]["magnitude_db"], "o", color=c, ms=4,
                       label=f"{lab}: estimate")
        ax[1].semilogx(w, rec["estimate"]["phase_deg"], "o", color=c, ms=4)
        if rec["linear"] is not None:
            ax[0].semilogx(w, rec["linear"]["magnitude_db"], "-", color=c, lw=1,
                           label=f"{lab}: discrete-time linear")
            ax[1].semilogx(w, rec["linear"]["phase_deg"], "-", color=c, lw=1)
            ax[2].semilogx(w, rec["difference"]["db"], "o-", color=c, ms=3,
                           label=f"{lab} [dB]")
            ax[2].semilogx(w, rec["difference"]["deg"], "s--", color=c, ms=3,
                           label=f"{lab} [deg]")
    ax[0].set_ylabel("magnitude [dB]")
    ax[1].set_ylabel("phase [deg]")
    ax[2].set_ylabel("estimate - linear [dB, deg]")
    ax[2].set_xlabel("frequency omega [rad/s]")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
    for a in (ax[0], ax[2]):
        legend_outside(a, fontsize=7, title="loop, amplitude" if a is ax[0] else None)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def validation_lines(validation: dict, discrete: dict, continuous: dict, fig: str) -> list:
    """Markdown of the frequency report's validation section.

    Parameters
    ----------
    validation : dict
        :func:`hasctl.analysis.sweep.validation_study`.
    discrete, continuous : dict
        ``loops.<loop>.discrete`` and ``loops.<loop>`` of ``results.json`` (margins).
    fig : str
        Figure file name.

    Returns
    -------
    list of str
    """
    L = ["## Validation against the nonlinear loop (sine stream)", "",
         "Each loop broken at its plant input is estimated on the nonlinear sampled-data "
         "loop (10 kHz, every limit on, the other loop closed): a small sine injected after "
         "the controller, first harmonics over whole periods after settling, "
         "`L = -C_1/U_1` (docs/frequency_response.md, 'Validation against the nonlinear "
         "loop'). The prediction it is checked against is the discrete-time loop as "
         "implemented (zero-order-hold plant, forward-Euler integral, Tustin derivative).",
         "", "| loop | amplitude | points | max difference [dB] | max difference [deg] | "
         "tolerance | result |", "|---|---|---|---|---|---|---|"]
    for k, r in validation.items():
        t = r["tolerance"]
        L.append(f"| {k} | {r['amplitude']:g} {'A' if k == 'sha' else 'V'} | "
                 f"{len(r['frequency_rad_s'])} | {r['max_error_db']:.2g} | "
                 f"{r['max_error_deg']:.2g} | {t['db']:g} dB, {t['deg']:g} deg up to "
                 f"{t['up_to_hz']:g} Hz | {'PASS' if r['passed'] else 'FAIL'} |")
    L += ["", "Margins: continuous-time loop, discrete-time loop (dense grid below the "
          "Nyquist frequency), and read off the estimate's grid next to the discrete loop "
          "on the same grid (a coarse grid can miss a crossing: compare like with like):", "",
          "| loop | GM continuous [dB] | GM discrete [dB] | PM continuous [deg] | "
          "PM discrete [deg] | GM / PM estimate (grid) | GM / PM discrete (grid) |",
          "|---|---|---|---|---|---|---|"]
    for k, r in validation.items():
        c, d = continuous[k], discrete[k]
        me, ml = r["margins"]["estimate"], r["margins"]["linear"]
        L.append(f"| {k} | {_fmt(c['gain_margin_db'], '.2f')} | "
                 f"{_fmt(d['gain_margin_db'], '.2f')} | {_fmt(c['phase_margin_deg'], '.1f')} "
                 f"| {_fmt(d['phase_margin_deg'], '.1f')} | "
                 f"{_fmt(me['gain_margin_db'], '.2f')} / {_fmt(me['phase_margin_deg'], '.1f')}"
                 f" | {_fmt(ml['gain_margin_db'], '.2f')} / "
                 f"{_fmt(ml['phase_margin_deg'], '.1f')} |")
    L.append("")
    for k in validation:
        c, d = continuous[k], discrete[k]
        if c["gain_margin_db"] is not None and d["gain_margin_db"] is not None:
            L.append(f"- {k}: sampling changes the gain margin by "
                     f"{d['gain_margin_db'] - c['gain_margin_db']:+.2f} dB and the phase "
                     f"margin by {d['phase_margin_deg'] - c['phase_margin_deg']:+.2f} deg "
                     "(the zero-order hold's half-sample delay and the discretised PID).")
    verdict = []
    for k in validation:
        rq = discrete[k].get("requirement")
        if rq is not None:
            verdict.append(f"{k} {'PASS' if rq['passed'] else 'FAIL: ' + '; '.join(rq['reasons'])}")
    L += ["", "Validated within tolerance, the discrete-time loop is the default robustness "
          "standard: the fair comparison's tuning constraint and worst-case margins "
          "(`envelope`, `envelope.with_force_loops`) are read on it "
          "(`Requirements.sample_time_s` = 1e-4 s; None restores the continuous standard). "
          "These gains against it: " + ("; ".join(verdict) or "not checked") + ".", "",
          f"![validation]({fig})", ""]
    return L


def sweep_lines(records: list, fig: str, note: str) -> list:
    """Markdown of ``hasctl sweep``'s README.md.

    Parameters
    ----------
    records : list of dict
        :func:`hasctl.analysis.sweep.sweep_record` results.
    fig : str
        Figure file name.
    note : str
        What was run (break point, signals, settling, averaging).

    Returns
    -------
    list of str
    """
    L = ["# Sine-stream estimate", "", note, ""]
    for r in records:
        L += [f"## {r['loop']}, amplitude {r['amplitude']:g}", "",
              "| f [Hz] | estimate [dB] | [deg] | linear [dB] | [deg] | distortion | "
              "limited | settle periods |", "|---|---|---|---|---|---|---|---|"]
        for i, w in enumerate(r["frequency_rad_s"]):
            lin = r["linear"]
            L.append(f"| {w / (2 * np.pi):.4g} | {r['estimate']['magnitude_db'][i]:.3f} | "
                     f"{r['estimate']['phase_deg'][i]:.2f} | "
                     f"{'-' if lin is None else format(lin['magnitude_db'][i], '.3f')} | "
                     f"{'-' if lin is None else format(lin['phase_deg'][i], '.2f')} | "
                     f"{r['distortion'][i]:.2g} | {r['limited_fraction'][i]:.2f} | "
                     f"{r['settle_periods'][i]} |")
        if "closed_loop" in r:
            ce, cl = r["closed_loop"]["estimate"], r["closed_loop"]["linear"]
            L += ["", f"Closed loop on this grid: estimate bandwidth "
                  f"{_fmt(ce['bandwidth_3db_rad_s'], '.3g')} rad/s, peak {ce['peak_db']:.2f} dB; "
                  "linear " + ("n/a" if cl is None else
                               f"{_fmt(cl['bandwidth_3db_rad_s'], '.3g')} rad/s, peak "
                               f"{cl['peak_db']:.2f} dB") + "."]
        if "margins" in r:
            me, ml = r["margins"]["estimate"], r["margins"].get("linear")
            L += ["", f"Margins on this grid: estimate GM {_fmt(me['gain_margin_db'], '.2f')} "
                  f"dB, PM {_fmt(me['phase_margin_deg'], '.1f')} deg; linear "
                  + ("n/a" if ml is None else f"GM {_fmt(ml['gain_margin_db'], '.2f')} dB, PM "
                     f"{_fmt(ml['phase_margin_deg'], '.1f')} deg") + "."]
        L.append("")
    L += [f"![sweep]({fig})", ""]
    return L


def write_sweep(out: str | Path, results: dict, records: list, note: str) -> None:
    """Publish ``results.json``, ``README.md`` and ``sweep.png`` into ``out`` atomically.

    Parameters
    ----------
    out : str or pathlib.Path
        Output folder.
    results : dict
        The ``results.json`` content.
    records : list of dict
        The sweep records (figure and tables).
    note : str
        What was run.
    """
    import matplotlib
    matplotlib.use("Agg")

    from ..output import publish, save_figure, write_json
    with publish(out, "sweep") as tmp:
        save_figure(sweep_figure(records, "sine-stream estimate against the linear "
                                 "prediction"), tmp / "sweep.png")
        (tmp / "README.md").write_text("\n".join(sweep_lines(records, "sweep.png", note))
                                       + "\n", encoding="utf-8")
        write_json(tmp / "results.json", results)
