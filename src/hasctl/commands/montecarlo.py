"""``hasctl montecarlo``: a Monte Carlo study over the parameter uncertainty (docs/montecarlo.md).

``--n`` sampled plants (``--uncertainty FILE``, default the packaged tolerances), each run
with every ``--strategy`` on ``--scenario`` (controllers on the nominal design model);
rows stream to ``--out``/runs.csv, statistics to summary.json and README.md.
``--resume --out DIR`` continues an interrupted study (its definition comes from the
folder's state.json). ``--dask ADDRESS`` / ``--dask-local N`` run the chunks on Dask
(``pip install "hasctl[dask]"``): the same rows as the local pool.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import (
    add_dask_options,
    add_local_workers_option,
    add_study_options,
    add_uncertainty_option,
    check_dask_options,
)

if TYPE_CHECKING:
    import argparse

__all__: list[str] = []   # the protocol register/prepare/run: hasctl.commands

_DEFINITION = ("n", "scenario", "strategy", "seed", "uncertainty", "noise", "no_linear")


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``montecarlo`` subcommand."""
    p = sub.add_parser(
        "montecarlo", help="Monte Carlo study over the parameter uncertainty",
        description="Sample the plant parameters from an uncertainty file, simulate every "
                    "strategy on each sample (common random numbers, nominal design model), "
                    "stream the rows to OUT/runs.csv and write OUT/summary.json and "
                    "OUT/README.md (docs/montecarlo.md).")
    p.add_argument("--n", type=int, default=None, metavar="N",
                   help="sampled plants (required unless --resume)")
    add_study_options(p)
    p.add_argument("--seed", type=int, default=None, help="study seed (default 0)")
    add_uncertainty_option(p)
    p.add_argument("--noise", choices=("ideal", "typical"), default=None,
                   help="sensor model (default ideal; typical: LVDT/load-cell noise, a seed "
                        "per run)")
    p.add_argument("--no-linear", action="store_true",
                   help="skip the linear margins of each sampled plant")
    add_local_workers_option(p)
    p.add_argument("--chunk", type=int, default=None, metavar="RUNS",
                   help="runs per task (default: about 8 tasks per worker, at most 16)")
    add_dask_options(p, "the runs")
    p.add_argument("--out", metavar="DIR", default="mc", help="output folder (default mc/)")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted study in --out")
    p.set_defaults(func=run, prepare=prepare)


def prepare(args: argparse.Namespace) -> dict:
    """Check every input of ``hasctl montecarlo`` before any run. Returns keyword
    arguments of :func:`hasctl.montecarlo.monte_carlo`. Refuses (ParameterError): any
    invalid input (one line, naming the value and what is allowed)."""

    from ..errors import ParameterError, check_int
    from ..fs import check_folder_target
    out = check_folder_target(args.out)
    check_dask_options(args)
    chunk = None if args.chunk is None else check_int("--chunk", args.chunk, low=1,
                                                      high=10**6)
    kw = {"out": out, "workers": None, "chunk": chunk, "dask": args.dask,
          "dask_local": args.dask_local}
    if args.resume:
        given = [f"--{k.replace('_', '-')}" for k in _DEFINITION
                 if getattr(args, k) not in (None, False)]
        if given:
            raise ParameterError(f"--resume continues the study stored in {args.out}; drop "
                                 f"{', '.join(given)} (its definition is in state.json)")
        from ..montecarlo.study import load_study
        load_study(out)
        kw["resume"] = True
        return _workers(kw, args)
    if args.n is None:
        raise ParameterError("--n is missing; allowed an integer >= 1 (the sampled plants)")
    n = check_int("--n", args.n, low=1, high=10**9)
    if (out / "state.json").exists():
        raise ParameterError(f"--out {args.out}: holds a Monte Carlo study already; allowed "
                             "--resume to continue it, or another folder")
    from . import study_spec
    spec = study_spec(args, args.noise or "ideal", not args.no_linear)
    kw.update(n=n, scenario=spec.scenario, strategies=spec.strategies, seed=spec.seed,
              uncertainty=spec.uncertainty, noise=spec.noise, linear=spec.linear)
    return _workers(kw, args)


def _workers(kw, args):
    """The local worker count, last (its capping warning follows every other check)."""
    from ..simulation.workers import local_workers
    if args.workers is not None:
        kw["workers"] = local_workers(args.workers, "--workers")
    return kw


def run(args: argparse.Namespace) -> int:
    """Entry point of ``hasctl montecarlo``."""
    import time

    from ..montecarlo import monte_carlo
    kw = prepare(args)
    if kw.get("resume"):
        from ..montecarlo.study import load_study
        _spec, n, state = load_study(kw["out"])
        print(f"resuming {kw['out']}: {state['done']} of {n} runs done")
    else:
        print(f"montecarlo: {kw['n']} runs x {len(kw['strategies'])} strategies "
              f"({', '.join(kw['strategies'])}) on '{kw['scenario'].name}', seed {kw['seed']}, "
              f"{len(kw['uncertainty'].random)} drawn parameters "
              f"({kw['uncertainty'].source}), sensors {kw['noise']}")
    t0 = time.perf_counter()
    res = monte_carlo(**kw)
    assert res is not None  # None only with stop_after, which the command never sets
    doc = res.summary()
    if res.reused:
        print(f"the study is complete: nothing to run; {res.out / 'runs.csv'}, summary.json, "
              "README.md unchanged")
    else:
        print(f"done in {time.perf_counter() - t0:.1f} s; wrote {res.out / 'runs.csv'}, "
              f"summary.json, README.md")
    for s in res.spec.strategies:
        f = doc["failed"][s]["count"]
        lin = doc["linear"].get(s)
        extra = ""
        if lin:
            extra = (f", P(GM < 6 dB) = {lin['gm_below_6_db']['p']:.3g}, "
                     f"P(PM < 45 deg) = {lin['pm_below_45_deg']['p']:.3g}")
        print(f"  {s}: {res.n - f} ok, {f} failed{extra}")
    return 0
