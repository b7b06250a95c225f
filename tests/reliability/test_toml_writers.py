"""Every TOML the package writes reads back to the same data (hypothesis round trips).

The one writer (``hasctl._toml.dumps``, tomli-w) is driven with arbitrary strings
(control characters, quotes, backslashes, unicode) and floats (any finite value,
subnormals and extremes included), through each of the package's writers:
the generic ``dumps``, ``Strategy.to_toml``, ``Scenario.to_toml`` (with its ``[sensors]``),
``write_tuned_gains`` and ``write_intelligent_tuning``.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hasctl._toml import dumps
from hasctl.controllers import STRATEGIES, load_strategy
from hasctl.controllers.gains import GainSet, PIDGains
from hasctl.controllers.tuned import read_intelligent_tuning, read_tuned_gains
from hasctl.simulation import SCENARIOS, load_scenario
from hasctl.simulation.fault_spec import FAULT_KINDS
from hasctl.tuning import pso_minimize
from hasctl.tuning.store import write_intelligent_tuning, write_tuned_gains

from .conftest import TRIED

SET = settings(deadline=None, max_examples=60, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
TEXT = st.text(max_size=40)                    # any unicode scalar except surrogates
FLOAT = st.floats(allow_nan=False, allow_infinity=False)
GAIN = st.floats(min_value=0.0, max_value=1e12, allow_nan=False, allow_infinity=False)
KEY = st.text(min_size=1, max_size=12)
VALUE = st.one_of(TEXT, FLOAT, st.integers(-2**63, 2**63 - 1), st.booleans(),
                  st.lists(FLOAT, max_size=4), st.lists(TEXT, max_size=3))
DOC = st.recursive(st.dictionaries(KEY, VALUE, max_size=5),
                   lambda inner: st.dictionaries(KEY, st.one_of(VALUE, inner), max_size=4),
                   max_leaves=12)


@pytest.fixture(scope="module")
def pso_result():
    return pso_minimize(lambda X: np.sum(X ** 2, axis=1), [[-1.0, 1.0]] * 7, seed=1,
                        n_particles=4, max_iter=1)


@SET
@given(DOC, TEXT)
def test_dumps_round_trips_any_document(doc, header):
    text = dumps(doc, header=header)
    assert tomllib.loads(text) == doc
    TRIED["property: TOML writer round trip (documents)"] += 1


def test_dumps_refuses_non_finite():
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="not finite"):
            dumps({"a": {"b": [1.0, bad]}})


@SET
@given(name=TEXT, kp=GAIN, ki=GAIN, gname=TEXT, gsource=TEXT)
def test_strategy_toml_round_trips_strings_and_floats(tmp_path_factory, name, kp, ki, gname,
                                                      gsource):
    base = STRATEGIES["intelligent"]
    gains = GainSet(PIDGains(kp, ki, 0.01, 1000.0, "sha"), base.gains.ema, name=gname,
                    source=gsource)
    st_ = base.replace(name=name, gains=gains)
    f = tmp_path_factory.mktemp("s") / "s.toml"
    f.write_text(st_.to_toml(), encoding="utf-8")
    assert load_strategy(f) == st_
    TRIED["property: TOML writer round trip (strategy)"] += 1


@SET
@given(name=TEXT, amp=st.floats(-0.5, 0.5), f0=st.floats(1e-3, 50.0))
def test_scenario_toml_round_trips(tmp_path_factory, name, amp, f0):
    sc = SCENARIOS["sine"].replace(name=name, command=SCENARIOS["sine"].command.__class__(
        "sine", amplitude=amp, frequency=f0))
    f = tmp_path_factory.mktemp("c") / "c.toml"
    f.write_text(sc.to_toml(), encoding="utf-8")
    assert load_scenario(f) == sc
    TRIED["property: TOML writer round trip (scenario)"] += 1


@SET
@given(pos=st.floats(0.0, 0.025), force=st.floats(0.0, 5e4), q_pos=st.floats(0.0, 0.025),
       q_force=st.floats(0.0, 5e4), seed=st.integers(0, 2**63 - 1))
def test_scenario_sensors_toml_round_trips(tmp_path_factory, pos, force, q_pos, q_force,
                                           seed):
    from hasctl.plant.sensor_model import SensorModel
    sens = SensorModel(position_noise_rms=pos, force_noise_rms=force,
                       position_resolution=q_pos, force_resolution=q_force, seed=seed)
    sc = SCENARIOS["step"].replace(sensors=sens)
    f = tmp_path_factory.mktemp("n") / "n.toml"
    f.write_text(sc.to_toml(), encoding="utf-8")
    assert load_scenario(f) == sc
    TRIED["property: TOML writer round trip (scenario sensors)"] += 1


@SET
@given(kind=st.sampled_from(sorted(FAULT_KINDS)), frac=st.floats(0.0, 0.999),
       size=st.floats(-1.0, 1.0), monitor=st.booleans())
def test_scenario_fault_toml_round_trips(tmp_path_factory, kind, frac, size, monitor):
    from hasctl.simulation.fault_spec import Fault
    unit, bound = FAULT_KINDS[kind]
    base = SCENARIOS["step"]
    fault = Fault(kind, frac * base.duration, None if unit is None else size * bound, monitor)
    sc = base.replace(fault=fault)
    f = tmp_path_factory.mktemp("f") / "f.toml"
    f.write_text(sc.to_toml(), encoding="utf-8")
    assert load_scenario(f) == sc
    TRIED["property: TOML writer round trip (scenario fault)"] += 1


@SET
@given(notes=TEXT, command=TEXT.filter(lambda s: s.strip()), kp=GAIN, kd=GAIN)
def test_tuned_files_round_trip(tmp_path_factory, pso_result, notes, command, kp, kd):
    d = tmp_path_factory.mktemp("t")
    gains = GainSet(PIDGains(kp, 1.0, kd, 1000.0, "sha"), PIDGains(1.0, 2.0, 3.0, 500.0, "ema"),
                    name="pso-tuned")
    meta = {"cost_definition": "x", "command": command, "notes": notes, "scenario": "s",
            "parameter_names": [f"p{i}" for i in range(7)]}
    g, m = read_tuned_gains(write_tuned_gains(d / "g.toml", gains, pso_result, meta))
    assert (g.sha, g.ema) == (gains.sha, gains.ema)
    assert m["notes"] == notes and m["command"] == command
    intel = STRATEGIES["intelligent"].replace(gains=gains)
    p = write_intelligent_tuning(d / "i.toml", intel, pso_result, meta, np.zeros(7))
    s, m = read_intelligent_tuning(p)
    assert (s.gains.sha, s.ranges, s.force) == (gains.sha, intel.ranges, intel.force)
    assert m["notes"] == notes and m["command"] == command
    TRIED["property: TOML writer round trip (tuned files)"] += 1
