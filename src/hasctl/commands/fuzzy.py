"""``hasctl fuzzy``: control surfaces and rule firing of the fuzzy schedulers (Tables 1-4)."""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING

from ..errors import ParameterError, check_int

if TYPE_CHECKING:
    import argparse

    from ..controllers.fuzzy.scheduler import FuzzyScheduler

__all__: list[str] = []   # the protocol register/prepare/run: hasctl.commands

_MAX_GRID = 1001


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``fuzzy`` subcommand."""
    p = sub.add_parser(
        "fuzzy", help="control surfaces and rule firing of the fuzzy schedulers",
        description="Print or write the control surface of every output of the position "
                    "(Tables 1, 2) or force (Tables 3, 4) fuzzy scheduler on an N x N grid, "
                    "in the tables' own input units (before any input scaling gain); or, "
                    "with --at, show which rules fire for one input pair. The grid spans "
                    "the inputs' limits (the outermost peaks, where the rule base is "
                    "complete) unless --e-range/--de-range say otherwise; inputs outside "
                    "the limits are limited to them and counted.")
    p.add_argument("scheduler", choices=["position", "force"], help="which scheduler")
    p.add_argument("--grid", type=int, default=11, metavar="N",
                   help="grid points per input (>= 2; default 11)")
    p.add_argument("--at", nargs=2, type=float, metavar=("E", "DE"),
                   help="show the rules fired by error E and change of error DE")
    p.add_argument("--e-range", nargs=2, type=float, metavar=("LO", "HI"),
                   help="error grid range [-, table units] (default: the error's limits, "
                        "the outermost peaks of its sets)")
    p.add_argument("--de-range", nargs=2, type=float, metavar=("LO", "HI"),
                   help="change-of-error grid range [-, table units] (default: its limits, "
                        "the outermost peaks of its sets)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--out", metavar="FILE",
                   help="write the surfaces as a figure (e.g. surface.png)")
    p.add_argument("--kind", choices=["contour", "3d"], default="contour",
                   help="figure type for --out (default contour)")
    p.set_defaults(func=run, prepare=prepare)


def _finite(flag, name, value, sched, which):
    if not math.isfinite(value):
        lo, hi = sched.limits()[which]
        raise ParameterError(f"{flag} {name} = {value} is not finite; allowed a finite number "
                             f"in universe units (values outside [{lo:g}, {hi:g}] are limited)")
    return value


RANGE_FACTOR = 1000.0
"""A grid range may reach this many times an input's limits [-] (beyond the limits an
input is limited, so a wider grid shows only flat rims; it keeps HI - LO finite)."""


def _check_range(flag: str, rng, limits) -> None:
    """Refuse a grid range that is not finite, not LO < HI or beyond ``RANGE_FACTOR`` x
    the input's limits (table units), naming the option."""
    lo, hi = (float(v) for v in limits)
    bound = RANGE_FACTOR * max(abs(lo), abs(hi))
    a, b = rng
    if not (math.isfinite(a) and math.isfinite(b) and a < b and -bound <= a and b <= bound):
        raise ParameterError(f"{flag} = {a:g} {b:g} [table units] is not allowed; allowed "
                             f"finite LO < HI within [{-bound:g}, {bound:g}] "
                             f"({RANGE_FACTOR:g} x the input's limits [{lo:g}, {hi:g}], "
                             "beyond which inputs are limited)")


def prepare(args: argparse.Namespace) -> FuzzyScheduler:
    """Check every input of ``hasctl fuzzy`` before any work. Returns the scheduler
    selected. Refuses (ParameterError): non-finite ``--at`` values, a grid outside [2,
    1001], an empty or non-finite range, an output file that is a folder or has a figure
    format matplotlib cannot write."""
    from ..controllers.fuzzy import SCHEDULERS
    sched = SCHEDULERS[args.scheduler]
    if args.at is not None:
        _finite("--at", "E", args.at[0], sched, 0)
        _finite("--at", "DE", args.at[1], sched, 1)
        return sched
    check_int("--grid N", args.grid, low=2, high=_MAX_GRID)
    for which, flag, rng in ((0, "--e-range", args.e_range), (1, "--de-range", args.de_range)):
        if rng is not None:
            _check_range(flag, rng, sched.limits()[which])
    if args.out:
        from ..output import check_figure_path
        check_figure_path(args.out, "--out")
    return sched


def run(args: argparse.Namespace) -> int:
    """Execute ``hasctl fuzzy``."""
    sched = prepare(args)
    if args.at is not None:
        firing = sched.firing(args.at[0], args.at[1])
        print(json.dumps(firing.to_dict(), indent=2) if args.json else firing.format())
        return 0
    e_lim, de_lim = sched.limits()
    surf = sched.surface(args.grid, e_range=args.e_range or e_lim,
                         de_range=args.de_range or de_lim)
    if args.out:
        from ..output import save_figure
        save_figure(surf.plot(kind=args.kind).figure, args.out)
    if args.json:
        print(json.dumps(surf.to_dict()))
    elif args.out:
        print(f"wrote {args.out} ({args.scheduler} control surfaces, {args.grid} x {args.grid}; "
              f"{surf.n_limited_points} grid points limited)")
    else:
        print(surf.format())
    return 0
