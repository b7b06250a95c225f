"""study.fair: the tuning spread, the component chain and the paired runs, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl.controllers import STRATEGIES
from hasctl.simulation import SCENARIOS, JerkLoad, SerialExecutor
from hasctl.study.fair import CONTRIBUTIONS, contributions, pair_spread, paired_results

M = ("a_kN", "b_mrad")


def _td(values):
    return {"step": {k: dict(zip(M, v, strict=True)) for k, v in values.items()}}


FAIR = _td({"pid": (4.0, 2.0), "classical": (1.0, 1.9), "intelligent": (0.9, 1.0)})
STEP = _td({"pid": (5.0, 2.0), "classical": (1.5, 1.95), "intelligent": (0.8, 1.4)})


def test_pair_spread_is_the_larger_protocol_change_of_the_two():
    s = pair_spread(FAIR, STEP, "pid", "classical", M)["step"]
    assert s["a_kN"] == max(abs(4.0 - 5.0), abs(1.0 - 1.5)) == 1.0
    assert s["b_mrad"] == pytest.approx(max(0.0, 0.05), abs=1e-15)   # 1.95 - 1.9 in binary
    bad = _td({"pid": (None, 2.0), "classical": (1.0, 1.9)})
    assert math.isnan(pair_spread(bad, STEP, "pid", "classical", M)["step"]["a_kN"])


def test_contributions_by_hand():
    rows = {(r["from"], r["to"], r["metric"]): r for r in contributions(FAIR, STEP, M)}
    assert len(rows) == len(CONTRIBUTIONS) * len(M)
    r = rows[("pid", "classical", "a_kN")]          # 4.0 -> 1.0, spread 1.0: meaningful
    assert (r["before"], r["after"], r["change"], r["spread"]) == (4.0, 1.0, -3.0, 1.0)
    assert r["meaningful"] and r["adds"] == "trajectory + feed-forward"
    r = rows[("pid", "classical", "b_mrad")]        # 2.0 -> 1.9, spread 0.05: meaningful
    assert r["meaningful"]
    r = rows[("classical", "intelligent", "a_kN")]  # 1.0 -> 0.9, spread max(0.5, 0.1)
    assert r["spread"] == 0.5 and not r["meaningful"]
    r = rows[("classical", "intelligent", "b_mrad")]   # 1.9 -> 1.0, spread 0.4: meaningful
    assert r["spread"] == pytest.approx(0.4) and r["meaningful"]


def test_paired_results_induced_metrics_from_the_two_logs():
    sc = SCENARIOS["step"].replace(duration=3.0, load=JerkLoad(start_time=1.0, hold_time=0.3))
    strategies = {"pid": STRATEGIES["pid"], "classical": STRATEGIES["pid+traj+ff"]}
    runs, mets = paired_results({"step": sc}, strategies, executor=SerialExecutor())
    from hasctl.analysis.load_rejection import unloaded_scenario
    from hasctl.simulation import simulate
    for k, st in strategies.items():
        loaded = runs["step"][k]
        twin = simulate(unloaded_scenario(sc), st)
        region = loaded.t >= sc.load.start_time
        r_c = loaded.params.surface.radius
        dev = np.max(np.abs(loaded.raw("x_c") - twin.raw("x_c"))[region]) / r_c * 1e3
        ff = lambda r: (r.raw("F_s") - r.raw("F_m")) / 1e3   # noqa: E731  F_fight [kN]
        fight = np.max(np.abs(ff(loaded) - ff(twin))[region])
        # the same samples and operations in another order: a few ulp of the peak
        assert mets["step"][k]["load_induced_deviation_mrad"] == pytest.approx(dev, rel=1e-12)
        assert mets["step"][k]["load_induced_force_fight_peak_kN"] == pytest.approx(
            fight, rel=1e-12)
        assert mets["step"][k]["initial_force_fight_peak_kN"] == loaded.metrics()[
            "initial_force_fight_peak_kN"]


def test_scheduler_noise_zero_without_noise_and_the_prediction_by_hand():
    from hasctl.plant.sensor_model import SensorModel
    from hasctl.simulation import simulate
    from hasctl.study.fair import SCHEDULED_GAINS, scheduler_noise
    sc = SCENARIOS["step"].replace(duration=0.5, load=JerkLoad(enabled=False))
    st = STRATEGIES["intelligent"]
    a = simulate(sc, st)
    same = scheduler_noise(a, simulate(sc, st))
    for g in SCHEDULED_GAINS:
        assert same[g]["jitter_rms_percent"] == 0.0 and same[g]["mean_change_percent"] == 0.0
    noisy = simulate(sc.replace(sensors=SensorModel.typical(1576)), st)
    r = scheduler_noise(a, noisy)
    assert all(r[g]["jitter_rms_percent"] > 0.0 for g in ("Kp_sha", "Kp_ema"))
    # by hand: sigma_eff = sqrt(2.5e-6^2 + (0.05 / 2^16)^2 / 12) m, Tustin at 1000 rad/s
    # and 10 kHz: a = 1.9 / 2.1, b = 2000 / 2.1 1/s
    sigma = math.sqrt(2.5e-6 ** 2 + (0.05 / 2 ** 16) ** 2 / 12)
    hand = st.scaling.g_de * sigma * (2000 / 2.1) * math.sqrt(2 / (1 + 1.9 / 2.1))
    assert r["de_noise_rms_predicted"] == pytest.approx(hand, rel=1e-12)
