"""Tests of the fuzzy schedulers (paper Tables 1-4, Eq. 22).

Independent references: the paper's tables written out literally below, hand
calculations, a fine-grid trapezoidal centroid computed here with numpy, and
scikit-fuzzy built from the same tables (test-only dependency).
"""

from __future__ import annotations

import numpy as np
import pytest

from hasctl.controllers.fuzzy import FORCE, POSITION, FuzzyScheduler, infer, limit
from hasctl.controllers.fuzzy import tables as T
from hasctl.controllers.fuzzy.core import _centroid_general, centroid
from hasctl.errors import ParameterError

# --- the paper's tables, transcribed a second time, literally (Section 4.2, 4.3) ---------

PAPER_TABLE1 = """
NB  S  S  MS MS M
NS  S  MS MS M  MB
ZE  MS MS M  MB MB
PS  MS M  MB MB B
PB  M  MB MB B  B
"""
PAPER_TABLE3 = """
NB  M  MB B  B  B
NS  MS M  MB MB B
ZE  S  MS M  MB B
PS  S  MS MS M  MB
PB  S  S  S  MS M
"""
# rows a_r, b_r, c_r; columns e (NB..PB), de (NB..PB), output(s) (S..B)
PAPER_TABLE2 = """
a_r -15 -10 -5 0 5   -75 -50 -25 0 25   0.1 0.15 0.30 0.5 0.7
b_r -10 -5 0 5 10    -50 -25 0 25 50    0.15 0.3 0.5 0.7 1
c_r -5 0 5 10 15     -25 0 25 50 75     0.3 0.5 0.7 1 1.15
"""
PAPER_TABLE4 = """
a_r -100 -10 -5 0 5  -100 -8 -4 0 4  0.1 0.15 0.3 0.5 0.7  0.87 0.90 0.92 0.95 0.97
b_r -10 -5 0 5 10    -8 -4 0 4 8     0.15 0.3 0.5 0.7 1    0.90 0.92 0.95 0.97 1
c_r -5 0 5 10 100    -4 0 4 8 100    0.3 0.5 0.7 1 1.15    0.92 0.95 0.97 1 1.15
"""
LABELS_OUT = ["S", "MS", "M", "MB", "B"]

# numpy >= 2.0 calls it trapezoid; numpy 1.26 (the supported minimum) only trapz
_trapezoid = getattr(np, "trapezoid", None) or np.trapz  # noqa: NPY201


def _rules(text):
    rows = [line.split() for line in text.strip().splitlines()]
    assert [r[0] for r in rows] == ["NB", "NS", "ZE", "PS", "PB"]
    return np.array([[LABELS_OUT.index(x) for x in r[1:]] for r in rows])


