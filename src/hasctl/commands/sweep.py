"""``hasctl sweep``: sine-stream frequency-response estimate of the nonlinear loop.

``--loop sha|ema`` breaks the loop at the SHA's valve current or the EMA's motor voltage
(the other loop closed) and estimates ``L = -C_1/U_1``; ``--closed`` estimates the command
response ``theta_c / theta_ref`` of a whole strategy. ``--amplitude`` (or a list,
``--amplitudes``) is in the injected signal's unit: [A] for ``sha``, [V] for ``ema``,
[mrad] for ``--closed``. The linear prediction beside each estimate is the discrete-time
loop as implemented, for a fixed-gain strategy (a broken loop of ``pid`` or ``classical``,
the force loops of a fixed-gain strategy included; the command response of ``pid``); a
scheduled strategy has none (its estimate is amplitude-dependent by
nature). Each frequency is one run through :func:`~hasctl.simulation.simulate_many`: the
local pool (``--workers``) or a Dask cluster (``--dask ADDRESS``, ``--dask-local N``;
the same numbers). Writes ``DIR/results.json``, ``DIR/README.md``, ``DIR/sweep.png`` atomically.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import add_dask_options, add_params_option, check_dask_options, params_from_args

if TYPE_CHECKING:
    import argparse

__all__: list[str] = []   # the protocol register/prepare/run: hasctl.commands

_COMMAND_AMPLITUDE = 1.0
"""Default command amplitude of ``--closed`` [mrad]; the loop breaks default to the
validation's small amplitudes (:data:`hasctl.analysis.sweep.VALIDATION_AMPLITUDE`)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``sweep`` subcommand."""
    p = sub.add_parser(
        "sweep", help="sine-stream frequency-response estimate of the nonlinear loop",
        description="Inject a sine at a break point of the nonlinear sampled-data loop, "
                    "frequency by frequency, and estimate the loop (or the command "
                    "response) from the first harmonics; compare with the discrete-time "
                    "linear loop.")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--loop", choices=("sha", "ema"), default=None,
                   help="break point: SHA valve current or EMA motor voltage (default sha)")
    g.add_argument("--closed", action="store_true",
                   help="command response theta_c/theta_ref of the whole strategy")
    a = p.add_mutually_exclusive_group()
    a.add_argument("--amplitude", type=float, default=None, metavar="A",
                   help="injected amplitude: A (sha), V (ema), mrad (--closed); default "
                        "0.005 A, 0.5 V, 1 mrad")
    a.add_argument("--amplitudes", default=None, metavar="A1,A2,...",
                   help="several amplitudes (amplitude dependence)")
    p.add_argument("--strategy", default="pid", metavar="NAME",
                   help="strategy (default pid, the stored tuned gains)")
    p.add_argument("--frequencies", default=None, metavar="F1,F2,...",
                   help="frequencies [Hz] (each snapped to whole samples per period); "
                        "default a log grid 0.1 Hz .. 0.2 x Nyquist")
    p.add_argument("--points", type=int, default=16, metavar="N",
                   help="points of the default grid (default 16)")
    p.add_argument("--workers", type=int, default=2, metavar="N",
                   help="local worker processes (default 2; 1 = serial)")
    add_dask_options(p, "the frequencies (one run each)")
    from ._broadband import add_options
    add_options(p)
    p.add_argument("--out", default="sweep", metavar="DIR", help="output folder")
    add_params_option(p)
    p.set_defaults(func=run, prepare=prepare)


def _amplitude_text(loop: str, a: float) -> str:
    """An injected amplitude in the unit of ``--amplitude``: [A] (sha), [V] (ema), [mrad]
    (the command response, ``a`` in [rad])."""
    if loop == "command":
        return f"{a * 1e3:g} mrad"
    return f"{a:g} {'A' if loop == 'sha' else 'V'}"


def _floats(text: str, flag: str, unit: str) -> list:
    from ..errors import ParameterError, check_real
    out = []
    for part in text.split(","):
        try:
            v = float(part)
        except ValueError:
            raise ParameterError(f"{flag} = {part!r} is not a number [{unit}]; allowed a "
                                 "comma-separated list of positive numbers") from None
        out.append(check_real(flag, v, unit, low=0.0))
    return out


