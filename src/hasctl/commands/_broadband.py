"""``hasctl sweep --signal multisine|chirp|prbs`` and ``--fit``: the broadband side of
the sweep command (its options, their checks and the run), kept apart from the
sine stream's module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import argparse

    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters

__all__ = ["add_options", "check_options", "run_broadband", "add_fit", "default_peak"]


def default_peak(loop: str) -> float:
    """Default broadband peak in the unit of ``--amplitude``: [A] (sha), [V] (ema), [mrad]
    (``--closed``).

    Parameters
    ----------
    loop : {"sha", "ema", "command"}
        Injection point.

    Returns
    -------
    float
    """
    if loop == "command":
        from ..analysis.broadband_closed import DEFAULT_COMMAND_PEAK
        return DEFAULT_COMMAND_PEAK * 1e3
    from ..analysis.broadband import DEFAULT_PEAK
    return DEFAULT_PEAK[loop]


def add_options(p: argparse.ArgumentParser) -> None:
    """The broadband options of ``hasctl sweep``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sweep parser.
    """
    p.add_argument("--signal", choices=("sine", "multisine", "chirp", "prbs"),
                   default="sine",
                   help="excitation: sine stream (default, one run per frequency) or one "
                        "periodic broadband run (at a loop break or, with --closed, as "
                        "the command); broadband --amplitude is the peak (default 0.05 A, "
                        "5 V, 1 mrad)")
    p.add_argument("--periods", type=int, default=None, metavar="P",
                   help="broadband: analysed periods after 2 settling ones (default 3)")
    p.add_argument("--noise", choices=("ideal", "typical"), default="ideal",
                   help="broadband: sensor model (typical: LVDT/load-cell noise and "
                        "16-bit quantisation)")
    p.add_argument("--fit", type=int, default=None, metavar="ORDER",
                   help="fit a discrete-time model of ORDER poles to the estimate "
                        "(vector fitting) and compare its margins (--closed: bandwidth and "
                        "peak) with the discrete loop")
    p.add_argument("--compare-sine", action="store_true",
                   help="broadband: run the default sine stream too (its margins and "
                        "points in the table and the figure)")


def check_options(args: argparse.Namespace, loop: str) -> None:
    """Refuse broadband options that do not fit the rest, in one line each.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    loop : str
        ``"sha"``, ``"ema"`` or ``"command"``.
    """
    from ..analysis.fit import MAX_ORDER
    from ..errors import ParameterError
    if args.fit is not None and not 1 <= args.fit <= MAX_ORDER:
        raise ParameterError(f"--fit = {args.fit} poles is not allowed; allowed an integer "
                             f"in [1, {MAX_ORDER}]")
    if args.periods is not None and not 2 <= args.periods <= 1000:
        raise ParameterError(f"--periods = {args.periods} is not allowed; allowed an integer "
                             "in [2, 1000] (coherence needs two periods)")
    if args.signal == "sine":
        for flag, on in (("--periods", args.periods is not None),
                         ("--noise", args.noise != "ideal"),
                         ("--compare-sine", args.compare_sine)):
            if on:
                raise ParameterError(f"{flag} applies to a broadband signal; allowed with "
                                     "--signal multisine|chirp|prbs")


def add_fit(record: dict, loop: str, order: int, strategy: Strategy,
            params: HASParameters) -> None:
    """Add the ``fit`` entry (:func:`hasctl.analysis.fit.loop_fit_record`) to a record.

    Parameters
    ----------
    record : dict
        A sweep or broadband record (``frequency_rad_s``, ``estimate``).
    loop : {"sha", "ema", "command"}
        Break point, or the command response (the fit's bandwidth and peak against the
        discrete closed loop, :func:`hasctl.analysis.broadband_closed.command_fit_record`).
    order : int
        Fit order [-].
    strategy : Strategy
        The simulated strategy.
    params : HASParameters
        Plant (SI).
    """
    import numpy as np

    from ..analysis.fit import loop_fit_record
    w = np.asarray(record["frequency_rad_s"])
    e = record["estimate"]
    L = 10 ** (np.asarray(e["magnitude_db"]) / 20) * np.exp(1j * np.radians(e["phase_deg"]))
    if loop == "command":
        from ..analysis.broadband_closed import command_fit_record
        record["fit"] = command_fit_record(w, L, order, strategy, params)
    else:
        record["fit"] = loop_fit_record(loop, w, L, order, strategy, params)


def _estimate(loop, a, exc, strategy, params, sensors, periods):
    """One broadband run and its record (loop break or command response)."""
    if loop == "command":
        from ..analysis.broadband_closed import broadband_command, command_record, has_prediction
        from ..analysis.sweep import command_response_linear
        est = broadband_command(a, exc, strategy, params, sensors=sensors, periods=periods)
        lin = (command_response_linear(est.omega, strategy.gains, params, dt=1e-4)
               if has_prediction(strategy) else None)
        return est, command_record(est, lin)
    from ..analysis.broadband import broadband, broadband_record
    from ..analysis.sweep import strategy_loop_response
    est = broadband(loop, a, exc, strategy, params, sensors=sensors, periods=periods)
    lin = (None if strategy.fuzzy else
           strategy_loop_response(loop, est.omega, strategy, params, dt=1e-4))
    return est, broadband_record(est, lin)


def _sine_record(loop, strategy, params, points, workers) -> dict:
    """The default sine stream beside a broadband run (``--compare-sine``), at the
    validation's small amplitude (the command response: 1 mrad)."""
    from ..analysis.broadband_closed import DEFAULT_COMMAND_PEAK, has_prediction
    from ..analysis.sweep import (
        VALIDATION_AMPLITUDE,
        command_response_linear,
        frequency_grid,
        sine_stream,
        strategy_loop_response,
        sweep_record,
    )
    amp = DEFAULT_COMMAND_PEAK if loop == "command" else VALIDATION_AMPLITUDE[loop]
    sw = sine_stream(loop, amp, frequency_grid(10_000.0, points), strategy, params,
                     workers=workers)
    if loop == "command":
        lin = (command_response_linear(sw.omega, strategy.gains, params, dt=1e-4)
               if has_prediction(strategy) else None)
    else:
        lin = (None if strategy.fuzzy else
               strategy_loop_response(loop, sw.omega, strategy, params, dt=1e-4))
    return sweep_record(sw, lin)


