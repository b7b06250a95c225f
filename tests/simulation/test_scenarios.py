"""Scenarios, load shape, metrics definitions, result export."""

import csv
import math

import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.controllers.strategies import STRATEGIES
from hasctl.errors import ParameterError, SimulationError
from hasctl.simulation import SCENARIOS, JerkLoad, Scenario, load_scenario, simulate
from hasctl.simulation.load import load_force
from hasctl.simulation.metrics import compute_metrics

SHORT = SCENARIOS["step"].replace(duration=0.05, load=JerkLoad(start_time=0.02,
                                                                 hold_time=0.01))


def test_load_shape_hand_values():
    lp = JerkLoad(start_time=1.0, amplitude=1000.0, rise_time=0.1, hold_time=0.5,
                  fall_time=0.2).as_array()
    for t, f in [(0.9, 0.0), (1.05, 500.0), (1.3, 1000.0), (1.7, 500.0), (2.0, 0.0)]:
        assert abs(load_force(t, lp) - f) < 1e-9   # linear ramps, hand values


def test_scenario_validation():
    with pytest.raises(ParameterError, match="beyond the run's end"):
        SCENARIOS["step"].replace(duration=2.6)
    with pytest.raises(ParameterError, match="too low for this plant"):
        simulate(SHORT.replace(sample_rate=1000.0), STRATEGIES["pid"])
    with pytest.raises(ParameterError, match="command.kind"):
        SCENARIOS["step"].replace(command=SCENARIOS["step"].command.__class__(kind="stpe"))


def test_scenario_toml(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('base = "dynamic"\nname = "x"\nduration = 4.0\n[load]\namplitude = 100.0\n')
    sc = load_scenario(f)
    assert (sc.name, sc.duration, sc.load.amplitude, sc.command.kind) == ("x", 4.0, 100.0, "sine")
    f.write_text('[lod]\namplitude = 1.0\n')
    with pytest.raises(ParameterError, match="did you mean 'load'"):
        load_scenario(f)


def test_metrics_hand_computed():
    t = np.arange(10) * 0.1
    ref = np.full(10, 0.03)
    th = ref - np.where(t >= 0.5, 0.002, 0.001)       # 1 mrad before, 2 mrad after
    fight = np.where(t >= 0.5, -3000.0, 1000.0)
    z = np.zeros(10)
    m = compute_metrics(t, ref, th, fight, z, z, z, z, 0.5, np.zeros(2), ["lim_isv", "aw_sha"],
                        0.1)
    # exact hand values (binary round-off only)
    assert math.isclose(m["initial_force_fight_peak_kN"], 1.0)
    assert math.isclose(m["load_force_fight_peak_kN"], 3.0)
    assert math.isclose(m["load_max_deviation_mrad"], 2.0)
    assert math.isclose(m["tracking_error_rms_before_load_mrad"], 1.0)
    assert math.isclose(m["tracking_error_rms_after_load_mrad"], 2.0)
    assert math.isclose(m["force_fight_rms_kN"], math.sqrt((5 * 1 + 5 * 9) / 10))
    assert math.isclose(m["iae_mrad_s"], (5 * 1 + 5 * 2) * 0.1)


def test_result_csv_dict_plot(tmp_path):
    r = simulate(SHORT, STRATEGIES["pid"], log_every=10)
    assert r.t.size == 50   # 500 samples, every 10th
    path = r.to_csv(tmp_path / "r.csv")
    with open(path) as fh:
        header = next(csv.reader(fh))
    for col in ("t [s]", "theta_c [mrad]", "F_fight [kN]", "x_s [m]", "x_m [m]", "u_sv [A]"):
        assert col in header
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    j = header.index("theta_c [mrad]")
    np.testing.assert_allclose(data[:, j], r.raw("x_c") / TABLE5.surface.radius * 1e3,
                               rtol=1e-8)    # 9 significant digits in the CSV
    d = r.to_dict(series=False)
    assert "initial_force_fight_peak_kN" in d["metrics"]
    cplt = r.plot()
    line = cplt.axes[0, 0].lines[-1]
    np.testing.assert_allclose(line.get_ydata(), r.signal("theta_c"))


def test_divergence_raises():
    # destabilise the SHA loop with a huge derivative gain: the run must stop with the time
    bad = STRATEGIES["pid"].replace(gains=STRATEGIES["pid"].gains.__class__(
        sha=STRATEGIES["pid"].gains.sha.__class__(1e7, 0.0, 0.0, 1000.0, "sha")))
    from hasctl import PlantOptions
    # stopped at the physical envelope (hasctl.simulation.divergence), naming the time
    with pytest.raises(SimulationError, match=r"simulation diverged: \w+ = .* at t = .* "
                                              r"outside the physical envelope"):
        simulate(SCENARIOS["step"].replace(duration=1.0, load=JerkLoad(enabled=False)), bad,
                 options=PlantOptions(limits=False))


def test_scenario_type_check():
    with pytest.raises(ParameterError):
        Scenario(substeps=0)


def test_wall_time_cap():
    # a zero wall-time budget stops the run after its first chunk, naming the cap
    with pytest.raises(SimulationError, match="wall-time cap"):
        simulate(SCENARIOS["step"], STRATEGIES["pid"], max_wall_time=0.0)
    with pytest.raises(ParameterError, match="max_samples"):
        simulate(SCENARIOS["step"], STRATEGIES["pid"], max_samples=10)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_scenario_toml_round_trip(tmp_path, name):
    sc = SCENARIOS[name].replace(duration=4.0, substeps=3)
    f = tmp_path / "s.toml"
    f.write_text(sc.to_toml())
    assert load_scenario(f) == sc
