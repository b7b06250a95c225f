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

__all__ = ["add_options", "check_options", "run_broadband", "add_fit"]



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
                        "periodic broadband run; broadband --amplitude is the peak "
                        "(default 0.05 A, 5 V)")
    p.add_argument("--periods", type=int, default=None, metavar="P",
                   help="broadband: analysed periods after 2 settling ones (default 3)")
    p.add_argument("--noise", choices=("ideal", "typical"), default="ideal",
                   help="broadband: sensor model (typical: LVDT/load-cell noise and "
                        "16-bit quantisation)")
    p.add_argument("--fit", type=int, default=None, metavar="ORDER",
                   help="fit a discrete-time model of ORDER poles to the estimate "
                        "(vector fitting) and compare its margins with the discrete loop")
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
    if args.signal != "sine" and loop == "command":
        raise ParameterError(f"--signal {args.signal} with --closed is not available; "
                             "allowed: --signal sine for the command response, or a "
                             "broadband signal with --loop sha|ema")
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
        if args.fit is not None and loop == "command":
            raise ParameterError("--fit with --closed is not available; allowed --fit with "
                                 "--loop sha|ema")


def add_fit(record: dict, loop: str, order: int, strategy: Strategy,
            params: HASParameters) -> None:
    """Add the ``fit`` entry (:func:`hasctl.analysis.fit.loop_fit_record`) to a record.

    Parameters
    ----------
    record : dict
        A sweep or broadband record (``frequency_rad_s``, ``estimate``).
    loop : {"sha", "ema"}
        Break point.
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
    record["fit"] = loop_fit_record(loop, w, L, order, strategy, params)


def run_broadband(args: argparse.Namespace, loop: str, amps: list, strategy: Strategy,
                  params: HASParameters) -> int:
    """Run ``hasctl sweep --signal multisine|chirp|prbs``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    loop : {"sha", "ema"}
        Break point.
    amps : list of float or None
        Peaks [A] or [V] (None: :data:`DEFAULT_PEAK`).
    strategy : Strategy
        The simulated strategy.
    params : HASParameters
        Plant (SI).

    Returns
    -------
    int
        Exit status (0).
    """
    from ..analysis.broadband import (
        DEFAULT_PEAK,
        DEFAULT_PERIODS,
        broadband,
        broadband_record,
        design_signal,
        sine_stream_seconds,
    )
    from ..analysis.sweep import frequency_grid, strategy_loop_response
    from ..plant.sensor_model import SensorModel
    from ..report.broadband import write_broadband
    exc = design_signal(args.signal)
    periods = DEFAULT_PERIODS if args.periods is None else args.periods
    sensors = None if args.noise == "ideal" else SensorModel.typical()
    sine_s = sine_stream_seconds(frequency_grid(10_000.0, args.points))
    print(exc.describe())
    records = []
    for a in amps or [DEFAULT_PEAK[loop]]:
        est = broadband(loop, a, exc, strategy, params, sensors=sensors, periods=periods)
        lin = (None if strategy.fuzzy else
               strategy_loop_response(loop, est.omega, strategy, params, dt=1e-4))
        rec = broadband_record(est, lin)
        rec["sine_stream_simulated_time_s"] = sine_s
        if args.fit is not None:
            add_fit(rec, loop, args.fit, strategy, params)
        records.append(rec)
        print(f"  {loop}, peak {a:g}: one run of {est.simulated_time_s:.4g} simulated s "
              f"(the default {args.points}-point sine stream: {sine_s:.4g} s, ratio "
              f"{est.simulated_time_s / sine_s:.3f}); min coherence "
              f"{min(c for c in rec['coherence'] if c is not None):.6f}; limited fraction "
              f"{rec['limited_fraction']:.3g}")
        if rec["difference"] is not None:
            import numpy as np
            band = (est.omega >= 1.0) & (est.omega <= 300.0)
            ddb = np.abs(rec["difference"]["db"])
            ddeg = np.abs(rec["difference"]["deg"])
            print(f"    max |estimate - discrete loop|: {ddb.max():.3g} dB, {ddeg.max():.3g} "
                  f"deg on every line; {ddb[band].max():.3g} dB, {ddeg[band].max():.3g} deg "
                  "in 1-300 rad/s")
        if args.fit is not None:
            f = rec["fit"]
            d = f["margin_difference"]
            print(f"    fit order {f['order']}: RMS error {f['rms_error_db']:.3g} dB "
                  f"(max {f['max_error_db']:.3g} dB, {f['max_error_deg']:.3g} deg); "
                  f"GM {f['margins']['fit']['gain_margin_db']:.3f} dB, PM "
                  f"{f['margins']['fit']['phase_margin_deg']:.2f} deg"
                  + ("" if d is None else
                     f" (fit - discrete: {d['gain_margin_db']:+.3f} dB, "
                     f"{d['phase_margin_deg']:+.2f} deg)"))
    sine = None
    if args.compare_sine:
        from ..analysis.sweep import VALIDATION_AMPLITUDE, sine_stream, sweep_record
        sw = sine_stream(loop, VALIDATION_AMPLITUDE[loop], frequency_grid(10_000.0, args.points),
                         strategy, params, workers=args.workers)
        sine = sweep_record(sw, None if strategy.fuzzy else
                            strategy_loop_response(loop, sw.omega, strategy, params, dt=1e-4))
    note = (f"Strategy `{strategy.name}`; break point "
            f"{'u_sv [A]' if loop == 'sha' else 'u_m [V]'} (other loop closed); {exc.describe()}; "
            f"{records[0]['settle_periods']} settling + {periods} analysed periods in one run; "
            "estimate L = sum_p Y_p / sum_p U_p per excited line (y = -c, u = c + d), "
            "coherence of u and y over the periods (docs/frequency_response.md, 'Broadband "
            "estimation').")
    results = {"strategy": strategy.name, "note": note, "signal": records[0]["signal"],
               loop: {f"{r['amplitude']:g}": r for r in records}}
    if sine is not None:
        results["sine_stream"] = sine
    write_broadband(args.out, results, records, note, sine)
    print(f"wrote {args.out}/results.json, README.md, sweep.png")
    return 0