def _print_fit(loop: str, f: dict) -> None:
    head = (f"    fit order {f['order']}: RMS error {f['rms_error_db']:.3g} dB "
            f"(max {f['max_error_db']:.3g} dB, {f['max_error_deg']:.3g} deg); ")
    if loop == "command":
        c, d = f["closed_loop"]["fit"], f["closed_loop_difference"]
        bw = c["bandwidth_3db_rad_s"]
        print(head + f"bandwidth {'n/a' if bw is None else format(bw, '.4g')} rad/s, peak "
              f"{c['peak_db']:.3f} dB at {c['peak_rad_s']:.4g} rad/s"
              + ("" if d is None or d["bandwidth_3db_rad_s"] is None else
                 f" (fit - discrete: {d['bandwidth_3db_rad_s']:+.3g} rad/s, "
                 f"{d['peak_db']:+.3f} dB)"))
        return
    d = f["margin_difference"]
    print(head + f"GM {f['margins']['fit']['gain_margin_db']:.3f} dB, PM "
          f"{f['margins']['fit']['phase_margin_deg']:.2f} deg"
          + ("" if d is None else
             f" (fit - discrete: {d['gain_margin_db']:+.3f} dB, "
             f"{d['phase_margin_deg']:+.2f} deg)"))


def run_broadband(args: argparse.Namespace, loop: str, amps: list, strategy: Strategy,
                  params: HASParameters) -> int:
    """Run ``hasctl sweep --signal multisine|chirp|prbs``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    loop : {"sha", "ema", "command"}
        Break point, or the command response (``--closed``).
    amps : list of float or None
        Peaks [A], [V] or [rad] (None: :func:`default_peak`).
    strategy : Strategy
        The simulated strategy.
    params : HASParameters
        Plant (SI).

    Returns
    -------
    int
        Exit status (0).
    """
    import numpy as np

    from ..analysis.broadband import DEFAULT_PERIODS, design_signal, sine_stream_seconds
    from ..analysis.sweep import frequency_grid
    from ..plant.sensor_model import SensorModel
    from ..report.broadband import write_broadband
    exc = design_signal(args.signal)
    periods = DEFAULT_PERIODS if args.periods is None else args.periods
    sensors = None if args.noise == "ideal" else SensorModel.typical()
    sine_s = sine_stream_seconds(frequency_grid(10_000.0, args.points))
    print(exc.describe())
    scale = 1e-3 if loop == "command" else 1.0
    records = []
    for a in amps or [default_peak(loop) * scale]:
        est, rec = _estimate(loop, a, exc, strategy, params, sensors, periods)
        rec["sine_stream_simulated_time_s"] = sine_s
        if args.fit is not None:
            add_fit(rec, loop, args.fit, strategy, params)
        records.append(rec)
        peak = f"{a * 1e3:g} mrad" if loop == "command" else f"{a:g}"
        print(f"  {loop}, peak {peak}: one run of {est.simulated_time_s:.4g} simulated s "
              f"(the default {args.points}-point sine stream: {sine_s:.4g} s, ratio "
              f"{est.simulated_time_s / sine_s:.3f}); min coherence "
              f"{min(c for c in rec['coherence'] if c is not None):.6f}; limited fraction "
              f"{rec['limited_fraction']:.3g}")
        if rec["difference"] is not None:
            band = (est.omega >= 1.0) & (est.omega <= 300.0)
            ddb = np.abs(rec["difference"]["db"])
            ddeg = np.abs(rec["difference"]["deg"])
            what = "discrete closed loop" if loop == "command" else "discrete loop"
            print(f"    max |estimate - {what}|: {ddb.max():.3g} dB, {ddeg.max():.3g} "
                  f"deg on every line; {ddb[band].max():.3g} dB, {ddeg[band].max():.3g} deg "
                  "in 1-300 rad/s")
        if args.fit is not None:
            _print_fit(loop, rec["fit"])
    sine = None
    if args.compare_sine:
        sine = _sine_record(loop, strategy, params, args.points, args.workers)
    where = {"sha": "break point u_sv [A] (other loop closed)",
             "ema": "break point u_m [V] (other loop closed)",
             "command": "the command theta_ref [rad] (closed loop; estimate T = "
                        "theta_c/theta_ref from x_c and x_r)"}[loop]
    signals = ("estimate T = sum_p Xc_p / sum_p Xr_p per excited line, coherence of x_r and "
               "x_c" if loop == "command" else
               "estimate L = sum_p Y_p / sum_p U_p per excited line (y = -c, u = c + d), "
               "coherence of u and y")
    note = (f"Strategy `{strategy.name}`; {where}; {exc.describe()}; "
            f"{records[0]['settle_periods']} settling + {periods} analysed periods in one run; "
            f"{signals} over the periods (docs/frequency_response.md, 'Broadband "
            "estimation').")
    key = "closed" if loop == "command" else loop
    results = {"strategy": strategy.name, "note": note, "signal": records[0]["signal"],
               key: {f"{r['amplitude']:g}": r for r in records}}
    if sine is not None:
        results["sine_stream"] = sine
    write_broadband(args.out, results, records, note, sine)
    print(f"wrote {args.out}/results.json, README.md, sweep.png")
    return 0
