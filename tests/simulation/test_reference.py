"""The monitors' design-model reference (hasctl.simulation.reference), computed where runs
are prepared: compared with the design-model run made here directly with simulate()."""

from __future__ import annotations

import numpy as np
import pytest

from hasctl.controllers import get_strategy
from hasctl.controllers.design import DesignModel
from hasctl.parameters import TABLE5
from hasctl.plant.options import PlantOptions
from hasctl.plant.sensor_model import SensorModel
from hasctl.simulation import get_scenario, simulate
from hasctl.simulation.reference import reference_positions
from hasctl.simulation.scenarios import JerkLoad

SC = get_scenario("step").replace(duration=0.05, load=JerkLoad(enabled=False))


def test_reference_is_the_design_model_run_without_load_noise_or_fault():
    st = get_strategy("pid")
    design = DesignModel(TABLE5.replace(sha__damping=2.0 * TABLE5.sha.damping), PlantOptions())
    ref = reference_positions(SC.replace(monitor=True), st, design)
    direct = simulate(SC.replace(load=JerkLoad(enabled=False), sensors=SensorModel(),
                                 fault=None, monitor=False),
                      st, design.params, design.options, design=design)
    expected = np.column_stack([direct.raw("x_s"), direct.raw("x_m")])
    assert ref.shape == (SC.n_samples, 2)
    assert np.array_equal(ref, expected)
    assert not ref.flags.writeable
    # the design model matters: the plant's own model gives another reference
    own = reference_positions(SC.replace(monitor=True), st, DesignModel(TABLE5, PlantOptions()))
    assert not np.array_equal(own, ref)


def test_a_monitored_run_carries_its_reference_and_an_unmonitored_one_none():
    st = get_strategy("pid")
    on = simulate(SC.replace(monitor=True), st)
    off = simulate(SC, st)
    assert np.array_equal(on.job.reference, reference_positions(
        SC.replace(monitor=True), st, DesignModel(TABLE5, PlantOptions())))
    assert off.job.reference.shape == (1, 2) and not off.job.reference.any()


def test_the_old_path_warns():
    import hasctl.controllers.monitoring as monitoring
    with pytest.warns(DeprecationWarning, match="hasctl.simulation.reference"):
        f = monitoring.reference_positions
    assert f is reference_positions
