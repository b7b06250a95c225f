"""Cross-check of the PID tuning: scipy's differential evolution on the same cost and budget.
==========================================================================================

Minimises the cost of ``hasctl tune`` (same scenario, weight, log10 box and stability
constraint; an unstable candidate costs +inf) with
``scipy.optimize.differential_evolution`` (vectorised: one ``simulate_many`` call
per generation) and prints its best cost beside the stored PSO cost.

Usage::

    python analyses/pso_vs_de.py [--quick] [--seed N]

Margin: DE's best cost must be no more than 5 % below the PSO's (else the PSO has
missed a clearly better optimum) - it is a stochastic optimiser with a ~400-evaluation
budget, so a few per cent either way is noise.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import sys
import time

import numpy as np


def main(argv=None) -> int:
    """Run DE, print both costs; return 0 if within the margin, 1 otherwise."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny budget (test mode)")
    ap.add_argument("--seed", type=int, default=1576)
    args = ap.parse_args(argv)
    from scipy.optimize import differential_evolution

    from hasctl.controllers.tuned import DEFAULT_WEIGHT, data_path, read_tuned_gains
    from hasctl.plant import Plant
    from hasctl.simulation import SerialExecutor
    from hasctl.tuning.problems import pid_problem
    from hasctl.tuning.run import TUNE_SCENARIO, evaluate_cost
    lin = Plant().linear()
    prob = pid_problem(lin)
    space, build = prob.space, prob.build
    bounds, names = space.bounds, space.names
    scenario = TUNE_SCENARIO
    if args.quick:
        import dataclasses
        scenario = scenario.replace(duration=1.0, load=dataclasses.replace(
            scenario.load, start_time=0.5, hold_time=0.2))
    n_eval = [0]
    pool = SerialExecutor() if args.quick else concurrent.futures.ProcessPoolExecutor(2)

    def cost(xt):  # vectorised: xt has shape (dim, S)
        X = np.atleast_2d(np.asarray(xt).T)
        out = np.full(len(X), np.inf)
        keep = [i for i, x in enumerate(X) if prob.feasible(x)]
        res = evaluate_cost([build(X[i]) for i in keep], DEFAULT_WEIGHT, scenario,
                            executor=pool)
        for i, r in zip(keep, res, strict=True):
            out[i] = r["cost"]
        n_eval[0] += len(keep)
        return out

    # budget comparable to the PSO's 16 x (24 + 1): popsize 3 x 6 dims = 18 per generation
    maxiter = 1 if args.quick else 21
    t0 = time.perf_counter()
    r = differential_evolution(cost, bounds, popsize=3, maxiter=maxiter, seed=args.seed,
                               vectorized=True, polish=False, tol=0.0, updating="deferred")
    wall = time.perf_counter() - t0
    if hasattr(pool, "shutdown"):
        pool.shutdown()
    _g, meta = read_tuned_gains(data_path("pid"))
    pso = meta["cost"]
    print(f"PSO (stored, {meta['n_evaluations']} evaluations): cost {pso:.5g} mrad s^2")
    print(f"DE  ({n_eval[0]} evaluations, {wall:.1f} s): cost {r.fun:.5g} mrad s^2; "
          f"ratio DE/PSO = {r.fun / pso:.4f}")
    print("gains DE:  " + ", ".join(f"{n} {v:.4g}" for n, v in
                                    zip(names, space.to_physical(r.x), strict=True)))
    print("gains PSO: " + ", ".join(f"{n} {v:.4g}" for n, v in
                                    zip(names, space.to_physical(np.array(meta["x_best"])),
                                        strict=True)))
    ok = args.quick or r.fun >= 0.95 * pso
    print("within the 5 % margin" if ok else "DE found a cost > 5 % below the PSO's")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
