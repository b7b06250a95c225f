"""Interrupted work loses nothing (the generic layers that exist: PSO checkpoint/resume
and the one folder publisher, hasctl.output.publish). Counts in ``TRIED["interruption
cases"]``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hasctl.cli import main
from hasctl.output import publish
from hasctl.report import frequency as report_mod
from hasctl.tuning.pso import pso_minimize

from .conftest import TRIED


def _sphere(x):
    return np.sum((x - 0.3) ** 2, axis=1)


class _Interrupting:
    """cost_batch that raises KeyboardInterrupt on its n-th call (as Ctrl-C would)."""

    def __init__(self, n):
        self.n, self.calls = n, 0

    def __call__(self, x):
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return _sphere(x)


@pytest.mark.parametrize("stop_at", [1, 2, 7, 15])
def test_pso_interrupted_and_resumed_gives_the_same_answer(tmp_path, stop_at):
    kw = {"n_particles": 10, "max_iter": 20, "seed": 11, "patience": None}
    ref = pso_minimize(_sphere, [[-1.0, 1.0]] * 4, **kw)
    ck = tmp_path / "pso.json"
    with pytest.raises(KeyboardInterrupt):
        pso_minimize(_Interrupting(stop_at), [[-1.0, 1.0]] * 4, checkpoint=ck, **kw)
    if stop_at > 1:  # the checkpoint holds the best result so far
        state = json.loads(ck.read_text())
        assert state  # a complete JSON document, not a torn write
    res = pso_minimize(_sphere, [[-1.0, 1.0]] * 4, checkpoint=ck, resume=True, **kw)
    assert np.array_equal(res.x_best, ref.x_best) and res.cost_best == ref.cost_best
    assert res.to_dict()["history"] == ref.to_dict()["history"]
    TRIED["interruption cases"] += 1


def _previous_report(path):
    path.mkdir()
    (path / "frequency_response.md").write_text("# previous report\n")
    (path / "results.json").write_text('{"previous": true}\n')
    return {p.name: p.read_bytes() for p in path.iterdir()}


def _assert_intact(path, before):
    assert {p.name: p.read_bytes() for p in path.iterdir()} == before
    leftovers = [p.name for p in path.parent.iterdir() if p.name.startswith(f".{path.name}.")]
    assert not leftovers, leftovers


@pytest.mark.parametrize("exc", [KeyboardInterrupt, RuntimeError, OSError])
def test_report_interrupted_midway_keeps_the_previous_report(tmp_path, monkeypatch, exc):
    out = tmp_path / "report"
    before = _previous_report(out)

    def boom(study, figs, tmp, lines):
        # midway: the plant and loop figures are already in the temporary directory
        assert (tmp / "plant_bode.png").exists() and (tmp / "loops_bode_nyquist.png").exists()
        raise exc("interrupted")

    monkeypatch.setattr(report_mod, "_response_section", boom)
    with pytest.raises(exc):
        report_mod.write_frequency_report(out, quick=True)
    _assert_intact(out, before)
    TRIED["interruption cases"] += 1


def test_cli_frequency_interrupted_exits_130_and_keeps_the_previous_report(
        tmp_path, monkeypatch, capsys):
    out = tmp_path / "report"
    before = _previous_report(out)

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(report_mod, "_response_section", boom)
    assert main(["frequency", "--quick", "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip() == "hasctl frequency: interrupted"
    _assert_intact(out, before)
    TRIED["interruption cases"] += 1


def test_publish_failure_at_the_first_move_keeps_the_previous(tmp_path, monkeypatch):
    """The one folder publisher (hasctl.output.publish) moves the staged files into place
    only after all are written; a failure at the first move (e.g. a full disk) publishes
    nothing, and the staging folder and the lock are removed."""
    import os

    from hasctl import fs as io_mod
    out = tmp_path / "report"
    before = _previous_report(out)
    real = os.replace

    def flaky(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(io_mod.os, "replace", flaky)
    with pytest.raises(OSError, match="disk full"):
        with publish(out, "report") as tmp:
            (tmp / "results.json").write_text("{}")
    monkeypatch.setattr(io_mod.os, "replace", real)
    _assert_intact(out, before)
    TRIED["interruption cases"] += 1