def _mfs(text):
    rows = [line.split() for line in text.strip().splitlines()]
    vals = np.array([[float(x) for x in r[1:]] for r in rows])   # (3, 5 * n_vars)
    return [vals[:, 5 * k:5 * k + 5].T for k in range(vals.shape[1] // 5)]   # (5, 3) each


def test_table_transcription():
    # exact equality: both are decimal literals from the same paper values
    assert np.array_equal(POSITION.rules, _rules(PAPER_TABLE1))
    assert np.array_equal(FORCE.rules, _rules(PAPER_TABLE3))
    e, de, out = _mfs(PAPER_TABLE2)
    assert np.array_equal(POSITION.e_mf, e) and np.array_equal(POSITION.de_mf, de)
    for k in ("Kp", "Ki", "Kd"):
        assert np.array_equal(POSITION.outputs[k], out)
    e, de, out, kpm = _mfs(PAPER_TABLE4)
    assert np.array_equal(FORCE.e_mf, e) and np.array_equal(FORCE.de_mf, de)
    for k in ("Kph", "Kih", "Kdh", "Kim", "Kdm"):
        assert np.array_equal(FORCE.outputs[k], out)
    assert np.array_equal(FORCE.outputs["Kpm"], kpm)
    assert set(POSITION.outputs) == {"Kp", "Ki", "Kd"}
    assert set(FORCE.outputs) == {"Kph", "Kih", "Kdh", "Kpm", "Kim", "Kdm"}
    assert np.array_equal(np.array(T.TABLE2_OUT), out)


def _tri_np(x, a, b, c):
    x = np.asarray(x, dtype=float)
    return np.clip(np.minimum((x - a) / (b - a), (c - x) / (c - b)), 0.0, 1.0)


@pytest.mark.parametrize("sched", [POSITION, FORCE], ids=["position", "force"])
def test_ruspini_inside_limits(sched):
    # inside the complete range the input memberships sum to one (up to rounding,
    # 1e-12) and at most two neighbouring sets are non-zero
    for mf, (lo, hi) in zip((sched.e_mf, sched.de_mf), sched.limits(), strict=True):
        x = np.linspace(lo, hi, 2001)
        mu = np.array([_tri_np(x, *row) for row in mf])
        np.testing.assert_allclose(mu.sum(axis=0), 1.0, rtol=0, atol=1e-12)
        assert ((mu > 0).sum(axis=0) <= 2).all()


def test_limits_are_outermost_peaks():
    assert POSITION.limits() == ((-10.0, 10.0), (-50.0, 50.0))
    assert FORCE.limits() == ((-10.0, 10.0), (-8.0, 8.0))


def test_limit():
    assert limit(3.0, -1.0, 2.0) == (2.0, True)
    assert limit(-3.0, -1.0, 2.0) == (-1.0, True)
    assert limit(0.5, -1.0, 2.0) == (0.5, False)


# --- hand-computed cases -----------------------------------------------------------------

def test_origin_is_centre_of_M():
    # e = de = 0 fires only ZE/ZE -> M (strength 1); M = (0.3, 0.5, 0.7) is symmetric,
    # so the centroid is 0.5 (1e-12: rounding of the exact integrals)
    assert infer(0.0, 0.0, *POSITION.core_args("Kp")) == pytest.approx(0.5, abs=1e-12)
    # Table 3 (ZE, ZE) -> M too; the K'_pm M set (0.92, 0.95, 0.97) is asymmetric:
    # centroid of a triangle = (a + b + c) / 3
    assert infer(0.0, 0.0, *FORCE.core_args("Kpm")) == pytest.approx(2.84 / 3, abs=1e-12)


def test_two_rule_case_by_hand():
    # position, e = 2.5, de = 0: mu_ZE(e) = mu_PS(e) = 0.5, mu_ZE(de) = 1.
    # Rules (ZE,ZE) -> M at 0.5 and (PS,ZE) -> MB at 0.5.
    # Aggregate: M clipped at 0.5 on [0.3, 0.7] (plateau [0.4, 0.6]) and MB clipped at 0.5
    # on [0.5, 1.0] (plateau [0.6, 0.85]); they cross at 0.6 (M falling = MB rising = 0.5),
    # so the aggregate is the trapezoid 0.3 -> 0.4 rising, 0.5 on [0.4, 0.85], falling to 0
    # at 1.0. Pieces (area, centroid):
    #   rising triangle [0.3, 0.4]: 0.025, 0.3 + 2/3 * 0.1
    #   plateau [0.4, 0.85]:        0.225, 0.625
    #   falling triangle [0.85, 1]: 0.0375, 0.85 + 0.15 / 3
    areas = np.array([0.025, 0.225, 0.0375])
    cents = np.array([0.3 + 0.2 / 3, 0.625, 0.9])
    expected = float((areas * cents).sum() / areas.sum())
    got = infer(2.5, 0.0, *POSITION.core_args("Kp"))
    assert got == pytest.approx(expected, abs=1e-12)   # exact integrals; rounding only


# --- fine-grid centroid ------------------------------------------------------------------

def _strengths(sched, e, de):
    """Aggregated firing strength per output label, computed here with numpy."""
    mu_e = np.array([_tri_np(e, *row) for row in sched.e_mf])
    mu_de = np.array([_tri_np(de, *row) for row in sched.de_mf])
    w = np.zeros(5)
    for i in range(5):
        for j in range(5):
            k = sched.rules[i, j]
            w[k] = max(w[k], min(mu_de[i], mu_e[j]))
    return w


def _fine_centroid(w, out_mf, n=2_000_001):
    y = np.linspace(out_mf[:, 0].min(), out_mf[:, 2].max(), n)
    mu = np.zeros_like(y)
    for k in range(len(out_mf)):
        if w[k] > 0:
            mu = np.maximum(mu, np.minimum(w[k], _tri_np(y, *out_mf[k])))
    return float(_trapezoid(y * mu, y) / _trapezoid(mu, y))


@pytest.mark.parametrize("sched,output", [(POSITION, "Kp"), (FORCE, "Kph"), (FORCE, "Kpm")])
def test_against_fine_grid_centroid(sched, output):
    # a 2e6-point trapezoidal centroid misses each kink of the aggregate by at most
    # |slope jump| * dx^2 / 8 in area (dx ~ 5e-7, slope jumps <= 100): errors ~1e-10,
    # so 1e-6 is a safe bound that still catches any wrong breakpoint or formula
    rng = np.random.default_rng(1)
    (e_lo, e_hi), (de_lo, de_hi) = sched.limits()
    pts = [(e_lo, de_lo), (e_hi, de_hi), (0.3 * e_hi, -0.7 * de_hi)]
    pts += list(zip(rng.uniform(e_lo, e_hi, 6), rng.uniform(de_lo, de_hi, 6), strict=True))
    out_mf = sched.outputs[output]
    for e, de in pts:
        ref = _fine_centroid(_strengths(sched, e, de), out_mf)
        assert infer(e, de, *sched.core_args(output)) == pytest.approx(ref, abs=1e-6)


def test_general_path_against_fine_grid():
    # output sets that are NOT a chain (overlapping, unequal widths) use the general
    # breakpoint sweep; same reference and tolerance reasoning as above
    rng = np.random.default_rng(2)
    for _ in range(6):
        b = np.sort(rng.uniform(0.0, 1.0, 5))
        out_mf = np.column_stack([b - rng.uniform(0.05, 0.4, 5), b,
                                  b + rng.uniform(0.05, 0.4, 5)])
        w = rng.uniform(0.0, 1.0, 5) * (rng.random(5) < 0.7)
        w[rng.integers(5)] = rng.uniform(0.1, 1.0)
        assert centroid(w, out_mf) == pytest.approx(_fine_centroid(w, out_mf), abs=1e-6)


@pytest.mark.parametrize("out_mf", [POSITION.outputs["Kp"], FORCE.outputs["Kpm"]],
                         ids=["standard", "Kpm"])
def test_chain_closed_form_equals_general_sweep(out_mf):
    # the paper's output sets take the closed-form chain path; the general breakpoint sweep
    # (itself checked against the fine grid above) must agree to rounding (1e-12)
    rng = np.random.default_rng(3)
    for _ in range(200):
        w = rng.uniform(0.0, 1.0, 5) * (rng.random(5) < 0.6)
        if w.max() == 0:
            continue
        assert centroid(w, out_mf) == pytest.approx(_centroid_general(w, out_mf), abs=1e-12)


def test_nan_in_nan_out():
    # a NaN input must not produce a plausible gain (tri() alone would see no comparison
    # succeed); the caller's loop then reports the non-finite value
    assert np.isnan(infer(np.nan, 0.0, *POSITION.core_args("Kp")))
    assert np.isnan(infer(0.0, np.nan, *FORCE.core_args("Kpm")))


@pytest.mark.parametrize("sched", [POSITION, FORCE], ids=["position", "force"])
def test_output_inside_consequent_support(sched):
    (e_lo, e_hi), (de_lo, de_hi) = sched.limits()
    for name, out_mf in sched.outputs.items():
        for e in np.linspace(e_lo, e_hi, 21):
            for de in np.linspace(de_lo, de_hi, 21):
                y = infer(e, de, *sched.core_args(name))
                assert out_mf[0, 0] < y < out_mf[-1, 2]


# --- scikit-fuzzy on the same tables -----------------------------------------------------

def _skfuzzy_system(sched, output, dx):
    ctrl = pytest.importorskip("skfuzzy.control")
    import skfuzzy as fuzz
    labels = ["NB", "NS", "ZE", "PS", "PB"]
    # input universes with step 1: every vertex of Tables 2/4 is an integer, so the
    # sampled input memberships are exact
    (e0, e1), (d0, d1) = (sched.e_mf[0, 0], sched.e_mf[-1, 2]), (sched.de_mf[0, 0],
                                                                  sched.de_mf[-1, 2])
    ant_e = ctrl.Antecedent(np.arange(e0, e1 + 0.5, 1.0), "e")
    ant_de = ctrl.Antecedent(np.arange(d0, d1 + 0.5, 1.0), "de")
    out_mf = sched.outputs[output]
    lo, hi = out_mf[0, 0], out_mf[-1, 2]
    uni = np.round(np.linspace(lo, hi, int(round((hi - lo) / dx)) + 1), 12)
    cons = ctrl.Consequent(uni, "k", defuzzify_method="centroid")
    for k, lab in enumerate(labels):
        ant_e[lab] = fuzz.trimf(ant_e.universe, list(sched.e_mf[k]))
        ant_de[lab] = fuzz.trimf(ant_de.universe, list(sched.de_mf[k]))
        cons[LABELS_OUT[k]] = fuzz.trimf(uni, list(out_mf[k]))
    rules = [ctrl.Rule(ant_de[labels[i]] & ant_e[labels[j]], cons[LABELS_OUT[sched.rules[i, j]]])
             for i in range(5) for j in range(5)]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def _skfuzzy_tolerance(out_mf, dx):
    # scikit-fuzzy samples the aggregate on the consequent universe (spacing dx), adding
    # the clip points, and integrates the piecewise-linear interpolant exactly. What it
    # misses are the crossings of neighbouring clipped sets: in the one interval that
    # holds a crossing the chord overestimates the aggregate by at most |slope jump|*dx/4,
    # i.e. the area by <= |slope jump| dx^2 / 8. With <= 4 crossings, slope jumps <= twice
    # the steepest edge, moment arm <= the universe span and a total area >= the area of
    # the narrowest set clipped at 0.5 (inside the complete range some rule fires at
    # >= 0.5), the centroid error is bounded by:
    slope = np.max(1.0 / np.minimum(out_mf[:, 1] - out_mf[:, 0], out_mf[:, 2] - out_mf[:, 1]))
    span = out_mf[-1, 2] - out_mf[0, 0]
    area_min = np.min(out_mf[:, 2] - out_mf[:, 0]) * 0.375
    return 4 * (2 * slope) * dx**2 / 8 * span / area_min


# scikit-fuzzy 0.5 calls np.maximum(a, b, out) positionally, which numpy >= 2.4 deprecates
# (DeprecationWarning inside skfuzzy.control); not about our code
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.parametrize("sched,output", [(POSITION, "Kp"), (FORCE, "Kdh"), (FORCE, "Kpm")])
def test_against_scikit_fuzzy(sched, output):
    dx = 5e-4
    sim = _skfuzzy_system(sched, output, dx)
    tol = _skfuzzy_tolerance(sched.outputs[output], dx)
    (e_lo, e_hi), (de_lo, de_hi) = sched.limits()
    worst = 0.0
    # only inside the complete range: elsewhere no rule may fire and scikit-fuzzy raises
    # "Crisp output cannot be calculated" (docs/model.md, pitfall 3)
    for e in np.linspace(e_lo, e_hi, 7) + 0.37:
        for de in np.linspace(de_lo, de_hi, 7) - 0.21:
            e, de = min(e, e_hi), max(de, de_lo)
            sim.input["e"] = e
            sim.input["de"] = de
            sim.compute()
            ref = sim.output["k"]
            worst = max(worst, abs(infer(e, de, *sched.core_args(output)) - ref))
    assert worst <= tol


def test_scheduler_validation():
    with pytest.raises(ParameterError, match=r"a < b < c"):
        FuzzyScheduler("x", "e", "de", T.TABLE2_E, [(0, 0, 1)] + list(T.TABLE2_DE[1:]),
                       POSITION.rules, {"K": T.TABLE2_OUT}, ((-1, 1), (-1, 1)))
    with pytest.raises(ParameterError, match="allowed Kp, Ki, Kd"):
        POSITION.core_args("Kx")
    assert not POSITION.e_mf.flags.writeable


# --- vectorised API, introspection, surfaces ---------------------------------------------

def test_evaluate_broadcasts_and_counts_limited_inputs():
    e = np.array([-20.0, -10.0, 0.0, 3.0, 12.0])
    de = np.array([[0.0], [60.0]])                       # broadcast to (2, 5)
    ev = POSITION.evaluate(e, de, "Ki")
    assert ev.values.shape == (2, 5)
    # counts: e outside [-10, 10] at 2 of 5 columns, in both rows; de = 60 > 50 in one row
    assert ev.n_limited_e == 4 and ev.n_limited_de == 5
    # limiting means: e = -20 behaves as e = -10, de = 60 as de = 50 (same scalar infer)
    assert ev.values[1, 0] == infer(-10.0, 50.0, *POSITION.core_args("Ki"))
    for j, x in enumerate(e):
        assert ev.values[0, j] == infer(min(max(x, -10.0), 10.0), 0.0, *POSITION.core_args("Ki"))
    scalar = POSITION.evaluate(0.0, 0.0)
    assert isinstance(scalar.values, float) and scalar.n_limited_e == 0


def test_evaluate_without_limit_is_raw_mamdani():
    # e = 12 without limiting: mu_PB(12) = 0.6 only, de = 0: ZE -> rule (PB, ZE) -> MB at 0.6;
    # beyond the universe (e = 16) no rule fires: NaN, and the input is counted
    ev = POSITION.evaluate(np.array([12.0, 16.0]), 0.0, limit=False)
    w = np.array([0, 0, 0, 0.6, 0])
    assert ev.values[0] == pytest.approx(_fine_centroid(w, POSITION.outputs["Kp"]), abs=1e-6)
    assert np.isnan(ev.values[1]) and ev.n_limited_e == 2


def test_evaluate_rejects_non_finite():
    with pytest.raises(ParameterError, match=r"e_p = nan is not finite"):
        POSITION.evaluate([0.0, np.nan], 0.0)
    with pytest.raises(ParameterError, match="allowed Kph"):
        FORCE.evaluate(0.0, 0.0, "Kp")


def test_firing_by_hand():
    # e = 3: mu_ZE = 0.4, mu_PS = 0.6; de = -12: mu_NS = 0.48, mu_ZE = 0.52 (Table 2)
    f = POSITION.firing(3.0, -12.0)
    got = [(r.e_label, r.de_label, r.consequent, round(r.strength, 12)) for r in f.rules]
    # Table 1: (PS, ZE) -> MB, (PS, NS) -> M, (ZE, NS) -> MS, (ZE, ZE) -> M; strengths = min
    assert got == [("PS", "ZE", "MB", 0.52), ("PS", "NS", "M", 0.48),
                   ("ZE", "NS", "MS", 0.4), ("ZE", "ZE", "M", 0.4)]
    assert f.aggregated == pytest.approx({"S": 0, "MS": 0.4, "M": 0.48, "MB": 0.52, "B": 0})
    assert f.e_membership["PS"] == pytest.approx(0.6, abs=1e-12)   # rounding only
    assert f.outputs["Kd"] == infer(3.0, -12.0, *POSITION.core_args("Kd"))
    lim = FORCE.firing(-30.0, 0.0)
    assert lim.e_limited and lim.e == -10.0 and not lim.de_limited
    assert [r.e_label for r in lim.rules] == ["NB"]
    assert "strength" in f.format() and lim.to_dict()["inputs"]["e_f"]["limited"] is True


def test_surface_grid_layout_and_counts():
    s = POSITION.surface(n=7)
    assert s.e[0] == -15 and s.e[-1] == 15 and s.de[0] == -75 and s.de[-1] == 75
    # rows = de, columns = e
    assert s.values["Kp"][1, 4] == infer(s.e[4], s.de[1], *POSITION.core_args("Kp"))
    # e grid -15, -10, ..., 15: 2 of 7 values outside [-10, 10]; de grid step 25: 2 of 7
    assert s.n_limited_e == 2 * 7 and s.n_limited_de == 2 * 7
    assert s.n_limited_points == 49 - 5 * 5
    d = s.to_dict()
    assert {"e", "de", "Kp", "Ki", "Kd"} <= set(d) and len(d["Kp"]) == 7
    with pytest.raises(ParameterError, match="allowed an integer >= 2"):
        POSITION.surface(n=1)


def test_surface_plot_has_the_data():
    s = FORCE.surface(n=5)
    fig = s.plot(kind="contour").figure
    assert len([ax for ax in fig.axes if ax.get_title()]) == 6
    fig3 = s.plot(outputs=["Kpm"], kind="3d").figure
    assert fig3.axes[0].get_title() == "force: Kpm'"
    # the filled contours span the plotted data (plot tests check data, not pixels)
    cs = next(c for c in fig.axes[0].get_children() if hasattr(c, "levels"))
    assert cs.levels[0] <= s.values["Kph"].min() and cs.levels[-1] >= s.values["Kph"].max()


# --- CLI ---------------------------------------------------------------------------------

def test_cli_json_surface(capsys):
    import json

    from hasctl.cli import main
    assert main(["fuzzy", "force", "--grid", "5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("e", "de", "Kph", "Kih", "Kdh", "Kpm", "Kim", "Kdm"):
        assert key in d
    # default force grid: the inputs' limits, Table 4's outermost peaks e_f = +-10, de_f = +-8
    assert d["e"] == [-10.0, -5.0, 0.0, 5.0, 10.0] and d["de"] == [-8.0, -4.0, 0.0, 4.0, 8.0]
    assert np.array(d["Kpm"]).shape == (5, 5) and d["n_limited_points"] == 0
    # centre of the grid is (0, 0): Table 3 (ZE, ZE) -> M of the K'_pm set = (0.92+0.95+0.97)/3
    assert d["Kpm"][2][2] == pytest.approx(2.84 / 3, abs=1e-12)
    # an explicit wider grid: e = +-15 and de = +-12 are outside [-10, 10] x [-8, 8], so
    # 25 - 3 * 3 points have a limited input
    assert main(["fuzzy", "force", "--grid", "5", "--json", "--e-range", "-15", "15",
                 "--de-range", "-12", "12"]) == 0
    assert json.loads(capsys.readouterr().out)["n_limited_points"] == 16
    assert main(["fuzzy", "position", "--grid", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    # Table 2's outermost peaks: e_p = +-10, de_p = +-50
    assert {"e", "de", "Kp", "Ki", "Kd"} <= set(d) and d["de"] == [-50.0, 0.0, 50.0]


def test_cli_at_and_errors(capsys, tmp_path):
    from hasctl.cli import main
    assert main(["fuzzy", "position", "--at", "2.5", "0"]) == 0
    out = capsys.readouterr().out
    # two rules of the hand-computed case above, each at strength 0.5
    assert "IF e_p is ZE AND de_p is ZE THEN M   strength 0.5000" in out
    assert "IF e_p is PS AND de_p is ZE THEN MB  strength 0.5000" in out and "Kp' =" in out
    assert main(["fuzzy", "position", "--grid", "1"]) == 2
    assert "--grid N = 1" in capsys.readouterr().err
    assert main(["fuzzy", "position", "--at", "nan", "0"]) == 2
    assert "--at E = nan is not finite" in capsys.readouterr().err
    png = tmp_path / "s.png"
    assert main(["fuzzy", "force", "--grid", "4", "--out", str(png)]) == 0
    assert png.stat().st_size > 0


# scikit-fuzzy's DeprecationWarning under numpy >= 2.4, as above
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_benchmark_script_quick(capsys):
    # the benchmark times scikit-fuzzy beside the compiled engine (the test extra)
    pytest.importorskip("skfuzzy.control", reason="benchmarks/bench_fuzzy.py compares "
                        "with scikit-fuzzy (and its networkx), not installed")
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_fuzzy.py"
    spec = importlib.util.spec_from_file_location("bench_fuzzy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--quick"]) == 0
    out = capsys.readouterr().out
    assert out.count("us/call") == 3 and out.count("ratio") == 3


def test_callable_from_numba_loop():
    # the simulation engine calls limit() and infer() from its own compiled loop with the
    # scheduler's read-only arrays; results must equal the Python-level evaluate()
    import numba

    @numba.njit
    def loop(e, de, lims, e_mf, de_mf, rules, stack):
        out = np.empty((stack.shape[0], e.shape[0]))
        n_lim = 0
        for k in range(e.shape[0]):
            x, le = limit(e[k], lims[0], lims[1])
            y, ld = limit(de[k], lims[2], lims[3])
            n_lim += le + ld
            for m in range(stack.shape[0]):
                out[m, k] = infer(x, y, e_mf, de_mf, rules, stack[m])
        return out, n_lim

    (a, b), (c, d) = FORCE.limits()
    e = np.linspace(-14.0, 14.0, 13)
    de = np.linspace(9.0, -9.0, 13)
    out, n_lim = loop(e, de, np.array([a, b, c, d]), FORCE.e_mf, FORCE.de_mf, FORCE.rules,
                      FORCE.stacked_outputs())
    for m, name in enumerate(FORCE.output_names):
        ev = FORCE.evaluate(e, de, name)
        assert np.array_equal(out[m], ev.values)           # same compiled core, bit-equal
        assert n_lim == ev.n_limited_e + ev.n_limited_de
    groups = FORCE.output_groups()
    assert [g[0] for g in groups] == [("Kph", "Kih", "Kdh", "Kim", "Kdm"), ("Kpm",)]
    assert [g[0] for g in POSITION.output_groups()] == [("Kp", "Ki", "Kd")]


def test_surface_without_limit_marks_non_finite():
    # e = +-15 is the foot of NB/PB: no rule fires there without limiting -> null + count
    s = POSITION.surface(n=3, limit=False)
    d = s.to_dict()
    assert d["Kp"][1][0] is None and d["Kp"][1][1] == pytest.approx(0.5, abs=1e-12)
    # every border point of the 3 x 3 grid has e or de at a foot (membership 0 for all
    # sets), so only the centre is finite, in each of the 3 outputs
    assert d["n_non_finite"] == 3 * 8 and d["limited"] is False
