"""`hasctl tune`: reproducibility from the stored seed, stability constraint, failure counting,
checkpoint/resume, and the stored package data."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from hasctl.analysis.interconnect import closed_loop, closed_loop_poles, is_stable
from hasctl.cli import main
from hasctl.controllers import HAND_TUNED, get_strategy
from hasctl.controllers.tuned import (
    WEIGHTS,
    data_path,
    read_intelligent_tuning,
    tuned_intelligent,
    tuned_pid_gains,
)
from hasctl.errors import ParameterError, SimulationError
from hasctl.plant import Plant
from hasctl.simulation import batch, simulate
from hasctl.tuning import read_tuned_gains
from hasctl.tuning import run as tune_mod
from hasctl.tuning.problems import closed_loop_stable as _stable
from hasctl.tuning.run import DEFAULT_SETTINGS, TUNE_SCENARIO, TuneSettings, cost_terms, tune
from hasctl.tuning.store import convergence

# a short tuning scenario (load at 0.3 s for 0.1 s, 0.5 s run) keeps the PSO tests fast
SHORT = TUNE_SCENARIO.replace(name="short", duration=0.5, load=dataclasses.replace(
    TUNE_SCENARIO.load, start_time=0.3, hold_time=0.1))
SMALL = TuneSettings(n_particles=4, max_iter=2, seed=7, patience=8, tol=1e-4)


def _independent_cost(strategy, weight, scenario=SHORT):
    """The documented cost from one plain simulate() run, integrated here with numpy."""
    r = simulate(scenario, strategy)
    rc = r.params.surface.radius
    t = r.t
    e = 1e3 * np.abs(r.raw("x_r") - r.raw("x_c")) / rc  # [mrad]
    f = np.abs(r.raw("F_s") - r.raw("F_m")) / 1e3  # [kN]
    itae = np.sum(0.5 * ((t * e)[1:] + (t * e)[:-1]) * np.diff(t))
    iaf = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t))
    return itae + weight * iaf


def test_small_tune_regenerates_from_its_stored_seed(tmp_path):
    a = tmp_path / "a.toml"
    ra = tune("pid", settings=SMALL, out=a, workers=1, scenario=SHORT)
    gains, meta = read_tuned_gains(a)
    # regenerate from what the file says (seed and swarm settings), as `hasctl tune` does
    again = TuneSettings(n_particles=meta["pso"]["n_particles"],
                         max_iter=meta["pso"]["max_iter"], seed=meta["seed"],
                         patience=meta["pso"]["patience"], tol=meta["pso"]["tol"])
    b = tmp_path / "b.toml"
    tune("pid", settings=again, out=b, workers=1, scenario=SHORT)
    gains_b, meta_b = read_tuned_gains(b)
    # bit-identical gains: same seed, deterministic engine (the sources name the two files)
    assert gains_b.sha == gains.sha and gains_b.ema == gains.ema
    assert meta_b["cost"] == meta["cost"]
    # the file records the environment that wrote it, and this one is it: the check of the
    # stored fair files takes its bit-for-bit branch here
    from hasctl.provenance import environment
    assert meta["environment"] == environment() == meta_b["environment"]
    sa = get_strategy("pid").replace(gains=gains)
    sb = get_strategy("pid").replace(gains=gains_b)
    assert regeneration_differences(_optimum(sa, meta["cost"]), _optimum(sb, meta_b["cost"]),
                                    meta["environment"] == environment()) == []
    # the stored cost is the documented cost of the stored gains, integrated independently;
    # rtol 1e-9: same samples, only the summation order differs
    indep = _independent_cost(get_strategy("pid").replace(gains=gains), WEIGHTS["default"])
    assert meta["cost"] == pytest.approx(indep, rel=1e-9)
    res = ra["result"]
    # every candidate is accounted for: evaluated + rejected = swarm x (iterations + 1)
    assert res.n_evaluations + res.n_rejected == SMALL.n_particles * (res.n_iter + 1)
    assert "hasctl tune --particles 4 --iterations 2 --seed 7" == meta["command"]
    # the convergence history is stored: one best cost per iteration, never increasing
    # (global best), ending at the stored cost
    hist = convergence(meta)
    assert hist.size == res.n_iter + 1 and np.all(np.diff(hist) <= 0)
    assert hist[-1] == meta["cost"]


def test_stability_constraint_matches_interconnected_closed_loop():
    plant = Plant()
    lin = plant.linear()
    cases = [HAND_TUNED,
             dataclasses.replace(HAND_TUNED, sha=dataclasses.replace(HAND_TUNED.sha, kp=8e4)),
             dataclasses.replace(HAND_TUNED, ema=dataclasses.replace(HAND_TUNED.ema, kp=0.0,
                                                                     ki=0.0, kd=0.0))]
    verdicts = []
    for g in cases:
        # independent assembly: python-control interconnect of plant and both PIDs
        ref = is_stable(closed_loop_poles(closed_loop(plant, g)))
        assert _stable(lin, g) == ref
        verdicts.append(ref)
    assert verdicts[0] is True and False in verdicts  # the check can say both


def test_diverged_run_costs_inf_and_is_counted(monkeypatch, tmp_path):
    d = cost_terms(SimulationError("simulation diverged: state x_s became non-finite at "
                                   "t = 0.1 s"), 1.0)
    assert math.isinf(d["cost"]) and "diverged" in d["failed"]
    real = batch.simulate
    calls = {"n": 0}

    def flaky(*a, **k):
        calls["n"] += 1
        if calls["n"] % 3 == 0:  # every third run "diverges"
            raise SimulationError("simulation diverged (injected)")
        return real(*a, **k)
    monkeypatch.setattr(batch, "simulate", flaky)
    r = tune("pid", settings=SMALL, out=False, workers=1, scenario=SHORT)
    res = r["result"]
    assert r["n_failed"] > 0
    # every injected failure inside the swarm shows up as a non-finite cost, none dropped
    # (n_failed counts only the swarm's runs, not the start/best re-evaluations)
    assert res.n_nonfinite == r["n_failed"]
    assert res.n_evaluations + res.n_rejected == SMALL.n_particles * (res.n_iter + 1)


def test_checkpoint_resume_gives_the_uninterrupted_result(monkeypatch, tmp_path):
    ref = tune("pid", settings=SMALL, out=False, workers=1, scenario=SHORT)["result"]
    real = batch.run_job
    calls = {"n": 0}

    def interrupt(job):
        calls["n"] += 1
        if calls["n"] == 7:  # inside iteration 1 (start point + 4 initial + 2)
            raise KeyboardInterrupt
        return real(job)
    ck = tmp_path / "ck.json"
    monkeypatch.setattr(batch, "run_job", interrupt)
    with pytest.raises(KeyboardInterrupt):
        tune("pid", settings=SMALL, out=False, workers=1, scenario=SHORT, checkpoint=ck)
    monkeypatch.setattr(batch, "run_job", real)
    res = tune("pid", settings=SMALL, out=False, workers=1, scenario=SHORT, checkpoint=ck,
               resume=True)["result"]
    assert np.array_equal(res.x_best, ref.x_best) and res.cost_best == ref.cost_best


def test_stored_files_are_what_hasctl_tune_regenerates():
    from hasctl.controllers.tuned import read_strategy_tuning, tuned_classical
    for tag in WEIGHTS:
        _g, meta = read_tuned_gains(data_path("pid", tag))
        strat, imeta = read_intelligent_tuning(data_path("intelligent", tag))
        for m in (meta, imeta):
            assert m["seed"] == DEFAULT_SETTINGS.seed
            assert m["pso"]["n_particles"] == DEFAULT_SETTINGS.n_particles
            assert m["pso"]["max_iter"] == DEFAULT_SETTINGS.max_iter
            assert f"weight_ff = {WEIGHTS[tag]:g}" in m["cost_definition"] + m["notes"]
        expect = "hasctl tune" + ("" if tag == "default" else f" --weight {tag}")
        assert meta["command"] == expect
        assert imeta["command"] == expect.replace("tune", "tune --strategy intelligent", 1)
        assert strat.fuzzy and strat.force_loop and strat.trajectory and strat.feedforward
        if tag == "default":
            # the fair protocol: two scenarios; the intelligent ranges are centred on the
            # tuned classical gains (the protocol's tuning order)
            _c, cmeta = read_strategy_tuning(data_path("classical"))
            for m in (meta, cmeta, imeta):
                assert m["scenario"] == "tune-step + tune-dynamic"
            assert cmeta["command"] == "hasctl tune --strategy classical"
            assert strat.gains.to_dict()["sha"] == tuned_classical().gains.to_dict()["sha"]
        else:
            # the sensitivity weights keep their step-only-protocol files, centred on the
            # tuned PID gains of the same weight
            assert meta["scenario"] == imeta["scenario"] == "tune-step"
            assert strat.gains.to_dict()["sha"] == tuned_pid_gains(tag).to_dict()["sha"]


def test_stored_default_cost_matches_a_fresh_simulation():
    from hasctl.controllers.tuned import read_strategy_tuning, tuned_classical
    from hasctl.tuning.settings import TUNE_DYNAMIC
    _g, meta = read_tuned_gains(data_path("pid"))
    strat = get_strategy("pid").replace(gains=tuned_pid_gains())

    def fair(st):
        # the fair cost, both scenarios with weight 1, each integrated here with numpy
        return (_independent_cost(st, 1.0, TUNE_SCENARIO)
                + _independent_cost(st, 1.0, TUNE_DYNAMIC))
    # rtol 1e-9: the same deterministic runs, integrated with numpy here
    assert meta["cost"] == pytest.approx(fair(strat), rel=1e-9)
    _c, cmeta = read_strategy_tuning(data_path("classical"))
    assert cmeta["cost"] == pytest.approx(fair(tuned_classical()), rel=1e-9)
    _s, imeta = read_intelligent_tuning(data_path("intelligent"))
    assert imeta["cost"] == pytest.approx(fair(tuned_intelligent()), rel=1e-9)


def test_package_data_is_declared_for_wheels():
    with open(data_path("pid").parents[2].parent / "pyproject.toml", "rb") as f:
        cfg = tomllib.load(f)
    assert "data/*.toml" in cfg["tool"]["setuptools"]["package-data"]["hasctl"]


def test_bad_tags_are_rejected():
    with pytest.raises(ParameterError, match="weight tag 'hgih'.*high"):
        data_path("pid", "hgih")
    with pytest.raises(ParameterError, match="allowed: pid, classical, intelligent"):
        tune_mod.tune("fuzzy", out=False)


def test_cli_tune_small(tmp_path, capsys):
    out = tmp_path / "g.toml"
    assert main(["tune", "--particles", "2", "--iterations", "1", "--workers", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "evaluations" in text and str(out) in text
    g, meta = read_tuned_gains(out)
    assert meta["command"] == f"hasctl tune --particles 2 --iterations 1 --seed " \
                              f"{DEFAULT_SETTINGS.seed}"


# The stored tuned files across environments. A file's [tuning.environment] is the
# numerical environment that wrote it (hasctl.provenance.environment(): Python, numpy, scipy,
# numba, llvmlite, python-control, the CPU model and the CPU features LLVM compiles for).
# Where the running environment is equal to it, the same code must regenerate the file bit
# for bit; elsewhere the PSO runs the same seed through cost and constraint evaluations whose
# last bits differ, and the result may only be as close as the PSO reproduces across
# environments: REGEN_RTOL, relative, per quantity. Measured 2026-12-24 (AMD EPYC, the one CPU
# model here) by regenerating both fair files with `tune(side, out=False, workers=2)` in
# three environments: numpy 1.26.4 / scipy 1.11.4 / numba 0.59.1 / control 0.10.1 (the
# oldest allowed), numpy 2.4.6 / scipy 1.17.1 / numba 0.68.1 / control 0.10.2 (the newest),
# and the newest with older-CPU code paths forced (OPENBLAS_CORETYPE=Prescott,
# NUMBA_CPU_NAME=generic, NPY_DISABLE_CPU_FEATURES=X86_V3, GLIBC_TUNABLES=glibc.cpu.hwcaps=
# -AVX2,-FMA). Every run took the same PSO path (the same best positions, evaluation and
# rejection counts); the optimum's cost moved by up to 2.2e-14 (pid, forced CPU paths; 0
# between the oldest and the newest and against the stored files), the gains by up to
# 1.6e-16 (one ulp: the stored classical sha.kp, written on the authors' machine, against
# all three). Tolerances x46 and x60. A run that takes another PSO path (a candidate's
# feasibility decided differently at the margin constraint) ends far outside these: that
# is a finding about the stored set's reproducibility, not noise.
REGEN_RTOL = {"cost": 1e-12, "gains": 1e-14}


def regeneration_differences(stored: dict, new: dict, same_environment: bool) -> list[str]:
    """What differs between a stored optimum and a regenerated one, beyond what is allowed.

    ``stored`` and ``new``: ``{"cost": float, "values": {name: float}}`` (the gains and
    trajectory parameters, flattened). Bit for bit in the same environment, else within
    ``REGEN_RTOL`` (the cost within ``"cost"``, every value within ``"gains"``).
    """
    bad = []
    if set(stored["values"]) != set(new["values"]):
        return [f"parameters {sorted(stored['values'])} -> {sorted(new['values'])}"]
    pairs = [("cost", stored["cost"], new["cost"], REGEN_RTOL["cost"])]
    pairs += [(k, stored["values"][k], new["values"][k], REGEN_RTOL["gains"])
              for k in sorted(stored["values"])]
    for name, a, b, rtol in pairs:
        if same_environment:
            if a != b:
                bad.append(f"{name}: {a!r} -> {b!r} (same environment: must be bit for bit)")
        elif not abs(a - b) <= rtol * max(abs(a), abs(b)):
            bad.append(f"{name}: {a!r} -> {b!r} (rel {abs(a - b) / max(abs(a), abs(b)):.3g} "
                       f"> {rtol:g})")
    return bad


def _optimum(strategy, cost) -> dict:
    values = {f"{side}.{k}": v for side in ("sha", "ema")
              for k, v in strategy.gains.to_dict()[side].items() if isinstance(v, float)}
    if strategy.trajectory:
        values.update({f"trajectory.{k}": v for k, v in
                       strategy.trajectory_params.to_dict().items()})
    return {"cost": cost, "values": values}


def test_regeneration_check_is_bit_exact_in_the_same_environment_only():
    # the check itself can fail: one ulp is too much where the environment is the same,
    # not elsewhere; beyond REGEN_RTOL is too much everywhere
    stored = {"cost": 15.668671202923438, "values": {"sha.kp": 229.7111349478667}}
    ulp = {"cost": math.nextafter(stored["cost"], 1e9), "values": dict(stored["values"])}
    assert regeneration_differences(stored, stored, True) == []
    assert regeneration_differences(stored, ulp, True) != []
    assert regeneration_differences(stored, ulp, False) == []
    far = {"cost": stored["cost"], "values": {"sha.kp": 229.7111349478667
                                              * (1 + 3 * REGEN_RTOL["gains"])}}
    assert regeneration_differences(stored, far, False) != []
    far = {"cost": stored["cost"] * (1 + 3 * REGEN_RTOL["cost"]), "values": stored["values"]}
    assert regeneration_differences(stored, far, False) != []


def test_the_environment_fingerprint_tells_environments_apart():
    from hasctl.provenance import ENVIRONMENT_LIBRARIES, environment
    env = environment()
    assert env == environment() and env is not environment()  # stable, a fresh copy
    assert set(ENVIRONMENT_LIBRARIES) <= set(env) and {"cpu", "llvm_cpu", "python"} <= set(env)
    assert all(isinstance(v, str) and v for v in env.values())  # TOML-ready
    import numpy
    assert env["numpy"] == numpy.__version__
    assert {**env, "numpy": "1.0"} != env


@pytest.mark.slow
@pytest.mark.parametrize("side", ["pid", "classical"])
def test_fair_stored_files_regenerate(side):
    """`hasctl tune` of the stored seed and budget gives the stored optimum: bit for bit where
    the environment is the one that wrote the file, within the PSO's cross-environment
    reproducibility elsewhere (REGEN_RTOL; the intelligent file, 3 min, is checked the same
    way by `hasctl tune --all --out-dir DIR`: docs/tuning.md)."""
    from hasctl.controllers.tuned import read_strategy_tuning
    from hasctl.provenance import environment
    meta = (read_tuned_gains(data_path("pid"))[1] if side == "pid"
            else read_strategy_tuning(data_path("classical"))[1])
    r = tune(side, out=False, workers=2)
    same = meta.get("environment") == environment()
    bad = regeneration_differences(_optimum(get_strategy(side), meta["cost"]),
                                   _optimum(r["strategy"], r["result"].cost_best), same)
    assert not bad, (f"stored environment {meta.get('environment')}, this one "
                     f"{environment()}:\n" + "\n".join(bad))
