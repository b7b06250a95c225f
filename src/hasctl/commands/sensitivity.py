"""``hasctl sensitivity``: global (Sobol') sensitivity of the metrics to the parameter
uncertainty, through SALib (``pip install "hasctl[sensitivity]"``; docs/montecarlo.md).

``--n`` is SALib's base sample (a power of two); each strategy costs ``N (D + 2)`` runs (D
drawn parameters of ``--uncertainty``), announced before the work starts. Sensor noise is
off. Writes ``--out``/sobol.json, README.md and fig_sobol.png (all or nothing).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import add_local_workers_option, add_study_options, add_uncertainty_option

if TYPE_CHECKING:
    import argparse

__all__: list[str] = []   # the protocol register/prepare/run: hasctl.commands


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``sensitivity`` subcommand."""
    p = sub.add_parser(
        "sensitivity", help="Sobol' indices of the metrics over the parameter uncertainty",
        description="First-order and total Sobol' indices (SALib) of every metric over the "
                    "uncertainty file's parameters, per strategy, with 95 % confidence "
                    "intervals; OUT/sobol.json, OUT/README.md, OUT/fig_sobol.png.")
    p.add_argument("--method", choices=("sobol",), default="sobol",
                   help="the estimator (sobol: Saltelli design, SALib)")
    p.add_argument("--n", type=int, default=None, metavar="N",
                   help="SALib's base sample, a power of two (N (D + 2) runs per strategy)")
    add_study_options(p)
    add_uncertainty_option(p)
    p.add_argument("--seed", type=int, default=None, help="seed of the Sobol' sequence "
                                                          "(default 0)")
    add_local_workers_option(p)
    p.add_argument("--out", metavar="DIR", default="sens", help="output folder (default sens/)")
    p.set_defaults(func=run, prepare=prepare)


def prepare(args: argparse.Namespace) -> dict:
    """Check every input of ``hasctl sensitivity`` before any run. Returns ``scenario``,
    ``strategies``, ``uncertainty``, ``n``, ``seed``, ``workers``, ``out``. Refuses
    (ParameterError): any invalid input (one line)."""
    import importlib.util
    import math

    from ..errors import ParameterError, check_int
    from ..fs import check_folder_target
    from ..simulation.workers import local_workers
    out = check_folder_target(args.out)
    if args.n is None:
        raise ParameterError("--n is missing; allowed a power of two >= 2 (SALib's base "
                             "sample)")
    n = check_int("--n", args.n, low=2, high=2**24)
    if n & (n - 1):
        lo = 2 ** int(math.floor(math.log2(n)))
        raise ParameterError(f"--n = {n} is not a power of two; allowed e.g. {lo} or "
                             f"{2 * lo} (SALib's Sobol' sequence is balanced only then)")
    if importlib.util.find_spec("SALib") is None:
        raise ParameterError("hasctl sensitivity needs SALib: pip install "
                             "'hasctl[sensitivity]'")
    from . import study_spec
    spec = study_spec(args, "ideal", False)
    if spec.scenario.sensors != type(spec.scenario.sensors)():
        raise ParameterError("--scenario has noisy sensors; allowed ideal sensors (noise adds "
                             "variance that no parameter explains)")
    workers = local_workers(args.workers, "--workers")
    return {"scenario": spec.scenario, "strategies": spec.strategies,
            "uncertainty": spec.uncertainty, "n": n,
            "seed": check_int("--seed", spec.seed, low=0, high=2**32 - 1),
            "workers": workers, "out": out}


def run(args: argparse.Namespace) -> int:
    """Entry point of ``hasctl sensitivity``."""
    import time

    from ..montecarlo.sobol import saltelli_runs, sensitivity_study
    kw = prepare(args)
    per = saltelli_runs(kw["n"], len(kw["uncertainty"].random))
    print(f"sensitivity (Sobol'): N = {kw['n']}, D = {len(kw['uncertainty'].random)} "
          f"parameters: N (D + 2) = {per} runs per strategy, {per * len(kw['strategies'])} "
          f"in all ({', '.join(kw['strategies'])} on '{kw['scenario'].name}')", flush=True)
    t0 = time.perf_counter()
    sensitivity_study(kw["out"], kw["scenario"], kw["strategies"], kw["uncertainty"], kw["n"],
                      seed=kw["seed"], workers=kw["workers"],
                      progress=lambda line: print(line, flush=True))
    print(f"done in {time.perf_counter() - t0:.1f} s; wrote {kw['out'] / 'sobol.json'}, "
          "README.md, fig_sobol.png")
    return 0
