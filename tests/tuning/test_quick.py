"""``hasctl tune --quick``: runs on every strategy, never writes a result worse than a
feasible start (or says so), and its ``Regenerate with:`` line regenerates the file."""

from __future__ import annotations

import shlex
import types
from pathlib import Path

import numpy as np
import pytest

from hasctl.cli import main
from hasctl.controllers.gains import HAND_TUNED
from hasctl.controllers.tuned import read_strategy_tuning, read_tuned_gains
from hasctl.tuning import run as tune_mod
from hasctl.tuning.settings import QUICK_SCENARIOS, TuneSettings


def _regenerate_line(path: Path) -> str:
    lines = path.read_text(encoding="utf-8").splitlines()
    i = next(k for k, t in enumerate(lines) if "Regenerate with:" in t)
    return lines[i + 1].lstrip("# ").strip()


def _without_date(path: Path) -> list[str]:
    return [t for t in path.read_text(encoding="utf-8").splitlines()
            if not t.startswith("date = ")]


def test_the_recorded_command_regenerates_the_quick_file(tmp_path, monkeypatch, capsys):
    first = tmp_path / "first.toml"
    assert main(["tune", "--quick", "--seed", "7", "--workers", "1", "--out", str(first)]) == 0
    cmd = _regenerate_line(first)
    # every setting that made it: the quick mode (budget and 1-s scenarios) and the seed
    assert cmd == "hasctl tune --quick --seed 7"
    _g, meta = read_tuned_gains(first)
    assert meta["command"] == cmd and "n_particles = 16, max_iter = 1" in meta["notes"]
    again = tmp_path / "again"
    again.mkdir()
    monkeypatch.chdir(again)
    argv = shlex.split(cmd)
    assert argv[0] == "hasctl"
    assert main(argv[1:] + ["--workers", "1"]) == 0   # workers change no number
    capsys.readouterr()
    # bit for bit except the date line
    assert _without_date(again / "pid_gains.toml") == _without_date(first)


def test_quick_params_are_recorded(tmp_path):
    from hasctl.commands.tune import register  # noqa: F401  (the CLI's own formatter)
    from hasctl.tuning.run import command_line
    s = TuneSettings(seed=3, gain_margin_db=6.5)
    assert command_line("classical", "high", s, quick=True, params_file="my p.toml") == \
        "hasctl tune --strategy classical --weight high --quick --seed 3 --gain-margin " \
        "6.5 --phase-margin 45 --params 'my p.toml'"
    assert command_line("intelligent", settings=TuneSettings(n_particles=4, max_iter=2),
                        all_dir="out") == \
        "hasctl tune --all --particles 4 --iterations 2 --seed 1576 --out-dir out"


def _res(feasible, cost):
    return types.SimpleNamespace(feasible=feasible, cost_best=cost if feasible else np.inf)


def _prob(x_start, ok):
    return types.SimpleNamespace(x_start=x_start, feasible=lambda x: ok, constraint="c")


@pytest.mark.parametrize("res, start_cost, prob, keep, says", [
    (_res(True, 2.0), 3.0, _prob(np.zeros(2), True), False, None),       # swarm better
    (_res(True, 3.0), 3.0, _prob(np.zeros(2), True), False, None),       # a tie: the swarm's
    (_res(True, 4.0), 3.0, _prob(np.zeros(2), True), True, "kept the starting point"),
    (_res(False, 0), 3.0, _prob(np.zeros(2), True), True, "no feasible point"),
    (_res(True, 4.0), 3.0, _prob(np.zeros(2), False), False, "does not meet the constraint"),
    (_res(True, 4.0), 3.0, _prob(None, True), False, "no point of the search space"),
    (_res(False, 0), 3.0, _prob(np.zeros(2), False), False, None),       # -> the error
])
def test_result_against_the_start(res, start_cost, prob, keep, says):
    got_keep, note = tune_mod._against_start(res, start_cost, prob)
    assert got_keep == keep
    assert (note is None) if says is None else (says in note)


def test_a_swarm_without_a_feasible_point_keeps_the_start(tmp_path, monkeypatch):
    real = tune_mod.pso_minimize

    def no_feasible(*a, **kw):     # the swarm's constraint rejects every candidate
        kw["constraint"] = lambda X: np.zeros(len(X), dtype=bool)
        return real(*a, **kw)

    monkeypatch.setattr(tune_mod, "pso_minimize", no_feasible)
    out = tmp_path / "p.toml"
    r = tune_mod.tune("pid", settings=TuneSettings(n_particles=2, max_iter=1), out=out,
                      workers=1, scenario=QUICK_SCENARIOS)
    assert r["kept_start"] and "no feasible point" in r["note"]
    g, meta = read_tuned_gains(out)
    # the hand-tuned start (10**log10 round-off: rel 1e-12)
    for loop in ("sha", "ema"):
        for k in ("kp", "ki", "kd"):
            assert getattr(getattr(g, loop), k) == pytest.approx(
                getattr(getattr(HAND_TUNED, loop), k), rel=1e-12)
    # its cost is the start's, the one printed as "cost at the starting point" (the same
    # runs up to the round-off of the gains: rel 1e-9)
    assert meta["cost"] == pytest.approx(r["cost_before"]["cost"], rel=1e-9)
    assert "kept the starting point" in meta["notes"]


@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["classical", "intelligent"])
def test_quick_runs_on_every_strategy(strategy, tmp_path, capsys):
    out = tmp_path / "t.toml"
    assert main(["tune", "--strategy", strategy, "--quick", "--workers", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    st, meta = read_strategy_tuning(out)
    assert meta["command"] == f"hasctl tune --strategy {strategy} --quick"
    start = float(meta["notes"].split("cost at the starting point = ")[1].split(";")[0])
    # never silently worse than its start: either not worse, or the file and output say so
    if meta["cost"] > start:
        assert "worse than the starting point" in meta["notes"]
        assert "worse than the starting point" in text


def test_quick_with_its_own_budget_is_refused(tmp_path, capsys):
    # --quick sets the budget: a --particles beside it would be silently ignored
    assert main(["--validate-only", "tune", "--quick", "--particles", "5", "--out",
                 str(tmp_path / "g.toml")]) == 2
    err = capsys.readouterr().err
    assert "--quick" in err and "--particles" in err and len(err.strip().splitlines()) == 1