def prepare(args: argparse.Namespace) -> tuple:
    """Check every input of ``hasctl sweep`` before any work. Returns ``(loop,
    amplitudes, strategy, frequencies [Hz] or None, params, workers)``; amplitudes in
    the injected unit ([A], [V], or [rad] for the command response)."""
    from ..controllers.strategies import get_strategy
    from ..errors import ParameterError, check_real
    from ..fs import check_folder_target
    from ..simulation.workers import local_workers
    loop = "command" if args.closed else (args.loop or "sha")
    unit = {"sha": "A", "ema": "V", "command": "mrad"}[loop]
    if args.amplitudes is not None:
        amps = _floats(args.amplitudes, "--amplitudes", unit)
    elif args.amplitude is not None:
        amps = [check_real("--amplitude", args.amplitude, unit, low=0.0)]
    else:
        from ..analysis.sweep import VALIDATION_AMPLITUDE
        amps = [_COMMAND_AMPLITUDE if loop == "command" else VALIDATION_AMPLITUDE[loop]]
    from ._broadband import check_options, default_peak
    check_options(args, loop)
    if args.signal != "sine" and args.amplitude is None and args.amplitudes is None:
        amps = [default_peak(loop)]
    if loop == "command":
        amps = [a * 1e-3 for a in amps]             # mrad -> rad
    strategy = get_strategy(args.strategy)
    freqs = None
    if args.frequencies is not None:
        freqs = _floats(args.frequencies, "--frequencies", "Hz")
        for f in freqs:
            if f >= 5000.0:
                raise ParameterError(f"--frequencies = {f:g} Hz is at or above the Nyquist "
                                     "frequency 5000 Hz of the 10 kHz loop; allowed < 5000 Hz")
    if isinstance(args.points, bool) or not 2 <= args.points <= 200:
        raise ParameterError(f"--points = {args.points} is not allowed; allowed an integer "
                             "in [2, 200]")
    check_folder_target(args.out)
    check_dask_options(args)
    return loop, amps, strategy, freqs, params_from_args(args), \
        local_workers(args.workers, "--workers")


def _record(loop, sw, strategy, params) -> dict:
    """The sweep's record with its discrete-time linear prediction where one exists."""
    from ..analysis.sweep import command_response_linear, strategy_loop_response, sweep_record
    pure_pid = not (strategy.fuzzy or strategy.force_loop or strategy.trajectory
                    or strategy.feedforward)
    lin = None
    if loop == "command" and pure_pid:
        lin = command_response_linear(sw.omega, strategy.gains, params, dt=1e-4)
    elif loop != "command" and not strategy.fuzzy:
        lin = strategy_loop_response(loop, sw.omega, strategy, params, dt=1e-4)
    return sweep_record(sw, lin)


def run(args: argparse.Namespace) -> int:
    """Run ``hasctl sweep``."""
    from ..analysis.sweep import AVERAGE_PERIODS, SETTLE_TIME_S, frequency_grid, sine_stream
    from ..report.sweep import write_sweep
    loop, amps, strategy, freqs, params, workers = prepare(args)
    if args.signal != "sine":
        from ._broadband import run_broadband
        return run_broadband(args, loop, amps, strategy, params)
    if freqs is None:
        freqs = frequency_grid(10_000.0, args.points)
    records = []
    executor, close, where_run = None, (lambda: None), f"{workers} workers"
    if args.dask is not None or args.dask_local is not None:
        from ..simulation.cluster import dask_client
        sine_stream(loop, amps[0], [freqs[-1]], strategy, params,   # warm the cache
                    progress=False)
        client, close = dask_client(args.dask, args.dask_local)
        executor, where_run = client.get_executor(pure=False), "Dask"
    try:
        for a in amps:
            print(f"sweep {loop}, amplitude {_amplitude_text(loop, a)}, {len(freqs)} "
                  f"frequencies ({freqs[0]:.4g}-{freqs[-1]:.4g} Hz), {where_run}")
            sw = sine_stream(loop, a, freqs, strategy, params, workers=workers,
                             executor=executor)
            records.append(_record(loop, sw, strategy, params))
            if args.fit is not None:
                from ._broadband import add_fit
                add_fit(records[-1], loop, args.fit, strategy, params)
    finally:
        close()
    where = {"sha": "the SHA's valve current u_sv (other loop closed)",
             "ema": "the EMA's motor voltage u_m (other loop closed)",
             "command": "the pilot command theta_ref (closed loop)"}[loop]
    signals = ("controller output c and c + d at the break point: L = -C_1/U_1"
               if loop != "command" else "theta_c and theta_ref: T = Theta_c1/Theta_ref1")
    note = (f"Strategy `{strategy.name}`; break point: {where}; signals: {signals}. "
            f"Settling: max(3 periods, {SETTLE_TIME_S:g} s); {AVERAGE_PERIODS} periods "
            "analysed (first harmonic over whole periods). Linear prediction: "
            + ("the discrete-time loop as implemented." if records[0]["linear"] is not None
               else "none (a scheduled or feed-forward strategy: the estimate is "
                    "amplitude-dependent by nature)."))
    key = {"sha": "sha", "ema": "ema", "command": "closed"}[loop]
    results = {"strategy": strategy.name, "note": note,
               key: {f"{r['amplitude']:g}": r for r in records}}
    write_sweep(args.out, results, records, note)
    for r in records:
        if r["difference"] is not None:
            print(f"  amplitude {_amplitude_text(loop, r['amplitude'])}: max |estimate - "
                  "linear| "
                  f"{max(abs(x) for x in r['difference']['db']):.3g} dB, "
                  f"{max(abs(x) for x in r['difference']['deg']):.3g} deg")
    print(f"wrote {args.out}/results.json, README.md, sweep.png")
    return 0
