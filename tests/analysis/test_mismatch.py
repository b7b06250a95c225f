"""Model-mismatch cases (hasctl.analysis.mismatch): what each case changes, that the
controller keeps the nominal design model, and how failed runs are recorded."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hasctl.analysis.load_rejection import INDUCED_METRICS, induced_metrics, run_pair
from hasctl.analysis.mismatch import (
    CASE_NAMES,
    MISMATCH_CASES,
    NOMINAL_DESIGN,
    evaluate_mismatch,
    get_case,
    mismatch_jobs,
)
from hasctl.controllers import STRATEGIES
from hasctl.controllers.design import DesignModel
from hasctl.errors import ParameterError, SimulationError
from hasctl.parameters import TABLE5
from hasctl.plant.layout import pack_parameters
from hasctl.plant.options import PlantOptions
from hasctl.simulation import SCENARIOS, JerkLoad, SerialExecutor, prepare

SHORT = SCENARIOS["step"].replace(
    name="short-step", duration=0.3,
    load=JerkLoad(start_time=0.1, rise_time=0.01, hold_time=0.05, fall_time=0.01))

# what each case changes, written out from the issue (section.field -> value)
EXPECTED = {
    "bulk-modulus-minus-30": {"sha.bulk_modulus": 8e8 * 0.7},
    "damping-x2": {"sha.damping": 1e4 * 2},
    "ema-inertia-plus-20": {"ema.rotor_inertia": 1.136e-3 * 1.2},
    "stiffness-minus-30": {"sha.connection_stiffness": 1e8 * 0.7,
                           "ema.connection_stiffness": 1e8 * 0.7},
    "flow-gain-minus-15": {"sha.flow_gain": 2.7 * 0.85},
    "orifice-valve": {},
    "air-load-spring": {"surface.aero_stiffness": 1e6},
}
EXPECTED_OPTIONS = {"orifice-valve": PlantOptions(valve_law="orifice")}


def test_names_are_the_fixed_list():
    assert CASE_NAMES == ("bulk-modulus-minus-30", "damping-x2", "ema-inertia-plus-20",
                          "stiffness-minus-30", "flow-gain-minus-15", "orifice-valve",
                          "air-load-spring")
    assert tuple(c.name for c in MISMATCH_CASES) == CASE_NAMES
    assert all(get_case(n).name == n for n in CASE_NAMES)
    with pytest.raises(ParameterError, match="did you mean 'damping-x2'"):
        get_case("damping-x3")


@pytest.mark.parametrize("name", CASE_NAMES)
def test_each_case_changes_exactly_its_field(name):
    case = get_case(name)
    changed = {}
    for section in ("sha", "ema", "surface"):
        got, nominal = getattr(case.params, section), getattr(TABLE5, section)
        for f in dataclasses.fields(nominal):
            if getattr(got, f.name) != getattr(nominal, f.name):
                changed[f"{section}.{f.name}"] = getattr(got, f.name)
    assert changed.keys() == EXPECTED[name].keys()
    for key, value in EXPECTED[name].items():
        assert changed[key] == pytest.approx(value, rel=1e-15)
    assert case.params.citation == TABLE5.citation
    assert case.options == EXPECTED_OPTIONS.get(name, PlantOptions())
    assert case.change and case.reason


def test_the_controller_keeps_the_nominal_design_model():
    nominal = DesignModel(TABLE5, PlantOptions())
    assert NOMINAL_DESIGN == nominal
    jobs = mismatch_jobs(["pid", "intelligent"], {"s": SHORT})
    assert [k for k, _j in jobs] == [(c, k, "s") for c in CASE_NAMES
                                     for k in ("pid", "intelligent")]
    for (c, _k, _s), job in jobs:
        packed = prepare(*job)            # what the compiled loop gets
        assert packed.design == nominal and packed.design_source == "strategy"
        assert np.array_equal(packed.d, pack_parameters(TABLE5, PlantOptions()))
        assert packed.params == get_case(c).params
        assert packed.options == get_case(c).options
        # the plant the loop simulates is the case's, so it differs from the design
        # (the orifice case only in its valve-law flag)
        assert not np.array_equal(packed.p, packed.d)


def test_a_strategy_with_its_own_design_is_refused():
    own = STRATEGIES["pid"].replace(design=DesignModel(TABLE5.replace(sha__damping=2e4)))
    with pytest.raises(ParameterError, match="own design model"):
        mismatch_jobs({"own": own}, ["step"])
    with pytest.raises(ParameterError, match="unknown"):
        mismatch_jobs(["pid"], ["step"], cases=["orifice"])
    with pytest.raises(ParameterError, match="list of case names"):
        mismatch_jobs(["pid"], ["step"], cases="orifice-valve")


def test_simulation_errors_become_status_rows(monkeypatch):
    import hasctl.simulation.batch as batch
    import hasctl.simulation.engine as engine

    real = engine.simulate

    def loaded_fails(scenario, strategy, params, *a, **k):
        if params.sha.damping != TABLE5.sha.damping:
            raise SimulationError("simulation diverged: state p_f became non-finite at "
                                  "t = 0.2 s")
        return real(scenario, strategy, params, *a, **k)

    def twin_fails(scenario, strategy, params, *a, **k):
        if not scenario.load.enabled and params.sha.bulk_modulus != TABLE5.sha.bulk_modulus:
            raise SimulationError("simulation diverged: state x_c became non-finite")
        return real(scenario, strategy, params, *a, **k)

    monkeypatch.setattr(batch, "simulate", loaded_fails)
    monkeypatch.setattr(engine, "simulate", twin_fails)
    out = evaluate_mismatch(["pid"], {"s": SHORT},
                            cases=["damping-x2", "bulk-modulus-minus-30", "air-load-spring"],
                            executor=SerialExecutor())
    assert list(out) == ["damping-x2", "bulk-modulus-minus-30", "air-load-spring"]
    assert out["damping-x2"]["pid"]["s"] == {
        "status": "simulation-error",
        "error": "simulation diverged: state p_f became non-finite at t = 0.2 s"}
    twin = out["bulk-modulus-minus-30"]["pid"]["s"]
    assert set(twin) == {"status", "error"} and twin["status"] == "simulation-error"
    assert "unloaded twin" in twin["error"] and "x_c" in twin["error"]
    ok = out["air-load-spring"]["pid"]["s"]
    assert ok["status"] == "ok"
    case = get_case("air-load-spring")
    pair = run_pair(SHORT, STRATEGIES["pid"], case.params, case.options,
                    design=DesignModel(TABLE5, PlantOptions()))
    assert {k: v for k, v in ok.items() if k != "status"} == {
        **pair[0].metrics(), **induced_metrics(*pair)}
    assert all(k in ok for k in INDUCED_METRICS)
