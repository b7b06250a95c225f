"""Rendering of broadband estimates (``hasctl sweep --signal``): the estimate, the
discrete-time loop, the fitted model and (when run) the sine stream in one Bode figure,
the coherence, and the margins table. Nothing here computes.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.figure import Figure

__all__ = ["broadband_figure", "broadband_lines", "write_broadband", "comparison_figure",
           "comparison_lines"]


def _on_branch(w, phase_deg, record: dict) -> np.ndarray:
    """Sine-stream phases [deg] moved by whole turns onto the branch of a broadband
    record's phase (a coarse grid's unwrap can miss turns between its points)."""
    ph = np.asarray(phase_deg, dtype=float)
    ref = np.interp(np.log(np.asarray(w, dtype=float)), np.log(record["frequency_rad_s"]),
                    record["estimate"]["phase_deg"])
    return ph + 360.0 * np.round((ref - ph) / 360.0)


def _fmt(v, spec=".3g"):
    return "n/a" if v is None else format(v, spec)


def broadband_figure(records: list, sine: dict | None = None, title: str = "") -> Figure:
    """Bode magnitude and phase (estimate: markers; discrete loop: line; fit: dashed; sine
    stream: squares) and the coherence of each record.

    Parameters
    ----------
    records : list of dict
        :func:`hasctl.analysis.broadband.broadband_record` results (with ``fit`` when
        fitted: ``fit.response`` ``magnitude_db``/``phase_deg`` at the lines).
    sine : dict, optional
        A sine-stream record (:func:`hasctl.analysis.sweep.sweep_record`).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from .._plotting import legend_outside
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True,
                           gridspec_kw={"height_ratios": [3, 3, 1.5]})
    for i, rec in enumerate(records):
        c = f"C{i}"
        w = np.asarray(rec["frequency_rad_s"])
        lab = (f"command {rec['signal']['kind']}, {rec['amplitude'] * 1e3:g} mrad"
               if rec["loop"] == "command" else
               f"{rec['loop']} {rec['signal']['kind']}, {rec['amplitude']:g}")
        ax[0].semilogx(w, rec["estimate"]["magnitude_db"], "o", color=c, ms=3,
                       label=f"{lab}: estimate")
        ax[1].semilogx(w, rec["estimate"]["phase_deg"], "o", color=c, ms=3)
        if rec["linear"] is not None:
            ax[0].semilogx(w, rec["linear"]["magnitude_db"], "-", color="k", lw=1,
                           label="discrete-time closed loop" if rec["loop"] == "command"
                           else "discrete-time loop")
            ax[1].semilogx(w, rec["linear"]["phase_deg"], "-", color="k", lw=1)
        fit = rec.get("fit")
        if fit is not None:
            ax[0].semilogx(w, fit["response"]["magnitude_db"], "--", color="C3", lw=1.2,
                           label=f"fit, order {fit['order']}")
            ax[1].semilogx(w, fit["response"]["phase_deg"], "--", color="C3", lw=1.2)
        coh = np.array([np.nan if x is None else x for x in rec["coherence"]], dtype=float)
        ax[2].semilogx(w, coh, ".-", color=c, ms=3, lw=0.8, label=lab)
    if sine is not None:
        w = np.asarray(sine["frequency_rad_s"])
        ax[0].semilogx(w, sine["estimate"]["magnitude_db"], "s", mfc="none", color="C2",
                       ms=6, label="sine stream")
        ph = sine["estimate"]["phase_deg"]
        ax[1].semilogx(w, _on_branch(w, ph, records[0]) if records else ph, "s", mfc="none",
                       color="C2", ms=6)
    sym = "T" if records and records[0]["loop"] == "command" else "L"
    ax[0].set_ylabel(f"|{sym}| [dB]")
    ax[1].set_ylabel(f"angle {sym} [deg]")
    ax[2].set_ylabel("coherence [-]")
    ax[2].set_ylim(0.0, 1.05)
    ax[2].set_xlabel("frequency omega [rad/s]")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
    legend_outside(ax[0], fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _margin_row(name, m):
    if m is None:
        return f"| {name} | n/a | n/a | n/a | n/a | n/a |"
    return (f"| {name} | {_fmt(m.get('gain_margin_db'), '.3f')} | "
            f"{_fmt(m.get('phase_margin_deg'), '.2f')} | "
            f"{_fmt(m.get('gain_crossover_rad_s'), '.4g')} | "
            f"{_fmt(m.get('phase_crossover_rad_s'), '.4g')} | "
            f"{_fmt(m.get('sensitivity_peak'), '.4f')} |")


def _closed_row(name, c):
    if c is None:
        return f"| {name} | n/a | n/a | n/a |"
    return (f"| {name} | {_fmt(c.get('bandwidth_3db_rad_s'), '.4g')} | "
            f"{_fmt(c.get('peak_db'), '.3f')} | {_fmt(c.get('peak_rad_s'), '.4g')} |")


def _fit_table(r: dict, fit: dict, sine: dict | None) -> list:
    """The fitted model's table: margins of a loop break, bandwidth and peak of the
    command response, against the discrete-time analysis, the estimate and the sine
    stream."""
    if r["loop"] == "command":
        cl = r["closed_loop"]
        L = ["| command response | bandwidth -3 dB [rad/s] | peak [dB] | peak at [rad/s] |",
             "|---|---|---|---|",
             _closed_row("discrete-time closed loop (dense grid)", fit["closed_loop"]["discrete"]),
             _closed_row(f"fitted model (order {fit['order']})", fit["closed_loop"]["fit"]),
             _closed_row("broadband estimate (lines)", cl["estimate"])]
        if sine is not None and "closed_loop" in sine:
            L.append(_closed_row("sine stream (its grid)", sine["closed_loop"]["estimate"]))
        return L
    L = ["| loop | GM [dB] | PM [deg] | gain crossover [rad/s] | "
         "phase crossover [rad/s] | Ms [-] |", "|---|---|---|---|---|---|",
         _margin_row("discrete-time analysis", fit["margins"]["discrete"]),
         _margin_row(f"fitted model (order {fit['order']})", fit["margins"]["fit"]),
         _margin_row("broadband estimate (lines)", r["margins"]["estimate"])]
    if sine is not None and "margins" in sine:
        L.append(_margin_row("sine stream (its grid)", sine["margins"]["estimate"]))
    return L


def broadband_lines(records: list, fig: str, note: str, sine: dict | None = None) -> list:
    """Markdown of ``hasctl sweep --signal``'s README.md.

    Parameters
    ----------
    records : list of dict
        Broadband records.
    fig : str
        Figure file name.
    note : str
        What was run.
    sine : dict, optional
        A sine-stream record for comparison.

    Returns
    -------
    list of str
    """
    L = ["# Broadband estimate", "", note, ""]
    for r in records:
        s = r["signal"]
        peak = (f"{r['amplitude'] * 1e3:g} mrad" if r["loop"] == "command"
                else f"{r['amplitude']:g} {'A' if r['loop'] == 'sha' else 'V'}")
        L += [f"## {r['loop']}, {s['kind']}, peak {peak}", "",
              f"- signal: {s['description']}",
              f"- one run of {r['simulated_time_s']:.4g} simulated seconds "
              f"({r['settle_periods']} settling + {r['averaged_periods']} analysed periods)"
              + ("" if r.get("sine_stream_simulated_time_s") is None else
                 f"; the default sine stream takes {r['sine_stream_simulated_time_s']:.4g} s"),
              f"- sensors: {r['noise']}; limited fraction {r['limited_fraction']:.3g}; "
              f"distortion {_fmt(r['distortion'], '.2g')}; coherence min "
              f"{_fmt(min((c for c in r['coherence'] if c is not None), default=None), '.6f')}"]
        if r["difference"] is not None:
            L.append(f"- against the discrete-time {'closed ' if r['loop'] == 'command' else ''}"
                     "loop: max "
                     f"{max(abs(x) for x in r['difference']['db']):.3g} dB, "
                     f"{max(abs(x) for x in r['difference']['deg']):.3g} deg over the lines")
        fit = r.get("fit")
        L.append("")
        if fit is not None:
            L += [f"Fitted model (order {fit['order']}, discrete, dt = {fit['dt']:g} s, "
                  f"weight `{fit['weight']}`): fit error RMS {fit['rms_error_db']:.3g} dB, "
                  f"max {fit['max_error_db']:.3g} dB / {fit['max_error_deg']:.3g} deg; "
                  f"{'stable' if fit['stable'] else 'UNSTABLE'}"
                  + (f" ({fit['reflected']} pole(s) reflected)" if fit["reflected"] else "")
                  + ".", ""] + _fit_table(r, fit, sine)
            L += ["", "Model order report (fit error against order):", "",
                  "| order | RMS [dB] | max [dB] | max [deg] | stable |",
                  "|---|---|---|---|---|"]
            for o in fit["order_report"]:
                L.append(f"| {o['order']} | {o['rms_error_db']:.3g} | {o['max_error_db']:.3g} "
                         f"| {o['max_error_deg']:.3g} | {o['stable']} |")
            L.append("")
    L += [f"![broadband]({fig})", ""]
    return L


def write_broadband(out: str | Path, results: dict, records: list, note: str,
                    sine: dict | None = None) -> None:
    """Publish ``results.json``, ``README.md`` and ``sweep.png`` into ``out`` atomically.

    Parameters
    ----------
    out : str or pathlib.Path
        Output folder.
    results : dict
        The ``results.json`` content.
    records : list of dict
        Broadband records.
    note : str
        What was run.
    sine : dict, optional
        A sine-stream record drawn and tabled beside them.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..fs import output_folder
    from .figures import save_figure
    with output_folder(out, "sweep") as tmp:
        fig = broadband_figure(records, sine, "broadband estimate, discrete-time loop, fit")
        save_figure(fig, tmp / "sweep.png", dpi=100)
        plt.close(fig)
        (tmp / "README.md").write_text(
            "\n".join(broadband_lines(records, "sweep.png", note, sine)) + "\n",
            encoding="utf-8")
        (tmp / "results.json").write_text(json.dumps(results, indent=1, allow_nan=False),
                                          encoding="utf-8")


def comparison_figure(bb: dict, validation: dict | None) -> Figure:
    """One Bode figure of both pid loops: the discrete-time loop (line), the multisine
    estimate (dots), the fitted model (dashed) and the sine stream (squares).

    Parameters
    ----------
    bb : dict
        :func:`hasctl.analysis.broadband.broadband_comparison`.
    validation : dict, optional
        The sine-stream validation records per loop.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from .._plotting import legend_outside
    fig, ax = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    for j, loop in enumerate(("sha", "ema")):
        r = bb[loop]
        w = np.asarray(r["frequency_rad_s"])
        ax[0, j].semilogx(w, r["linear"]["magnitude_db"], "-", color="k", lw=1,
                          label="discrete-time loop")
        ax[1, j].semilogx(w, r["linear"]["phase_deg"], "-", color="k", lw=1)
        ax[0, j].semilogx(w, r["estimate"]["magnitude_db"], "o", color="C0", ms=3,
                          label=f"multisine, one run of {r['simulated_time_s']:.3g} s")
        ax[1, j].semilogx(w, r["estimate"]["phase_deg"], "o", color="C0", ms=3)
        f = r["fit"]
        ax[0, j].semilogx(w, f["response"]["magnitude_db"], "--", color="C3", lw=1.2,
                          label="fitted model (order in the title)")
        ax[1, j].semilogx(w, f["response"]["phase_deg"], "--", color="C3", lw=1.2)
        if validation is not None and loop in validation:
            v = validation[loop]
            wv = np.asarray(v["frequency_rad_s"])
            ax[0, j].semilogx(wv, v["estimate"]["magnitude_db"], "s", mfc="none",
                              color="C2", ms=6, label="sine stream")
            ax[1, j].semilogx(wv, _on_branch(wv, v["estimate"]["phase_deg"], r), "s",
                              mfc="none", color="C2", ms=6)
        ax[0, j].set_title(f"{loop} loop broken at {'u_sv' if loop == 'sha' else 'u_m'}; "
                           f"fit order {f['order']}")
        ax[1, j].set_xlabel("frequency omega [rad/s]")
    ax[0, 0].set_ylabel("|L| [dB]")
    ax[1, 0].set_ylabel("angle L [deg]")
    for a in ax.flat:
        a.grid(True, which="both", alpha=0.3)
    legend_outside(ax[0, 1], fontsize=7)
    fig.tight_layout()
    return fig


def comparison_lines(bb: dict, validation: dict | None, fig: str, quick: bool = False
                     ) -> list:
    """Markdown of the frequency report's section 'Broadband estimate and fitted model'.

    Parameters
    ----------
    bb : dict
        :func:`hasctl.analysis.broadband.broadband_comparison`.
    validation : dict, optional
        The sine-stream validation records per loop (their grid margins).
    fig : str
        Figure file name.
    quick : bool
        The report's quick mode (the order search stopped early).

    Returns
    -------
    list of str
    """
    L = ["## Broadband estimate and fitted model", "",
         "Each pid loop estimated by ONE multisine run at its break point (Schroeder phases, "
         "crest factor lowered by clipping, lines on the FFT grid of one period of 2 pi s; "
         "2 settling + 3 analysed periods; `L = sum Y_p / sum U_p` per line), then fitted by "
         "vector fitting in discrete time (dt = 1e-4 s, through the bilinear map; stable by "
         "construction) at the smallest order whose fit error is below 0.01 dB RMS "
         "(docs/frequency_response.md, 'Broadband estimation' and 'Fitted model').", ""]
    for loop in ("sha", "ema"):
        r, f = bb[loop], bb[loop]["fit"]
        L += [f"- {loop}: {r['signal']['description']}; one run of "
              f"{r['simulated_time_s']:.4g} simulated s (the default sine stream: "
              f"{bb['sine_stream_simulated_time_s']:.4g} s); against the discrete-time loop "
              f"max {max(abs(x) for x in r['difference']['db']):.2g} dB, "
              f"{max(abs(x) for x in r['difference']['deg']):.2g} deg; fit order "
              f"{f['order']}: error {f['rms_error_db']:.2g} dB RMS, max "
              f"{f['max_error_db']:.2g} dB / {f['max_error_deg']:.2g} deg, "
              f"{'stable' if f['stable'] else 'UNSTABLE'}."]
        ns = r.get("noise_study")
        if ns is not None:
            rows = ns["rows"]
            three = rows[2] if len(rows) > 2 else rows[-1]
            L.append(f"- {loop} with the typical sensors ({ns['noise']}): after "
                     f"{three['periods']} periods min coherence "
                     f"{_fmt(three['min_coherence'], '.3f')}, max error "
                     f"{three['max_error_db']:.2g} dB against the noiseless estimate; within "
                     f"{ns['tolerance_db']:g} dB on every line in {ns['band_rad_s'][0]:g}-"
                     f"{ns['band_rad_s'][1]:g} rad/s from "
                     + ("no prefix tried" if ns["periods"] is None
                        else f"{ns['periods']} analysed period(s) on")
                     + f" (of {len(rows)} tried).")
    L += ["", "| loop | source | GM [dB] | PM [deg] | gain crossover [rad/s] | "
          "phase crossover [rad/s] | Ms [-] |", "|---|---|---|---|---|---|---|"]
    for loop in ("sha", "ema"):
        r, f = bb[loop], bb[loop]["fit"]
        rows = [("discrete-time analysis", f["margins"]["discrete"]),
                (f"fitted model (order {f['order']})", f["margins"]["fit"]),
                ("multisine estimate (its lines)", r["margins"]["estimate"])]
        if validation is not None and loop in validation:
            v = validation[loop]
            rows.append((f"sine stream (its {len(v['frequency_rad_s'])}-point grid)",
                         v["margins"]["estimate"]))
        for name, m in rows:
            L.append(f"| {loop} " + _margin_row(name, m))
    L += ["", "Margins read off a grid (the estimates) are interpolated between points (a "
          "coarse grid misreads them: the sine stream's validation grid is 12 points, 4 in "
          "quick mode); the fitted model is evaluated on the dense grid of the discrete-time "
          "analysis.", "",
          "Model order (fit error RMS [dB] against the order, loop weighting"
          + ("; quick mode stops at the first order under the target" if quick else "")
          + "):", ""]
    orders = sorted({o["order"] for loop in ("sha", "ema")
                     for o in bb[loop]["fit"]["order_report"]})
    L += ["| order | " + " | ".join(str(n) for n in orders) + " |",
          "|---|" + "---|" * len(orders)]
    for loop in ("sha", "ema"):
        rms = {o["order"]: f"{o['rms_error_db']:.2g}" for o in bb[loop]["fit"]["order_report"]}
        L.append(f"| {loop} | " + " | ".join(rms.get(n, "-") for n in orders) + " |")
    L += ["", f"![broadband and fit]({fig})", ""]
    return L
