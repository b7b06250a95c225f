"""Realistic sensors (:class:`hasctl.plant.sensor_model.SensorModel`, the scenario's
``sensors``): the levels, the statistics of the measured-minus-true signal, quantisation,
seeding, the ideal default, what the controller and the plant see, the TOML table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from hasctl.controllers.kernels.layout import N_OUT, O_USV
from hasctl.controllers.strategies import STRATEGIES
from hasctl.errors import ParameterError
from hasctl.plant.layout import N_MEAS
from hasctl.plant.sensor_model import SENSOR_CHANNELS, SensorModel, noise_samples
from hasctl.simulation import SCENARIOS, JerkLoad, load_scenario, simulate

TYP = SensorModel.typical(seed=7)
STEP = SCENARIOS["step"]
SHORT = STEP.replace(duration=0.3, load=JerkLoad(start_time=0.1, hold_time=0.1))


@pytest.fixture(scope="module")
def noisy_pid():
    """A full 5-s PID step (50 000 samples) with the typical sensors, full-rate log."""
    return simulate(STEP.replace(sensors=TYP), STRATEGIES["pid"])


@pytest.fixture(scope="module")
def ideal_pid():
    return simulate(STEP, STRATEGIES["pid"])


def test_typical_levels_are_the_protocol_values():
    # the protocol's numbers, written out independently of the preset's formulas
    assert TYP.position_noise_rms == pytest.approx(2.5e-6, rel=1e-12)   # 0.01 % of 25 mm
    assert TYP.force_noise_rms == pytest.approx(10.0, rel=1e-12)        # 0.02 % of 50 kN
    assert TYP.position_resolution == pytest.approx(0.050 / 65536, rel=1e-12)  # 0.763 um
    assert TYP.force_resolution == pytest.approx(100e3 / 65536, rel=1e-12)    # 1.53 N
    dens_x, dens_f = TYP.density(10_000.0)
    # 2.5e-6 / sqrt(5000) = 3.54e-8 m/sqrt(Hz), 10 / sqrt(5000) = 0.141 N/sqrt(Hz) (hand)
    assert dens_x == pytest.approx(3.5355e-8, rel=1e-4)
    assert dens_f == pytest.approx(0.14142, rel=1e-4)
    assert SensorModel().ideal and not TYP.ideal
    assert STEP.sensors == SensorModel()      # the default scenario has ideal sensors


def _chi2_rms_bounds(n, p=1e-6):
    """Two-sided bounds of a sample RMS / true RMS for n Gaussian samples (each side has
    probability p of a false failure): sqrt(chi2_{p}(n) / n), sqrt(chi2_{1-p}(n) / n)."""
    return (math.sqrt(stats.chi2.ppf(p, n) / n), math.sqrt(stats.chi2.isf(p, n) / n))


@pytest.mark.parametrize("c", range(4), ids=SENSOR_CHANNELS)
def test_measured_minus_true_has_the_documented_rms_and_is_white(noisy_pid, c):
    name = SENSOR_CHANNELS[c]
    err = noisy_pid.measured(name) - noisy_pid.raw(name)
    n = err.size
    assert n == 50_000
    sigma = TYP.rms[c]
    q = TYP.quanta[c]
    # noise then rounding: the rounding error is ~uniform on [-q/2, q/2] and independent of
    # the noise (q = 0.3 sigma and 0.15 sigma), so the variance is sigma^2 + q^2 / 12
    # (Sheppard): 2.5097e-6 m and 10.0097 N
    expect = math.sqrt(sigma**2 + q**2 / 12)
    lo, hi = _chi2_rms_bounds(n)     # +-2.2 % at n = 50 000 (false-failure odds 2e-6)
    rms = float(np.sqrt(np.mean(err**2)))
    assert lo * expect <= rms <= hi * expect, (name, rms, expect)
    # the bounds are tight enough to tell the levels from a wrong one: 0.7 sigma or
    # 1.4 sigma (a factor sqrt 2 slip, e.g. a density read as an RMS) fails
    assert hi < 1.05 and lo > 0.95
    # zero mean: |mean| <= 5 sigma / sqrt(n) (false-failure odds 6e-7)
    assert abs(err.mean()) <= 5 * expect / math.sqrt(n)
    # white: the lag-1 autocorrelation of n white samples is ~N(0, 1/n): within 4/sqrt(n)
    # (odds 6e-5); a low-passed noise (e.g. a per-chunk or a held sample) would be ~1
    e0 = err - err.mean()
    r1 = float(np.dot(e0[1:], e0[:-1]) / np.dot(e0, e0))
    assert abs(r1) <= 4 / math.sqrt(n), (name, r1)


def test_channels_are_independent(noisy_pid):
    """Pairwise correlation of the four noise columns within 4/sqrt(n) (~N(0, 1/n) for
    independent white samples); a shared stream (the same draws on two channels) gives 1."""
    noise = noisy_pid.job.sensor_noise
    n = noise.shape[0]
    cor = np.corrcoef(noise.T)
    off = cor[~np.eye(4, dtype=bool)]
    assert np.all(np.abs(off) <= 4 / math.sqrt(n)), cor


@pytest.mark.parametrize("c", range(4), ids=SENSOR_CHANNELS)
def test_measurements_are_multiples_of_the_step(noisy_pid, c):
    m = noisy_pid.measured(SENSOR_CHANNELS[c])
    k = m / TYP.quanta[c]
    # floor(v / q + 0.5) * q divided by q again: an integer to within a few ulp of |k|
    # (|k| < 2^16 here, so 1e-9 is ~1e4 ulp of margin, yet far below a half step)
    assert np.max(np.abs(k - np.round(k))) < 1e-9
    # the rounding is to nearest: |measured - (true + noise)| <= q / 2 (+ rounding slack)
    noisy = noisy_pid.raw(SENSOR_CHANNELS[c]) + noisy_pid.job.sensor_noise[:, c]
    assert np.max(np.abs(m - noisy)) <= 0.5 * TYP.quanta[c] * (1 + 1e-9)


def test_noise_is_a_function_of_seed_channel_and_sample():
    a = noise_samples(TYP, 1000)
    b = noise_samples(TYP, 3000)[:1000]        # a longer run: the same first samples
    assert np.array_equal(a, b)
    c = noise_samples(TYP.replace(seed=8), 1000)
    assert not np.any(a == c)
    # the force level scales only the force columns: the positions keep their draws
    d = noise_samples(TYP.replace(force_noise_rms=20.0), 1000)
    assert np.array_equal(a[:, :2], d[:, :2]) and np.array_equal(2 * a[:, 2:], d[:, 2:])
    # channel c of seed s is rms x the draws of default_rng([s, c]) (the documented rule)
    z = np.random.default_rng([7, 2]).standard_normal(1000)
    assert np.array_equal(a[:, 2], 10.0 * z)


def test_same_seed_same_run_other_seed_other_run():
    sc = SHORT.replace(sensors=TYP)
    a = simulate(sc, STRATEGIES["intelligent"])
    b = simulate(sc, STRATEGIES["intelligent"])
    c = simulate(sc.replace(sensors=TYP.replace(seed=8)), STRATEGIES["intelligent"])
    assert np.array_equal(a.log, b.log) and a.metrics() == b.metrics()
    assert not np.array_equal(a.log, c.log)
    assert a.metrics()["effort_ema_rms_V"] != c.metrics()["effort_ema_rms_V"]


def test_ideal_sensors_are_bit_identical_to_the_default(ideal_pid):
    """An explicit ideal model (any seed) runs exactly the default loop (the golden master
    pins the default: ``python tests/golden/golden_master.py --check``)."""
    r = simulate(STEP.replace(sensors=SensorModel(seed=12345)), STRATEGIES["pid"])
    assert np.array_equal(r.log, ideal_pid.log)
    assert r.metrics() == ideal_pid.metrics()
    assert ideal_pid.job.sensors_on == 0 and ideal_pid.job.sensor_noise.shape == (1, 4)
    for name in SENSOR_CHANNELS:
        assert np.array_equal(ideal_pid.measured(name), ideal_pid.raw(name))


@pytest.mark.parametrize("name", ["pid", "intelligent"])
def test_the_controller_reads_exactly_the_noisy_measurements(name):
    """Replay the controller in Python from the log: fed the measurements that
    :meth:`measured` reconstructs (true + noise, quantised), it gives the logged commands
    bit for bit; fed the true values it does not (the noise reached the controller)."""
    from hasctl.controllers.kernels.step import controller_step
    r = simulate(SHORT.replace(sensors=TYP), STRATEGIES[name])
    job = r.job
    meas = np.column_stack([r.measured(n) for n in SENSOR_CHANNELS])
    vel = np.column_stack([r.raw("v_s"), r.raw("v_m")])

    def replay(y4):
        cs = job.cs0.copy()
        out = np.zeros(N_OUT)
        y = np.zeros(N_MEAS)
        u = np.empty(r.log.shape[0])
        for k in range(r.log.shape[0]):
            y[:4] = y4[k]
            y[4], y[5] = vel[k]
            controller_step(job.cmd[k], y, job.d, job.cp, cs, *job.tables, out)
            u[k] = out[O_USV]
        return u

    u_log = r.raw("u_sv")
    assert np.array_equal(replay(meas), u_log)
    true = np.column_stack([r.raw(n) for n in SENSOR_CHANNELS])
    assert not np.array_equal(replay(true), u_log)


def test_the_plant_state_gets_the_noise_only_through_the_loop(noisy_pid, ideal_pid):
    """Position noise enters the loop like a command error: the surface follows it through
    the closed-loop map T from x_ref to x_c, so the RMS change of x_c is
    sigma sqrt(2 B / f_s) per sensor (B = noise bandwidth of T, f_s = 10 kHz). With
    B <= 250 Hz (generous: the position loops close at tens of Hz and the plant cannot
    follow kHz noise) and the two sensors adding: RMS <= sigma sqrt(2 x 2 x 250 / 1e4)
    = 0.32 sigma = 0.79 um. Noise added to the true state instead would move it by at
    least sigma = 2.5 um RMS."""
    sigma = TYP.position_noise_rms
    bound = sigma * math.sqrt(2 * 2 * 250 / 10_000)
    for name in ("x_c", "x_s", "x_m"):
        d = noisy_pid.raw(name) - ideal_pid.raw(name)
        rms = float(np.sqrt(np.mean(d**2)))
        assert 0.0 < rms <= bound, (name, rms, bound)
    # the step's metrics move by a few parts in 1e3 at most (measured: 1e-4 relative): the
    # 30 mrad response is ~3000x the noise
    a, b = noisy_pid.metrics(), ideal_pid.metrics()
    assert b["iae_mrad_s"] == pytest.approx(a["iae_mrad_s"], rel=1e-2)


# ------------------------------------------------------------------------- TOML


def test_sensors_toml_round_trip_and_preset(tmp_path):
    sc = STEP.replace(name="noisy", sensors=TYP.replace(force_noise_rms=3.0))
    f = tmp_path / "s.toml"
    f.write_text(sc.to_toml())
    assert load_scenario(f) == sc
    assert "[sensors]" in sc.to_toml() and "[sensors]" not in STEP.to_toml()
    # an ideal model with a non-default seed is written too (else the seed would be lost)
    s2 = STEP.replace(sensors=SensorModel(seed=4))
    f.write_text(s2.to_toml())
    assert load_scenario(f) == s2
    f.write_text('[sensors]\npreset = "typical"\nseed = 3\n')
    assert load_scenario(f).sensors == SensorModel.typical(3)
    f.write_text('[sensors]\npreset = "typical"\nforce_noise_rms = 0.0\n')
    assert load_scenario(f).sensors == SensorModel.typical().replace(force_noise_rms=0.0)
    f.write_text('[sensors]\nposition_noise_rms = 1e-6\n')
    assert load_scenario(f).sensors == SensorModel(position_noise_rms=1e-6)


@pytest.mark.parametrize("body, words", [
    ("position_noise_rms = -1e-6", ["sensors.position_noise_rms", "-1e-06 m", "allowed"]),
    ("force_noise_rms = 1e6", ["sensors.force_noise_rms", "1e+06 N", "allowed"]),
    ("force_resolution = -2.0", ["sensors.force_resolution", "-2 N", "allowed"]),
    ("position_resolution = 'a'", ["sensors.position_resolution", "wrong type", "m"]),
    ("seed = 1.5", ["sensors.seed", "1.5", "allowed an integer"]),
    ("seed = -1", ["sensors.seed", "-1", "allowed an integer"]),
    ("preset = 'typcal'", ["sensors.preset", "typical", "allowed: ideal, typical"]),
    ("positon_noise_rms = 1e-6", ["unknown key sensors.positon_noise_rms",
                                  "position_noise_rms"]),
])
def test_sensors_toml_errors_are_one_line(tmp_path, body, words):
    f = tmp_path / "bad.toml"
    f.write_text(f"[sensors]\n{body}\n")
    with pytest.raises(ParameterError) as exc:
        load_scenario(f)
    msg = str(exc.value)
    assert "\n" not in msg and str(f) in msg
    for w in words:
        assert w in msg, (w, msg)


def test_sensors_must_be_a_table(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('sensors = "typical"\n')
    with pytest.raises(ParameterError, match=r"\[sensors\] must be a table"):
        load_scenario(f)
    with pytest.raises(ParameterError, match="scenario.sensors"):
        STEP.replace(sensors="typical")
