"""Every file ``hasctl tune`` writes (the stored ``src/hasctl/data`` files) is a valid
``--strategy`` file: ``load_strategy`` reads it to the strategy the tuned readers give."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hasctl.cli import main
from hasctl.controllers.strategies import load_strategy, structure
from hasctl.controllers.tuned import read_strategy_tuning, read_tuned_gains

DATA = Path(__file__).resolve().parents[2] / "src" / "hasctl" / "data"
GAIN_FILES = sorted(DATA.glob("*_gains*.toml"))        # pid_gains*.toml, solo_gains.toml
STRATEGY_FILES = sorted(DATA.glob("*_tuning*.toml"))   # classical, intelligent (+ weights)


def test_the_stored_files_are_found():
    assert {p.name for p in GAIN_FILES} >= {"pid_gains.toml", "pid_gains_low.toml",
                                             "pid_gains_high.toml", "solo_gains.toml"}
    assert {p.name for p in STRATEGY_FILES} >= {"classical_tuning.toml",
                                                 "intelligent_tuning.toml"}


@pytest.mark.parametrize("path", GAIN_FILES, ids=lambda p: p.name)
def test_a_gain_file_is_the_pid_strategy_with_its_gains(path):
    st = load_strategy(path)
    if path.name == "solo_gains.toml":         # no complete [tuning] record: read directly
        from hasctl.controllers.gains import load_gains
        gains = load_gains(path)                # (names its file as its source)
    else:
        gains, _meta = read_tuned_gains(path)
    assert st.gains.to_dict() == gains.to_dict()   # exact: the same TOML floats
    bare = structure("pid")
    assert (st.trajectory, st.feedforward, st.fuzzy, st.force_loop) == \
        (bare.trajectory, bare.feedforward, bare.fuzzy, bare.force_loop)


@pytest.mark.parametrize("path", STRATEGY_FILES, ids=lambda p: p.name)
def test_a_tuned_strategy_file_reads_as_the_tuned_reader_does(path):
    st = load_strategy(path)
    ref, _meta = read_strategy_tuning(path)
    # the same controller, value for value (to_toml holds every setting, not the sources)
    assert st.to_toml() == ref.to_toml()
    assert st.gains.to_dict() == ref.gains.to_dict()


def test_cli_simulates_a_tuned_file(capsys):
    assert main(["simulate", "--strategy", str(DATA / "pid_gains.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["strategy"] == "pid" and out["gains"]["name"] == "pso-tuned"
    assert "pid_gains.toml" in out["gains"]["source"]
