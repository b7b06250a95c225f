"""The strategy registry (hasctl.controllers.strategies): one table, read lazily.

Every named strategy is its structure with the values of its stored set; the stored files
are read when a strategy is first looked up, never when the package is imported. The
strategies are compared with ones built here independently, from the stored files and the
component flags.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from hasctl.controllers.gains import HAND_TUNED
from hasctl.controllers.strategies import REGISTRY, STRATEGIES, get_strategy
from hasctl.controllers.strategy import COMPONENTS, STRUCTURES
from hasctl.controllers.tuned_files import data_path, read_tuned_gains
from hasctl.errors import ParameterError

FLAGS = ("trajectory", "feedforward", "fuzzy", "force_loop", "ff_load")


def _read_file_strategy(protocol):
    # independent of the registry: the file's TOML onto the bare structures
    from hasctl.controllers.tuned import read_strategy_tuning
    return read_strategy_tuning(data_path("intelligent", protocol=protocol))[0]


def test_no_stored_file_is_read_when_the_package_is_imported():
    code = textwrap.dedent("""
        import tomllib
        reads = []
        for name in ("load", "loads"):
            real = getattr(tomllib, name)
            def spy(*a, _real=real, **k):
                reads.append(1)
                return _real(*a, **k)
            setattr(tomllib, name, spy)
        import hasctl.controllers
        import hasctl.controllers.strategies
        import hasctl.controllers.tuned
        import hasctl.simulation.engine
        before = len(reads)
        hasctl.controllers.STRATEGIES["pid"]
        print(before, len(reads))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0] == "0"              # nothing read at import
    assert int(out[1]) > 0            # the pid strategy's file read on first use


def test_the_registry_names_every_strategy_once_in_order():
    assert list(STRATEGIES) == list(REGISTRY)
    assert len(STRATEGIES) == len(REGISTRY) == len(set(REGISTRY))
    assert list(STRATEGIES)[:len(STRUCTURES)] == list(STRUCTURES)
    assert {"pid", "classical", "intelligent", "pid-hand-tuned", "intelligent-hand-tuned",
            "pid-step-only", "classical-step-only", "intelligent-step-only"} <= set(STRATEGIES)
    assert "nope" not in STRATEGIES
    with pytest.raises(KeyError):
        STRATEGIES["nope"]
    with pytest.raises(ParameterError, match="did you mean 'pid'"):
        get_strategy("pdi")


def test_each_strategy_is_its_structure_with_its_stored_values():
    pid_gains = read_tuned_gains(data_path("pid"))[0]
    fair = _read_file_strategy("fair")
    for name, st in STRATEGIES.items():
        assert st.name == name
        struct = STRUCTURES[REGISTRY[name][0]]
        assert tuple(getattr(st, f) for f in FLAGS) == tuple(getattr(struct, f) for f in FLAGS)
        assert st is STRATEGIES[name]         # built once, then kept
    assert STRATEGIES["pid"].gains == pid_gains
    assert STRATEGIES["pid-hand-tuned"].gains == HAND_TUNED
    assert STRATEGIES["intelligent-hand-tuned"].gains == HAND_TUNED
    for name in ("intelligent", "pid+fuzzy", "intelligent-no-ff"):
        st = STRATEGIES[name]
        assert (st.gains, st.ranges, st.scaling, st.force, st.trajectory_params) == (
            fair.gains, fair.ranges, fair.scaling, fair.force, fair.trajectory_params)
    step = _read_file_strategy("step-only")
    assert STRATEGIES["intelligent-step-only"] == step.replace(name="intelligent-step-only")
    step_pid = read_tuned_gains(data_path("pid", protocol="step-only"))[0]
    assert STRATEGIES["pid-step-only"].gains == step_pid
    assert STRATEGIES["classical-step-only"].gains == step_pid
    assert STRATEGIES["classical-step-only"].trajectory_params == step.trajectory_params
    assert STRATEGIES["intelligent"].components == COMPONENTS   # every component on
