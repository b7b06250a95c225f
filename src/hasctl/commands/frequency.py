"""``hasctl frequency``: the linear frequency-response report (margins, responses, sensitivity)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import add_params_option, gains_from_arg, params_from_args

if TYPE_CHECKING:
    import argparse

__all__: list[str] = []   # the protocol register/prepare/run: hasctl.commands


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``frequency`` subcommand."""
    p = sub.add_parser(
        "frequency", help="write the frequency-response report (margins, Bode, sensitivity)",
        description="Linear analyses of the PID position loops on the coupled plant: "
                    "loop-at-a-time stability margins, gang of four, closed-loop response, "
                    "feed-forward benefit, fuzzy gain envelope, parameter sensitivity. "
                    "Writes DIR/frequency_response.md, PNG figures and DIR/results.json "
                    "(atomically).")
    add_params_option(p)
    p.add_argument("--out", metavar="DIR", default="frequency_report",
                   help="output directory (default: ./frequency_report); its report files are "
                        "replaced when complete, other files kept")
    p.add_argument("--gains", metavar="NAME|FILE",
                   help="gain set: a name (pso-tuned, the default; pso-tuned-low, "
                        "pso-tuned-high, hand-tuned) or a TOML gain file ([sha], [ema] with "
                        "kp, ki, kd, omega_d)")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids and fewer envelope and sensitivity points (wall "
                        "time: the README's Speed table)")
    p.add_argument("--broadband", action="store_true",
                   help="add the noise study (typical sensors, 20 periods per loop) to the "
                        "report's broadband section (one multisine run per loop, its "
                        "fitted model's margins against the discrete analysis and the sine "
                        "stream: always there)")
    p.set_defaults(func=run, prepare=prepare)


def prepare(args: argparse.Namespace) -> tuple:
    """Check every input of ``hasctl frequency`` before any work. Returns ``(params,
    gains)``: the parameter set (SI) and the gain set [A/m, V/m, ...]."""
    from ..fs import check_folder_target
    check_folder_target(args.out)
    return params_from_args(args), gains_from_arg(args.gains)


def run(args: argparse.Namespace) -> int:
    """Execute ``hasctl frequency``. Writes the report with
    :func:`hasctl.report.frequency.write_frequency_report` and prints the gain and phase
    margins, peak sensitivity and requirement verdict of the SHA and EMA loops."""
    from ..report.frequency import write_frequency_report
    params, gains = prepare(args)
    print(f"gains: {gains.name} ({gains.source})")
    res = write_frequency_report(args.out, params, gains, quick=args.quick,
                                 broadband=args.broadband)
    for key in ("sha", "ema"):
        m = res["loops"][key]
        gm = "inf" if m["gain_margin_db"] is None else f"{m['gain_margin_db']:.2f} dB"
        pm = "inf" if m["phase_margin_deg"] is None else f"{m['phase_margin_deg']:.1f} deg"
        ok = res["requirements"]["checks"][key]["passed"]
        print(f"{key}: GM {gm}, PM {pm}, Ms {m['sensitivity_peak']:.3f} "
              f"-> {'PASS' if ok else 'FAIL'}")
        for w in m.get("realisation", {}).get("warnings", []):
            print(f"{key}: WARNING: {w}")
    print(f"report written to {args.out}/frequency_response.md "
          f"({res['meta']['runtime_s']:.1f} s)")
    return 0
