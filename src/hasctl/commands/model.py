"""``hasctl model``: the parameter set and the linear model summary."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

from ..parameters import EMAParameters, SHAParameters, SurfaceParameters
from ..plant.options import EFFICIENCY_PLACEMENTS, VALVE_LAWS, PlantOptions
from . import add_params_option, params_from_args

if TYPE_CHECKING:
    import argparse

__all__: list[str] = []   # the protocol register/prepare/run: hasctl.commands


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``model`` subcommand."""
    p = sub.add_parser("model", help="print the parameter set and the linear model summary",
                       description="Print the parameter set (SI units) and the linear "
                                   "model summary: open-loop poles, natural frequencies, "
                                   "damping and the blocked-surface transfer functions.")
    add_params_option(p)
    p.add_argument("--json", action="store_true", help="machine-readable output (SI units)")
    p.add_argument("--valve-law", choices=list(VALVE_LAWS), default="linear",
                   help="servo-valve flow law (default: linear, paper Eq. 9)")
    p.add_argument("--efficiency", choices=list(EFFICIENCY_PLACEMENTS), default="paper",
                   help="where the EMA efficiency enters (default: paper, Eq. 15)")
    p.set_defaults(func=run, prepare=prepare)


def _text(summary: dict) -> str:
    lines = [f"Parameter set: {summary['parameters']['name']}"]
    if summary["parameters"]["citation"]:
        lines.append(f"  {summary['parameters']['citation']}")
    for key, cls in (("sha", SHAParameters), ("ema", EMAParameters),
                     ("surface", SurfaceParameters)):
        lines.append(f"\n[{key}]")
        for name, sym, unit, doc in cls.describe():
            v = summary["parameters"][key][name]
            lines.append(f"  {name:<22} {v:>12.5g} {unit:<12} {sym:<10} {doc}")
    o = summary["options"]
    lines.append(f"\nOptions: valve_law={o['valve_law']}, efficiency={o['efficiency']}, "
                 f"limits={'on' if o['limits'] else 'off'}")
    lines.append("\nOpen-loop modes of the coupled linear plant (8 states):")
    lines.append(f"  {'pole [rad/s]':>32}  {'w_n [rad/s]':>12}  {'zeta':>8}")
    for m in summary["modes"]:
        re, im = m["pole"]
        pole = f"{re:.6g} {'+-' if im else '  '} {abs(im):.6g}j" if im else f"{re:.6g}"
        z = "rigid" if m["damping"] is None else f"{m['damping']:.4f}"
        lines.append(f"  {pole:>32}  {m['natural_frequency_rad_s']:>12.5g}  {z:>8}")
    for key, label in (("sha_blocked_tf", "SHA, surface blocked: x_s/u_sv [m/A]"),
                       ("ema_blocked_tf", "EMA, surface blocked: x_m/u_m [m/V]")):
        t = summary[key]
        lines.append(f"\n{label}")
        lines.append("  num: " + "  ".join(f"{c:.6g}" for c in t["num"]))
        lines.append("  den: " + "  ".join(f"{c:.6g}" for c in t["den"]))
    return "\n".join(lines)


def prepare(args: argparse.Namespace) -> tuple:
    """Check every input of ``hasctl model``. Returns ``(params, options)``."""
    return params_from_args(args), PlantOptions(valve_law=args.valve_law,
                                                efficiency=args.efficiency)


def run(args: argparse.Namespace) -> int:
    """Execute ``hasctl model``."""
    from ..plant.summary import model_summary
    params, options = prepare(args)
    summary = model_summary(params, options)
    print(json.dumps(summary, indent=2) if args.json else _text(summary))
    return 0
