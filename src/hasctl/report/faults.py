"""Renderer of the fault section: ``faults.md`` and one figure per fault.

:func:`render_fault_report` writes a computed :class:`~hasctl.study.faults.FaultStudy`
into a folder it is given; it computes nothing. Every statement in the text is read from
the study's numbers.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..output import fmt as _fmt
from ..output import save_figure
from ..study.faults import STRATEGIES, steady_fight_reduction, strategy_summary

if TYPE_CHECKING:
    from ..study.faults import FaultStudy

__all__ = ["render_fault_report", "fault_lines", "fault_table", "FAULT_COLUMNS"]

FAULT_COLUMNS = (("fault_transient_deviation_mrad", "deviation [mrad]", ".2f"),
                 ("fault_force_fight_peak_kN", "fight peak [kN]", ".2f"),
                 ("steady_force_fight_kN", "steady fight [kN]", ".2f"),
                 ("fault_detection_time_s", "detected after [s]", ".4f"),
                 ("fault_recovery_time_s", "recovered after [s]", ".3f"),
                 ("sha_force_peak_kN", "SHA peak [kN]", ".2f"),
                 ("ema_force_peak_kN", "EMA peak [kN]", ".2f"))
"""(metric, column title, format) of the per-fault table."""

_COLOURS = {"pid": "tab:blue", "classical": "tab:orange", "intelligent": "tab:green"}


def _action(ev: dict) -> str:
    if not ev["monitored"]:
        return "off"
    if ev["detection_time_s"] is None:
        return "no trip"
    text = f"{ev['detected_by']}"
    if ev["passivated"] is not None:
        how = "isolated" if ev["isolated"] else "not isolated: primary lane kept"
        text += f"; {ev['passivated'].upper()} passivated ({how})"
    else:
        text += "; detected, no action"
    return text


def fault_table(kind: str, rows: dict) -> list[str]:
    """Markdown table of one fault: strategy x monitored/unmonitored (the study's rows).

    Parameters
    ----------
    kind : str
        Fault kind.
    rows : dict
        ``{strategy: {"monitored" | "unmonitored": row}}`` of the study's table.

    Returns
    -------
    list of str
    """
    head = "| strategy | monitors | " + " | ".join(t for _k, t, _f in FAULT_COLUMNS) + \
        " | monitor action |"
    lines = [head, "|" + "---|" * (len(FAULT_COLUMNS) + 3)]
    for s in STRATEGIES:
        for case in ("monitored", "unmonitored"):
            r = rows[s][case]
            if r["status"] != "ok":
                cells = ["-"] * len(FAULT_COLUMNS)
                act = f"{r['status']}: {r['error']}"
            else:
                cells = [_fmt(r[k], f) for k, _t, f in FAULT_COLUMNS]
                act = _action(r["events"])
            lines.append(f"| {s} | {'on' if case == 'monitored' else 'off'} | "
                         + " | ".join(cells) + f" | {act} |")
    return lines


def fault_lines(study: FaultStudy, figs: dict, small: FaultStudy | None = None) -> list[str]:
    """The text of ``faults.md``.

    Parameters
    ----------
    study : FaultStudy
        The computed study.
    figs : dict
        Fault kind -> figure file name.
    small : FaultStudy, optional
        The added small-offset study.

    Returns
    -------
    list of str
    """
    p = study.protocol
    first = next(iter(study.table.values()))
    stall = next((r for s in first.values() for r in s.values() if r["status"] == "ok"), None)
    L = ["# Faults, monitoring and reconfiguration", "",
         "Every fault of docs/model.md ('Faults') on the `dynamic` scenario (30 mrad, 1 Hz "
         f"sine, 3.5 kN jerk load at 2.5 s), onset at {p['onset_s']:g} s, orifice valve law "
         "(plant and design model), each strategy with the fault monitors on and off "
         "(docs/model.md, 'Monitoring and reconfiguration'). Sizes: offset "
         f"{p['sizes']['offset_m'] * 1e3:g} mm, drift {p['sizes']['drift_m_per_s'] * 1e3:g} "
         f"mm/s, valve null offset {p['sizes']['valve_offset_A']:g} A. Metrics against the "
         "healthy twin of the same run; times are delays from the onset; `F_fight = F_s - "
         "F_m` (after the EMA is declutched, `F_m = 0`: the SHA's own force).", ""]
    if p.get("quick"):
        L += ["*Quick mode: 2-s runs without the load; numbers are not the report's.*", ""]
    if stall is not None:
        L += [f"Stall forces: SHA {stall['sha_stall_force_kN']:.1f} kN (`A_j (p_s - p_r)`), "
              f"EMA {stall['ema_stall_force_kN']:.1f} kN (`k_t N_force i_max`).", ""]
    m = p["monitor"]
    L += ["Monitor settings: force fight "
          f"{m['force_fight_N'] * 1e-3:g} kN for {m['force_fight_time_s'] * 1e3:g} ms, lane "
          f"discrepancy {m['discrepancy_m'] * 1e3:g} mm for {m['discrepancy_time_s'] * 1e3:g}"
          f" ms, per-lane residual {m['lane_m'] * 1e3:g} mm for {m['lane_time_s'] * 1e3:g} ms, "
          f"confirmation window {m['confirm_time_s'] * 1e3:g} ms.", ""]
    L += ["## What the results mean", ""]
    L += _meaning(study)
    if small is not None:
        off = small.protocol["sizes"]["offset_m"] * 1e3
        L += ["", f"Small offset ({off:g} mm; added after the first study showed every "
              "strategy's 0.5 mm fight limited by the SHA's valve current: the valve at its "
              "0.2 A limit against the leakage):", ""]
        L += _reduction_lines(small)
    for kind, rows in study.table.items():
        L += ["", f"## {kind}", ""]
        L += fault_table(kind, rows)
        if kind in figs:
            L += ["", f"![{kind}]({figs[kind]})"]
    if small is not None:
        for kind, rows in small.table.items():
            L += ["", f"## {kind}, {small.protocol['sizes']['offset_m'] * 1e3:g} mm", ""]
            L += fault_table(kind, rows)
    return L


def _reduction_lines(study) -> list[str]:
    out = []
    red = steady_fight_reduction(study)
    for kind, row in red.items():
        if row["reduced"] is None:
            out.append(f"- {kind}: a steady fight could not be compared (a run failed).")
            continue
        verb = "reduces" if row["reduced"] else "does not reduce"
        out.append(
            f"- {kind}, unmonitored: steady force fight pid {row['pid']:.2f} kN, classical "
            f"{row['classical']:.2f} kN, intelligent {row['intelligent']:.2f} kN "
            f"({row['change_percent']:+.2f} % against classical) - the force loop {verb} "
            "the fight a position-sensor offset causes (intelligent against classical, the "
            "same trajectory and feed-forward without the force loop; 'reduces' means by "
            "more than 1 %).")
    return out


def _summary_table(study) -> list[str]:
    summ = strategy_summary(study)
    L = ["| strategy | monitors | runs | deviation median / max [mrad] | "
         "fight peak median / max [kN] |", "|---|---|---|---|---|"]
    for s in STRATEGIES:
        for case in ("monitored", "unmonitored"):
            r = summ[s][case]
            L.append(f"| {s} | {'on' if case == 'monitored' else 'off'} | {r['n']} | "
                     f"{_fmt(r['deviation_median_mrad'], '.2f')} / "
                     f"{_fmt(r['deviation_max_mrad'], '.2f')} | "
                     f"{_fmt(r['fight_peak_median_kN'], '.2f')} / "
                     f"{_fmt(r['fight_peak_max_kN'], '.2f')} |")
    return L


def _meaning(study) -> list[str]:
    out = _reduction_lines(study)
    n_det = n_iso = n_ok = n_fail = 0
    undetected = set()
    for kind, rows in study.table.items():
        for s in STRATEGIES:
            r = rows[s]["monitored"]
            if r["status"] != "ok":
                n_fail += 1
                continue
            n_ok += 1
            ev = r["events"]
            if ev["detection_time_s"] is not None:
                n_det += 1
                n_iso += bool(ev["isolated"])
            else:
                undetected.add(kind)
    out.append(f"- Monitored runs: {n_ok} completed, {n_fail} left the divergence envelope; "
               f"{n_det} detected, {n_iso} of them isolated to a lane by a lane monitor.")
    if undetected:
        out.append("- Not detected by any monitor in at least one strategy: "
                   + ", ".join(sorted(undetected)) + ".")
    div = sorted({k for k, rows in study.table.items() for s in STRATEGIES
                  if rows[s]["unmonitored"]["status"] != "ok"})
    if div:
        out.append("- Unmonitored runs that left the divergence envelope: " + ", ".join(div)
                   + ".")
    summ = strategy_summary(study)
    for s in STRATEGIES:
        on, off = summ[s]["monitored"], summ[s]["unmonitored"]
        if on["n"] and off["n"]:
            out.append(
                f"- {s}: the monitors change the median force-fight peak over the faults from "
                f"{off['fight_peak_median_kN']:.2f} to {on['fight_peak_median_kN']:.2f} kN and "
                f"the median surface deviation from {off['deviation_median_mrad']:.2f} to "
                f"{on['deviation_median_mrad']:.2f} mrad (after a reconfiguration one lane "
                "on its solo gains follows the 1 Hz sine; the healthy pair is the reference).")
    out += ["", "Over all faults (the runs that completed):", ""] + _summary_table(study)
    return out


def _figure(kind: str, ser: dict, rows: dict):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    labels = (("theta_c", "theta_c [mrad]"), ("F_fight", "F_fight [kN]"),
              ("F_s", "F_s [kN]"), ("F_m", "F_m [kN]"))
    for s in STRATEGIES:
        c = _COLOURS[s]
        for case, style in (("monitored", "-"), ("unmonitored", "--")):
            if case not in ser[s]:
                continue
            d = ser[s][case]
            for ax, (key, _lab) in zip(axes, labels, strict=True):
                ax.plot(d["t"], d[key], style, color=c, lw=1.0,
                        label=f"{s}, monitors {'on' if case == 'monitored' else 'off'}")
            ev = rows[s][case].get("events", {})
            if ev.get("action_time_s") is not None:
                for ax in axes:
                    ax.axvline(ev["action_time_s"], color=c, lw=0.8, ls=":")
    for s in STRATEGIES:
        if "healthy" in ser[s]:
            axes[0].plot(ser[s]["healthy"]["t"], ser[s]["healthy"]["theta_c"], color="0.6",
                         lw=0.8, label=f"{s}, healthy")
            break
    for ax, (_key, lab) in zip(axes, labels, strict=True):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]  (dotted: reconfiguration)")
    # one legend for the figure, under the axes (it covers no curve); the first axes hold
    # every label, the healthy reference too
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", ncol=3, fontsize=7)
    fig.suptitle(f"{kind}: surface, force fight, actuator forces")
    # fixed margins (what tight_layout found for these labels): its extra layout draw
    # was a third of the fault figures' time
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.12, top=0.95, hspace=0.12)
    return fig


def render_fault_report(study: FaultStudy, folder: str | Path, small: FaultStudy | None = None
                       ) -> dict:
    """Write ``faults.md`` and ``fault_<kind>.png`` into ``folder``.

    Parameters
    ----------
    study : FaultStudy
        :func:`hasctl.study.faults.run_fault_study`.
    folder : str or pathlib.Path
        Existing folder.
    small : FaultStudy, optional
        The added small-offset study (tables only).

    Returns
    -------
    dict
        Fault kind -> figure file name.
    """
    import matplotlib
    matplotlib.use("Agg")
    tmp = Path(folder)
    figs = {kind: save_figure(_figure(kind, ser, study.table[kind]), tmp / f"fault_{kind}.png")
            for kind, ser in study.series.items()}
    (tmp / "faults.md").write_text("\n".join(fault_lines(study, figs, small)) + "\n",
                                   encoding="utf-8")
    return figs
