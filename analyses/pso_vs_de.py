"""Cross-check of the PID tuning: scipy's differential evolution on the same cost and budget.
==========================================================================================

Minimises the cost of ``hasctl tune`` for the PID (the fair protocol: step + dynamic
scenarios, the same weight, log10 box and robustness constraint; an infeasible
candidate costs +inf) with ``scipy.optimize.differential_evolution`` (vectorised: one
``simulate_many`` call per generation) and compares its best cost with the stored PSO
set's cost on the same scenarios. ``--quick`` runs one generation of 12 on the 1-s
scenarios of ``hasctl tune --quick`` against a PSO of the same budget (12 particles x 1
iteration) on the same cost (the stored set is optimal for the 4-s scenarios, not for
these): like with like in both modes.

Usage::

    python analyses/pso_vs_de.py [--quick] [--seed N]

Verdict on the ratio DE/PSO of the two costs (:func:`verdict`, margin 5 %): below
0.95 the PSO has missed a clearly better optimum (exit status 1); within [0.95, 1.05]
the two agree; above 1.05 DE did worse than the PSO with this budget (the PSO's
optimum is not beaten; exit status 0). DE is a stochastic optimiser with a
~400-evaluation budget, so a few per cent either way is noise.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import sys
import time

import numpy as np

MARGIN = 0.05
"""Relative margin of the verdict [-]: DE may be up to 5 % below the PSO's cost."""


def verdict(ratio: float, margin: float = MARGIN) -> tuple[str, str, bool]:
    """The verdict on ``ratio`` = DE's best cost / the PSO's cost (same cost, same scenarios).

    Parameters
    ----------
    ratio : float
        DE cost / PSO cost [-] (both in mrad s^2), finite and > 0.
    margin : float
        Relative margin [-] (default :data:`MARGIN`, 0.05).

    Returns
    -------
    (str, str, bool)
        ``("below" | "within" | "above", message, passed)``: ``below`` when
        ``ratio < 1 - margin`` (the PSO missed a better optimum; not passed),
        ``within`` when ``1 - margin <= ratio <= 1 + margin``, ``above`` when
        ``ratio > 1 + margin`` (DE did worse; passed).
    """
    if not (np.isfinite(ratio) and ratio > 0):
        return "invalid", f"ratio DE/PSO = {ratio!r} is not a finite positive number", False
    pct = f"{margin * 100:g} %"
    if ratio < 1.0 - margin:
        return ("below", f"DE found a cost more than {pct} below the PSO's (ratio "
                f"{ratio:.4f} < {1 - margin:g}): the PSO missed a better optimum", False)
    if ratio <= 1.0 + margin:
        return ("within", f"within the {pct} margin (ratio {ratio:.4f} in "
                f"[{1 - margin:g}, {1 + margin:g}])", True)
    return ("above", f"DE's cost is more than {pct} above the PSO's (ratio {ratio:.4f} > "
            f"{1 + margin:g}): DE did worse with this budget; the PSO's optimum is not "
            "beaten", True)


