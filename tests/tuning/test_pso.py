"""Tests of the generic particle-swarm optimiser (hasctl.tuning.pso).

Reference values are analytic (known minima of sphere/Rosenbrock/Rastrigin),
from the literature (Clerc & Kennedy's chi, the 4-D Rosenbrock local minimum)
or from scipy (differential_evolution, minimize); never from this code's output.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from scipy.optimize import differential_evolution, minimize

from hasctl.errors import ParameterError
from hasctl.tuning import TerminalProgress, constriction_factor, pso_minimize


def sphere(X):
    return np.sum(X**2, axis=1)


def rosenbrock(X):
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


SHIFT = np.array([0.7, -1.3, 2.1, -0.4])


def rastrigin_like(X):
    """Shifted Rastrigin with amplitude 3: global minimum 0 at SHIFT, a local minimum
    near every integer offset from SHIFT (the nearest ones cost about 1)."""
    Z = np.atleast_2d(X) - SHIFT
    return np.sum(Z**2 + 3.0 * (1.0 - np.cos(2.0 * np.pi * Z)), axis=1)


def rosen_hessian(x):
    """Analytic Hessian of the Rosenbrock function (independent of the optimiser)."""
    n = x.size
    H = np.zeros((n, n))
    for i in range(n - 1):
        H[i, i] += 1200.0 * x[i] ** 2 - 400.0 * x[i + 1] + 2.0
        H[i, i + 1] -= 400.0 * x[i]
        H[i + 1, i] -= 400.0 * x[i]
        H[i + 1, i + 1] += 200.0
    return H


class Interrupt:
    """Cost wrapper that raises KeyboardInterrupt on its k-th call (1-based)."""

    def __init__(self, f, k):
        self.f, self.k, self.calls = f, k, 0

    def __call__(self, X):
        self.calls += 1
        if self.calls == self.k:
            raise KeyboardInterrupt
        return self.f(X)


def assert_same_result(a, b):
    """Bit-identical comparison of two PSOResults."""
    assert np.array_equal(a.x_best, b.x_best)
    assert a.cost_best == b.cost_best
    for name in ("best_cost", "mean_cost", "best_x", "evaluations", "rejected", "nonfinite"):
        assert np.array_equal(getattr(a.history, name), getattr(b.history, name),
                              equal_nan=name == "mean_cost"), name
    assert a.to_dict() == b.to_dict()


# --------------------------------------------------------------------------------- coefficients

def test_constriction_factor_matches_clerc_kennedy():
    # Clerc & Kennedy (2002) give chi = 0.729843788 for phi = 4.1; printed to 9 digits.
    assert constriction_factor(4.1) == pytest.approx(0.729843788, abs=1e-9)
    with pytest.raises(ParameterError, match="c1 \\+ c2"):
        constriction_factor(4.0)


# --------------------------------------------------------------------------------- convergence

@pytest.mark.parametrize("variant", ["constriction", "inertia"])
@pytest.mark.parametrize("dim", [2, 4])
def test_sphere_converges_with_default_budget(variant, dim):
    # Default budget (24 particles x 60 iterations = 1464 evaluations). On the sphere
    # |x - 0| = sqrt(cost) exactly, so cost < 1e-4 means every coordinate within 1e-2 of
    # the minimiser: a tight result for a 10-wide box and the tuning budget we use.
    for seed in range(3):
        r = pso_minimize(sphere, [[-5.0, 5.0]] * dim, seed=seed, variant=variant,
                         patience=None)
        assert r.cost_best < 1e-4
        assert np.max(np.abs(r.x_best)) < 1e-2
        assert r.stop_reason == "max_iter" and r.n_iter == 60
        assert r.n_evaluations == 24 * 61  # initial swarm + 60 updates, nothing rejected


@pytest.mark.parametrize("variant", ["constriction", "inertia"])
def test_rosenbrock_2d_converges_to_one_one(variant):
    r = pso_minimize(rosenbrock, [[-2.0, 2.0]] * 2, seed=3, variant=variant, n_particles=30,
                     max_iter=300, patience=None)
    # 1e-6: far below the valley floor's typical values (~1e-2 along x1 = x0^2 at
    # |x-1| ~ 0.1) so the optimiser must have followed the valley to its end.
    assert r.cost_best < 1e-6
    # Near the minimum cost ~ 0.5 dx^T H dx >= 0.5 lambda_min |dx|^2, so |dx| <=
    # sqrt(2 cost / lambda_min); factor 2 covers the cubic/quartic terms the quadratic
    # model neglects at this distance.
    lam = np.linalg.eigvalsh(rosen_hessian(np.ones(2)))[0]
    assert np.linalg.norm(r.x_best - 1.0) < 2.0 * np.sqrt(2.0 * 1e-6 / lam)


def test_rosenbrock_4d_reaches_global_or_known_local_minimum():
    # 4-D Rosenbrock has a local minimum with f = 3.7015 near (-0.776, 0.613, 0.382, 0.146)
    # (Shang & Qiu 2006, Evol. Comput. 14(1)); a global-best PSO can settle there, which
    # is the algorithm's honest limitation, not a bug. Over 5 seeds at least 4 must find the
    # global minimum; any other must be at that local minimum (checked with scipy).
    n_global = 0
    lam = np.linalg.eigvalsh(rosen_hessian(np.ones(4)))[0]
    for seed in range(5):
        r = pso_minimize(rosenbrock, [[-2.0, 2.0]] * 4, seed=seed, n_particles=40,
                         max_iter=1500, patience=None)
        # 1e-3: gbest PSO creeps along the curved 4-D valley; 1500 iterations reach
        # ~1e-4, still 3700x below the local minimum, so the basins are unambiguous.
        if r.cost_best < 1e-3:
            n_global += 1
            # same quadratic bound as in 2-D (factor 2 for the neglected higher terms)
            assert np.linalg.norm(r.x_best - 1.0) < 2.0 * np.sqrt(2.0 * 1e-3 / lam)
        else:
            loc = minimize(lambda x: rosenbrock(x[None, :])[0], r.x_best, method="BFGS",
                           options={"gtol": 1e-10})
            # literature value 3.7015 (4 digits): the polished point is that minimum
            assert loc.fun == pytest.approx(3.7015, abs=1e-4)
            # PSO itself stopped within 1e-2 of it (a loose but basin-identifying margin)
            assert r.cost_best - loc.fun < 1e-2
    assert n_global >= 4


def test_cross_check_with_differential_evolution():
    bounds = [[-5.0, 5.0]] * 4
    de = differential_evolution(lambda x: rastrigin_like(x)[0], bounds, seed=0, tol=1e-10)
    # sanity of the reference: DE found the global minimum 0 (to round-off of cos)
    assert de.fun < 1e-9
    r = pso_minimize(rastrigin_like, bounds, seed=0, n_particles=40, max_iter=300,
                     patience=None)
    # Margin 0.1: the nearest non-global local minima cost ~1 (one coordinate one period
    # away), so being within 0.1 of DE means PSO found the same (global) basin.
    assert r.cost_best <= de.fun + 0.1
    np.testing.assert_allclose(r.x_best, SHIFT, atol=0.05)  # 0.05 << half period 0.5


# --------------------------------------------------------------------------------- determinism

@pytest.mark.parametrize("variant", ["constriction", "inertia"])
def test_same_seed_bit_identical_different_seed_differs(variant):
    kw = dict(seed=7, variant=variant, max_iter=25, patience=None)
    a = pso_minimize(rosenbrock, [[-2, 2]] * 3, **kw)
    b = pso_minimize(rosenbrock, [[-2, 2]] * 3, **kw)
    assert_same_result(a, b)
    c = pso_minimize(rosenbrock, [[-2, 2]] * 3, **{**kw, "seed": 8})
    assert not np.array_equal(a.history.best_x, c.history.best_x)


# --------------------------------------------------------------------------------- checkpoints

def _nan_region(X):
    """Rosenbrock with a NaN region (x0 > 0.5) to put +inf costs into the state."""
    c = rosenbrock(X)
    return np.where(X[:, 0] > 0.5, np.nan, c)


def _reject_region(X):
    return X[:, 1] > -0.5  # rejects 3/8 of the box


@pytest.mark.parametrize("variant", ["constriction", "inertia"])
@pytest.mark.parametrize("k", [1, 2, 9])
def test_interrupted_run_resumes_bit_identical(tmp_path, variant, k):
    kw = dict(seed=11, variant=variant, n_particles=10, max_iter=15, patience=None,
              constraint=_reject_region)
    ref = pso_minimize(_nan_region, [[-2, 2]] * 3, **kw)
    ck = tmp_path / "run.json"
    with pytest.raises(KeyboardInterrupt):
        pso_minimize(Interrupt(_nan_region, k), [[-2, 2]] * 3, checkpoint=ck, **kw)
    if k == 1:
        assert not ck.exists()  # interrupted before the first complete iteration
    else:
        doc = json.loads(ck.read_text())  # valid JSON: written atomically
        assert doc["iteration"] == k - 2  # call k is iteration k-1; k-2 was the last complete
    res = pso_minimize(_nan_region, [[-2, 2]] * 3, checkpoint=ck, resume=True, **kw)
    assert_same_result(res, ref)
    assert res.n_nonfinite > 0 and res.n_rejected > 0  # the state really held inf costs

    # a finished checkpoint returns its result without evaluating anything
    def never(X):
        raise AssertionError("cost evaluated although the checkpoint is finished")
    again = pso_minimize(never, [[-2, 2]] * 3, checkpoint=ck, resume=True, **kw)
    assert_same_result(again, ref)


def test_resume_preserves_early_stopping_state(tmp_path):
    kw = dict(seed=2, n_particles=8, max_iter=200, tol=1e-3, patience=5)
    ref = pso_minimize(sphere, [[-1, 1]] * 2, **kw)
    assert ref.stop_reason == "stalled"
    ck = tmp_path / "c.json"
    # interrupt at the second-to-last iteration (during a stall streak)
    with pytest.raises(KeyboardInterrupt):
        pso_minimize(Interrupt(sphere, ref.n_iter), [[-1, 1]] * 2, checkpoint=ck, **kw)
    res = pso_minimize(sphere, [[-1, 1]] * 2, checkpoint=ck, resume=True, **kw)
    assert_same_result(res, ref)


def test_checkpoint_settings_mismatch_names_fields(tmp_path):
    ck = tmp_path / "c.json"
    pso_minimize(sphere, [[-1, 1]] * 2, seed=0, max_iter=3, checkpoint=ck)
    with pytest.raises(ParameterError, match=r"seed \(checkpoint 0, this call 1\)"):
        pso_minimize(sphere, [[-1, 1]] * 2, seed=1, max_iter=3, checkpoint=ck, resume=True)
    with pytest.raises(ParameterError, match="bounds.*n_particles|n_particles.*bounds"):
        pso_minimize(sphere, [[-1, 2]] * 2, n_particles=5, max_iter=3, checkpoint=ck,
                     resume=True)
    with pytest.raises(ParameterError, match="variant"):
        pso_minimize(sphere, [[-1, 1]] * 2, variant="inertia", max_iter=3, checkpoint=ck,
                     resume=True)


def test_corrupt_or_foreign_checkpoint_rejected(tmp_path):
    ck = tmp_path / "c.json"
    ck.write_text('{"kind": "hasctl.tuning.pso.checkpoint", "vers')  # truncated
    with pytest.raises(ParameterError, match="not valid JSON"):
        pso_minimize(sphere, [[-1, 1]], checkpoint=ck, resume=True)
    ck.write_text('{"kind": "something else"}')
    with pytest.raises(ParameterError, match="not a version-1"):
        pso_minimize(sphere, [[-1, 1]], checkpoint=ck, resume=True)
    pso_minimize(sphere, [[-1, 1]], max_iter=2, checkpoint=ck)
    doc = json.loads(ck.read_text())
    doc["stop_reason"] = None
    doc["rng_state"] = {"bit_generator": "MT19937"}
    ck.write_text(json.dumps(doc))
    with pytest.raises(ParameterError, match="invalid PCG64 RNG state"):
        pso_minimize(sphere, [[-1, 1]], max_iter=2, checkpoint=ck, resume=True)
    del doc["x"]
    ck.write_text(json.dumps(doc))
    with pytest.raises(ParameterError, match="malformed or truncated"):
        pso_minimize(sphere, [[-1, 1]], max_iter=2, checkpoint=ck, resume=True)
    # resume=False ignores and overwrites an existing file
    r = pso_minimize(sphere, [[-1, 1]], max_iter=2, checkpoint=ck)
    assert json.loads(ck.read_text())["iteration"] == r.n_iter == 2


def test_missing_checkpoint_with_resume_starts_fresh(tmp_path):
    ck = tmp_path / "sub" / "new.json"
    a = pso_minimize(sphere, [[-1, 1]] * 2, max_iter=4, checkpoint=ck, resume=True)
    b = pso_minimize(sphere, [[-1, 1]] * 2, max_iter=4)
    assert_same_result(a, b)
    assert ck.exists()


# --------------------------------------------------------------------------------- feasibility

def test_constraint_rejects_before_evaluation_and_is_counted():
    seen = []

    def cost(X):
        seen.append(X.copy())
        return np.sum((X - 1.0) ** 2, axis=1)

    r = pso_minimize(cost, [[-2, 2]] * 2, seed=4, constraint=lambda X: X[:, 0] <= 0.0,
                     patience=None)
    evaluated = np.concatenate(seen)
    assert np.all(evaluated[:, 0] <= 0.0)  # no rejected row reached cost_batch
    assert r.n_evaluations == evaluated.shape[0]
    assert r.n_rejected == 24 * 61 - evaluated.shape[0]  # every candidate accounted for
    assert r.n_rejected > 0
    # constrained optimum of |x - (1,1)|^2 on x0 <= 0 is (0, 1) with cost 1 (by hand);
    # 1e-4 in cost = the default-budget convergence level of the sphere test above
    assert r.cost_best == pytest.approx(1.0, abs=1e-4)
    np.testing.assert_allclose(r.x_best, [0.0, 1.0], atol=1e-2)  # sqrt of the cost margin


def test_nonfinite_costs_counted_as_infeasible():
    counted = {"n": 0}

    def cost(X):
        c = sphere(X)
        bad = X[:, 0] > 0.5
        counted["n"] += int(bad.sum())
        c = np.where(bad, np.nan, c)
        c[X[:, 1] > 0.9] = -np.inf  # -inf must not become the "best"
        return c

    r = pso_minimize(cost, [[-1, 1]] * 2, seed=5, patience=None)
    assert r.n_nonfinite >= counted["n"] > 0  # nan ones, plus the -inf ones
    assert np.isfinite(r.cost_best) and r.cost_best < 1e-4  # sphere budget level, as above
    assert r.history.nonfinite.sum() == r.n_nonfinite


def test_all_infeasible_is_flagged_not_hidden():
    r = pso_minimize(sphere, [[-1, 1]] * 2, max_iter=5,
                     constraint=lambda X: np.zeros(len(X), dtype=bool))
    assert not r.feasible and r.cost_best == np.inf
    assert r.n_evaluations == 0 and r.n_rejected == 24 * 6
    d = r.to_dict()
    json.dumps(d, allow_nan=False)  # JSON-ready without NaN/Infinity tokens
    assert d["cost_best"] is None and d["cost_best_is_inf"] is True
    assert all(d["history"]["best_cost_is_inf"]) and all(d["history"]["mean_cost_is_undefined"])


# --------------------------------------------------------------------------------- stopping

def test_early_stopping_records_reason():
    r = pso_minimize(lambda X: np.ones(len(X)), [[-1, 1]], max_iter=100, patience=7)
    # a constant cost never improves: stall count reaches 7 at iteration 7
    assert r.stop_reason == "stalled" and r.n_iter == 7
    assert "tol = 1e-06" in r.stop_message and "7 iterations" in r.stop_message
    r = pso_minimize(sphere, [[-1, 1]], max_iter=5, patience=None)
    assert r.stop_reason == "max_iter" and r.n_iter == 5
    assert len(r.history.best_cost) == 6
    # the history's best cost never increases (global best is monotone by construction)
    assert np.all(np.diff(r.history.best_cost) <= 0)


@pytest.mark.parametrize("boundary", ["reflect", "clamp"])
def test_particles_stay_inside_bounds(boundary):
    seen = []

    def cost(X):
        seen.append(X.copy())
        return -X[:, 0]  # pushes the swarm into the upper bound of x0

    lo, hi = np.array([0.0, -3.0]), np.array([1.0, 2.0])
    r = pso_minimize(cost, np.c_[lo, hi], seed=1, boundary=boundary, vmax_fraction=1.0,
                     patience=None, max_iter=30)
    X = np.concatenate(seen)
    assert np.all(X >= lo) and np.all(X <= hi)
    assert r.x_best[0] == pytest.approx(1.0, abs=1e-3)  # minimum on the bound x0 = 1


# --------------------------------------------------------------------------------- validation

@pytest.mark.parametrize("kwargs, match", [
    (dict(bounds=[[0, 1, 2]]), "shape"),
    (dict(bounds=[1.0, 2.0]), "shape"),
    (dict(bounds=[[1.0, 1.0]]), r"bounds\[0\].*lower < upper"),
    (dict(bounds=[[0.0, 1.0], [0.0, np.inf]]), r"bounds\[1\].*not finite"),
    (dict(bounds="abc"), "bounds"),
    (dict(n_particles=1), "n_particles = 1"),
    (dict(n_particles=2.5), "n_particles = 2.5"),
    (dict(max_iter=0), "max_iter = 0"),
    (dict(seed=-1), "seed = -1"),
    (dict(seed=1.5), "seed = 1.5"),
    (dict(seed=True), "seed = True"),
    (dict(variant="constrictoin"), "did you mean 'constriction'"),
    (dict(boundary="wrap"), "boundary = 'wrap'"),
    (dict(vmax_fraction=0.0), "vmax_fraction"),
    (dict(tol=-1.0), "tol"),
    (dict(patience=0), "patience = 0"),
    (dict(c1=1.0, c2=2.0), r"c1 \+ c2"),
    (dict(variant="inertia", w=(0.9, 0.4, 0.1)), "w_start, w_end"),
    (dict(names=["a", "b"]), "names"),
    (dict(resume=True), "checkpoint"),
    (dict(cost_batch=3), "cost_batch"),
    (dict(cost_batch=lambda X: np.zeros(3)), r"must return shape \(24,\)"),
    (dict(constraint=lambda X: np.ones(len(X))), "bool array"),
])
def test_bad_inputs_raise_parameter_error_naming_field(kwargs, match):
    kw = dict(cost_batch=sphere, bounds=[[-1.0, 1.0]], max_iter=2)
    kw.update(kwargs)
    with pytest.raises(ParameterError, match=match):
        pso_minimize(kw.pop("cost_batch"), kw.pop("bounds"), **kw)


# --------------------------------------------------------------------------------- output

def test_to_dict_and_plot_show_the_history():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = pso_minimize(sphere, [[-1, 1]] * 2, max_iter=10, names=["a", "b"])
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["settings"]["citation"].startswith("Clerc & Kennedy (2002)")
    assert d["history"]["best_cost"] == r.history.best_cost.tolist()
    fig = r.plot().figure
    ax_c, ax_x = fig.axes[:2]
    np.testing.assert_array_equal(ax_c.lines[0].get_ydata(), r.history.best_cost)
    # second panel: best position normalised to the box, (x - lo)/(hi - lo)
    np.testing.assert_array_equal(ax_x.lines[1].get_ydata(), (r.history.best_x[:, 1] + 1) / 2)
    plt.close(fig)


class _FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_terminal_progress_tty_and_log_modes():
    log = io.StringIO()
    bar = TerminalProgress(stream=log, every=5)
    r = pso_minimize(sphere, [[-1, 1]], max_iter=12, patience=None, progress=bar)
    assert bar.calls == r.n_iter + 1  # called for the initial swarm and every update
    lines = log.getvalue().splitlines()
    assert [ln.split()[2] for ln in lines] == ["0/12,", "5/12,", "10/12,", "12/12,"]

    tty = _FakeTTY()
    with TerminalProgress(stream=tty, width=10) as bar:
        pso_minimize(lambda X: np.ones(len(X)), [[-1, 1]], max_iter=50, patience=3,
                     progress=bar)
    out = tty.getvalue()
    assert out.count("\r") == 4 and out.endswith("\n")  # iterations 0..3, closed on exit
    assert "[#.........]    3/50" in out  # round(10 * 3/50) = 1 filled cell
    with pytest.raises(ParameterError, match="every"):
        TerminalProgress(every=0)
