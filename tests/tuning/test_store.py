"""Tests of the tuned-gain TOML store (hasctl.tuning.store)."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from hasctl.controllers import HAND_TUNED, GainSet, PIDGains, load_gains
from hasctl.controllers.gains import gains_from_dict
from hasctl.errors import ParameterError
from hasctl.tuning import pso_minimize, read_tuned_gains, write_tuned_gains

GAINS = GainSet(sha=PIDGains(91.25, 512.5, 0.0625, 800.0, "sha"),
                ema=PIDGains(6543.21, 30000.0, 1.5, 1200.0, "ema"),
                name="pso-tuned", source="")
META = {"cost_definition": 'ITAE [mrad s^2] + 0.1 * int |F_fight| dt [kN s], "step"',
        "command": "hasctl tune --seed 3", "parameter_names": ["a", "b"],
        "date": "2026-12-13T00:00:00Z", "notes": "line one\nline two\ttab \\ backslash"}


@pytest.fixture(scope="module")
def result():
    return pso_minimize(lambda X: np.sum((X - 0.25) ** 2, axis=1), [[-1.0, 1.0], [0.0, 2.0]],
                        seed=3, max_iter=8, n_particles=6)


def test_round_trip_keeps_gains_and_metadata_exactly(tmp_path, result):
    p = write_tuned_gains(tmp_path / "g" / "tuned.toml", GAINS, result, META)
    gains, meta = read_tuned_gains(p)
    assert gains.sha == GAINS.sha and gains.ema == GAINS.ema  # floats round-trip via repr
    # name from the file; source = the file, with how it was made in parentheses
    assert gains.name == "pso-tuned" and gains.source == f"{p} (hasctl tune)"
    assert meta["seed"] == 3 and meta["cost"] == result.cost_best
    assert meta["cost_definition"] == META["cost_definition"] and meta["notes"] == META["notes"]
    assert meta["command"] == "hasctl tune --seed 3" and meta["date"] == META["date"]
    assert meta["bounds"] == [[-1.0, 1.0], [0.0, 2.0]]
    assert meta["x_best"] == result.x_best.tolist()
    assert meta["n_iter"] == result.n_iter and meta["n_evaluations"] == result.n_evaluations
    assert meta["parameter_names"] == ["a", "b"]
    pso = meta["pso"]
    assert pso["variant"] == "constriction" and pso["n_particles"] == 6
    assert pso["c1"] == 2.05 and pso["w_start"] == result.settings["w_start"]
    # the same file is an ordinary gain file for load_gains (the [tuning] table is ignored)
    assert load_gains(p) == gains
    # and the regenerating command is visible at the top for a human reader
    assert "#   hasctl tune --seed 3" in p.read_text().splitlines()[2]


def test_plain_gain_file_still_rejects_unknown_keys():
    with pytest.raises(ParameterError, match="did you mean 'tuning'"):
        gains_from_dict({"tunning": {}})
    with pytest.raises(ParameterError, match=r"\[tuning\] must be a table"):
        gains_from_dict({"tuning": 3})


@pytest.mark.parametrize("meta, match", [
    ({"command": "x"}, "cost_definition"),
    ({"cost_definition": "c", "command": "  "}, "command"),
    ({"cost_definition": "c", "command": "x", "comand": "y"}, "did you mean 'command'"),
    ({"cost_definition": "c", "command": "x", "parameter_names": ["a"]}, "parameter_names"),
    ({"cost_definition": "c", "command": "x", "notes": 5}, "notes"),
])
def test_bad_metadata_rejected(tmp_path, result, meta, match):
    with pytest.raises(ParameterError, match=match):
        write_tuned_gains(tmp_path / "t.toml", GAINS, result, meta)
    assert not (tmp_path / "t.toml").exists()  # nothing half-written


def test_infeasible_result_is_not_stored(tmp_path):
    r = pso_minimize(lambda X: np.full(len(X), np.nan), [[0.0, 1.0]], max_iter=1)
    with pytest.raises(ParameterError, match="no feasible candidate"):
        write_tuned_gains(tmp_path / "t.toml", HAND_TUNED, r, META | {"parameter_names": ["a"]})


def test_failed_write_leaves_previous_file_intact(tmp_path, result, monkeypatch):
    p = write_tuned_gains(tmp_path / "t.toml", GAINS, result, META)
    before = p.read_text()
    with pytest.raises(ParameterError):
        write_tuned_gains(p, HAND_TUNED, result, META | {"scenario": 1})
    assert p.read_text() == before

    # an interruption in the middle of the write (after the temp file has data)
    import hasctl.fs as atomic

    def boom(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic.os, "fsync", boom)
    with pytest.raises(KeyboardInterrupt):
        write_tuned_gains(p, HAND_TUNED, result, META)
    monkeypatch.undo()
    assert p.read_text() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["t.toml"]  # no temp files left


def test_reading_incomplete_or_foreign_files(tmp_path, result):
    p = write_tuned_gains(tmp_path / "t.toml", GAINS, result, META)
    text = p.read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("kd = 1.5\n", ""))
    with pytest.raises(ParameterError, match=r"\[ema\] lacks kd"):
        read_tuned_gains(bad)
    bad.write_text(text.replace("seed = 3\n", 'seed = "3"\n'))
    with pytest.raises(ParameterError, match="tuning.seed"):
        read_tuned_gains(bad)
    bad.write_text(text.replace("n_iter = 8\n", ""))
    with pytest.raises(ParameterError, match="lacks 'n_iter'"):
        read_tuned_gains(bad)
    bad.write_text(text[: len(text) // 2] + "[[[")
    with pytest.raises(ParameterError, match="invalid TOML"):
        read_tuned_gains(bad)
    plain = tmp_path / "plain.toml"
    plain.write_text("[sha]\nkp = 1.0\n")
    with pytest.raises(ParameterError, match="no \\[tuning\\] table"):
        read_tuned_gains(plain)
    with pytest.raises(ParameterError, match="cannot be read"):
        read_tuned_gains(tmp_path / "missing.toml")
    bad.write_text(text.replace("kp = 91.25", "kp = -1.0"))
    with pytest.raises(ParameterError, match="gains.sha.kp"):
        read_tuned_gains(bad)
    # the written file is valid TOML in its own right (independent parser: tomllib)
    assert tomllib.loads(text)["tuning"]["pso"]["boundary"] == "reflect"