def main(argv=None) -> int:
    """Run DE, print both costs and the verdict; return 0 unless DE beat the PSO by > 5 %."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="DE and PSO with 24 candidates each on the 1-s scenarios of "
                         "hasctl tune --quick")
    ap.add_argument("--seed", type=int, default=1576)
    args = ap.parse_args(argv)
    from scipy.optimize import differential_evolution

    from hasctl.controllers.tuned import DEFAULT_WEIGHT, data_path, read_tuned_gains
    from hasctl.plant import Plant
    from hasctl.simulation import SerialExecutor
    from hasctl.tuning.problems import pid_problem, pid_strategy
    from hasctl.tuning.run import evaluate_protocol_cost
    from hasctl.tuning.settings import (
        DEFAULT_SETTINGS,
        QUICK_SCENARIOS,
        SCENARIO_WEIGHTS,
        TUNE_SCENARIOS,
    )
    lin = Plant().linear()
    prob = pid_problem(lin, requirements=DEFAULT_SETTINGS.requirements)
    space, build = prob.space, prob.build
    bounds, names = space.bounds, space.names
    scenarios = QUICK_SCENARIOS if args.quick else TUNE_SCENARIOS
    n_eval = [0, 0]   # feasible, all candidates
    pool = SerialExecutor() if args.quick else concurrent.futures.ProcessPoolExecutor(2)

    def cost_of(strategies):
        return evaluate_protocol_cost(strategies, DEFAULT_WEIGHT, scenarios,
                                      SCENARIO_WEIGHTS, executor=pool)

    def cost(xt):  # vectorised: xt has shape (dim, S)
        X = np.atleast_2d(np.asarray(xt).T)
        out = np.full(len(X), np.inf)
        keep = [i for i, x in enumerate(X) if prob.feasible(x)]
        for i, r in zip(keep, cost_of([build(X[i]) for i in keep]), strict=True):
            out[i] = r["cost"]
        n_eval[0] += len(keep)
        n_eval[1] += len(X)
        return out

    def rows(X):  # feasible rows only (the PSO's constraint has filtered them)
        return np.array([r["cost"] for r in cost_of([build(x) for x in X])])

    # full: budget comparable to the stored PSO's 16 x (24 + 1): popsize 3 x 6 dims = 18 per
    # generation, 21 generations; quick: popsize 2 (12 per generation), one generation,
    # against a PSO of 12 particles x 1 iteration on the same quick cost (24 candidates each)
    popsize, maxiter = (2, 1) if args.quick else (3, 21)
    t0 = time.perf_counter()
    r = differential_evolution(cost, bounds, popsize=popsize, maxiter=maxiter, seed=args.seed,
                               vectorized=True, polish=False, tol=0.0, updating="deferred")
    wall = time.perf_counter() - t0
    gains, meta = read_tuned_gains(data_path("pid"))
    where = " + ".join(f"{sc.name} ({sc.duration:g} s)" for sc in scenarios)
    print(f"cost: sum over {where} of ITAE + {DEFAULT_WEIGHT:g} mrad s/kN x IAF [mrad s^2]")
    if args.quick:
        # the stored set is optimal for the 4-s scenarios, not for the 1-s ones: the quick
        # reference is a PSO with DE's budget on the quick cost
        from hasctl.tuning.pso import pso_minimize
        t1 = time.perf_counter()
        ps = pso_minimize(rows, bounds, n_particles=12, max_iter=1, seed=args.seed,
                          constraint=lambda X: np.array([prob.feasible(x) for x in X]))
        pso, pso_x = ps.cost_best, ps.x_best
        print(f"PSO (12 particles x 1 iteration, {ps.n_evaluations} evaluated, "
              f"{ps.n_rejected} rejected, {time.perf_counter() - t1:.1f} s): cost "
              f"{pso:.5g} mrad s^2")
    else:
        pso = cost_of([pid_strategy(gains)])[0]["cost"]    # same cost, same scenarios
        pso_x = np.array(meta["x_best"])
        print(f"PSO (stored set, {meta['n_evaluations']} evaluated; stored cost "
              f"{meta['cost']:.5g} mrad s^2 on {meta['scenario']}): cost {pso:.5g} mrad s^2")
    if hasattr(pool, "shutdown"):
        pool.shutdown()
    ratio = r.fun / pso
    print(f"DE  ({n_eval[0]} evaluated, {n_eval[1] - n_eval[0]} rejected, {wall:.1f} s): cost "
          f"{r.fun:.5g} mrad s^2; ratio DE/PSO = {ratio:.4f}")
    print("gains DE:  " + ", ".join(f"{n} {v:.4g}" for n, v in
                                    zip(names, space.to_physical(r.x), strict=True)))
    print("gains PSO: " + ", ".join(f"{n} {v:.4g}" for n, v in
                                    zip(names, space.to_physical(pso_x), strict=True)))
    _key, message, ok = verdict(ratio)
    print(message)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
