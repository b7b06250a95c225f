"""``hasctl report``: the main job - model summary, linear analyses and the paper's comparison.

Writes ``README.md``, ``frequency_response.md``, ``time_domain.md``, PNG figures,
``results.json`` and ``manifest.json`` into ``--out`` (default ``hasctl-report`` in the
working folder, :data:`hasctl.fs.DEFAULT_REPORT_FOLDER`; never the committed ``reports/``
unless named: ``hasctl report --montecarlo --out reports`` regenerates it), atomically: an
interrupted or failed run leaves the previous report untouched.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from ..fs import DEFAULT_REPORT_FOLDER
from . import add_params_option, params_from_args

if TYPE_CHECKING:
    import argparse

__all__: list[str] = []   # the protocol register/prepare/run: hasctl.commands


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``report`` subcommand."""
    p = sub.add_parser(
        "report", help="write the full report (model, linear analyses, the fair comparison "
                       "of pid, classical and intelligent)",
        description="Run the model summary, the linear analyses and the time-domain "
                    "comparison of the paper's Section 5, made fair (docs/assumptions.md), "
                    "and write them into --out.")
    p.add_argument("--out", default=DEFAULT_REPORT_FOLDER, metavar="DIR",
                   help="report folder (default: %(default)s in the working folder; the "
                        "committed reports/ is written by: hasctl report --montecarlo "
                        "--out reports)")
    p.add_argument("--quick", action="store_true",
                   help="short horizons and coarse grids (all files and keys; for tests)")
    p.add_argument("--retune", action="store_true",
                   help="re-run the PSO (default weight) instead of using the stored gains")
    p.add_argument("--montecarlo", action="store_true",
                   help="add the default Monte Carlo study (N = 500, step, pid, classical, "
                        "intelligent; 20 runs with --quick) in DIR/montecarlo/")
    p.add_argument("--workers", type=int, default=2, metavar="N",
                   help="worker processes of simulate_many (1 = serial)")
    add_params_option(p)
    p.set_defaults(func=run, prepare=prepare)


def prepare(args: argparse.Namespace) -> tuple:
    """Check every input of ``hasctl report`` before any work. Returns ``(params,
    workers)``: the parameter set (SI) and the worker count, capped at the CPUs
    available to this process (with a warning)."""
    from ..fs import check_folder_target
    from ..simulation.workers import local_workers
    check_folder_target(args.out)
    return params_from_args(args), local_workers(args.workers, "--workers")


def run(args: argparse.Namespace) -> int:
    """Run ``hasctl report``."""
    from ..report import write_report
    params, workers = prepare(args)
    res = write_report(args.out, params, quick=args.quick, retune=args.retune,
                       workers=workers, argv=["hasctl"] + sys.argv[1:],
                       montecarlo=getattr(args, "montecarlo", False))
    n = sum(c["holds"] for c in res["claims"])
    print(f"report written to {args.out}: {n} of {len(res['claims'])} paper claims hold here "
          f"(see {args.out}/README.md)")
    return 0
