"""Load-induced metrics of a paired run (hasctl.analysis.load_rejection).

(a) Against an independent computation: for the fixed-gain ``pid`` strategy on the plant
with its limits off, the loaded-minus-unloaded response must be the linear closed loop's
response to the load force F_air alone (superposition). The closed loop is built here
from the hand-derived linear plant (:meth:`hasctl.Plant.linear`, python-control) and the
discrete PID as the docs describe it, with the exact discretisation of the sampled-data
loop; nothing of the engine or of the module under test is used.

(b) Hand checks: region edges, zero load, names, pairing errors, the ``reduce`` form.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from hasctl.analysis.load_rejection import (
    INDUCED_METRICS,
    PairFailed,
    induced_metrics,
    induced_response,
    paired_metrics,
    run_pair,
    unloaded_scenario,
)
from hasctl.controllers import STRATEGIES
from hasctl.controllers.design import DesignModel
from hasctl.errors import ParameterError, SimulationError
from hasctl.parameters import TABLE5
from hasctl.plant import Plant
from hasctl.plant.options import PlantOptions
from hasctl.simulation import SCENARIOS, JerkLoad, SerialExecutor, simulate_many
from hasctl.simulation.layout import LOG_COLUMNS

NO_LIMITS = PlantOptions(limits=False)


def _short(amplitude=3.5e3, enabled=True):
    """A 0.5 s step with the load at 0.25 s (sample 2500, 2500 * 1e-4 == 0.25 exactly)."""
    return SCENARIOS["step"].replace(
        name="short-step", duration=0.5,
        load=JerkLoad(enabled=enabled, start_time=0.25, amplitude=amplitude, rise_time=0.01,
                      hold_time=0.1, fall_time=0.01))


# ----------------------------------------------------------------------------- (a)

def _trapezoid(load, t):
    """F_air(t) [N] of the jerk load, written from its definition (scenarios docstring)."""
    t1 = load.start_time
    t2 = t1 + load.rise_time
    t3 = t2 + load.hold_time
    t4 = t3 + load.fall_time
    return load.amplitude * np.interp(t, [t1, t2, t3, t4], [0.0, 1.0, 1.0, 0.0],
                                      left=0.0, right=0.0)


def _linear_disturbance_response(params, options, gains, load, n, dt):
    """theta_c [mrad] and F_fight [kN] of the linear sampled-data loop driven by F_air alone.

    Plant: ``Plant.linear()`` (8 states; inputs u_sv [A], u_m [V], F_air [N]) with one
    more state F_air, ``dF/dt = w``; the ramp rate ``w`` is constant over every sample
    (the load's corners lie on samples), and u_sv, u_m are held (ZOH): the ZOH
    discretisation ``expm([[A, B], [0, 0]] dt)`` of the augmented plant is exact.
    Controller (docs: parallel PID, Tustin-filtered derivative, forward-Euler integral
    advanced after the output), per loop with state ``[I, e_prev, d_prev]``, zero
    command (superposition), ``e = -x_s`` or ``-x_m``::

        d_k = a d_{k-1} + b (e_k - e_{k-1}),  a = (2 - w_d dt)/(2 + w_d dt),
                                               b = 2 w_d/(2 + w_d dt)
        u_k = kp e_k + I_k + kd d_k,          I_{k+1} = I_k + ki e_k dt
    """
    sys = Plant(params, options).linear()
    a_c, b_c = np.asarray(sys.A), np.asarray(sys.B)
    states = list(sys.state_labels)
    ix = {s: states.index(s) for s in ("x_s", "x_m", "x_c")}
    nx = a_c.shape[0] + 1
    m = np.zeros((nx + 3, nx + 3))
    m[:nx - 1, :nx - 1] = a_c
    m[:nx - 1, nx - 1] = b_c[:, sys.input_labels.index("F_air")]
    m[:nx - 1, nx] = b_c[:, sys.input_labels.index("u_sv")]
    m[:nx - 1, nx + 1] = b_c[:, sys.input_labels.index("u_m")]
    m[nx - 1, nx + 2] = 1.0
    e = scipy.linalg.expm(m * dt)
    ad, bd = e[:nx, :nx], e[:nx, nx:]          # inputs [u_sv, u_m, w]
    nz = nx + 6
    acl = np.zeros((nz, nz))
    acl[:nx, :nx] = ad
    bw = np.zeros((nz, 1))
    bw[:nx, 0] = bd[:, 2]
    for j, (pg, pos) in enumerate(((gains.sha, "x_s"), (gains.ema, "x_m"))):
        a = (2 - pg.omega_d * dt) / (2 + pg.omega_d * dt)
        b = 2 * pg.omega_d / (2 + pg.omega_d * dt)
        c = nx + 3 * j                          # [I, e_prev, d_prev]
        ce = np.zeros(nz)
        ce[ix[pos]] = -1.0                      # e = -x_pos
        u = (pg.kp + pg.kd * b) * ce            # u = (kp + kd b) e + I + kd a dp - kd b ep
        u[c] += 1.0
        u[c + 2] += pg.kd * a
        u[c + 1] -= pg.kd * b
        acl[:nx, :] += np.outer(bd[:, j], u)
        acl[c, :] = ce * pg.ki * dt
        acl[c, c] += 1.0
        acl[c + 1, :] = ce
        acl[c + 2, :] = b * ce
        acl[c + 2, c + 2] += a
        acl[c + 2, c + 1] -= b
    r_c = params.surface.radius
    k_s, k_ms = params.sha.connection_stiffness, params.ema.connection_stiffness
    cout = np.zeros((2, nz))
    cout[0, ix["x_c"]] = 1e3 / r_c
    cout[1, ix["x_s"]] = k_s * 1e-3
    cout[1, ix["x_m"]] = -k_ms * 1e-3
    cout[1, ix["x_c"]] = (k_ms - k_s) * 1e-3
    w = np.diff(_trapezoid(load, np.arange(n + 1) * dt)) / dt
    _, y, _ = scipy.signal.dlsim((acl, bw, cout, np.zeros((2, 1)), dt), w[:, None])
    return y[:, 0], y[:, 1]


def test_superposition_matches_linear_disturbance_response():
    sc0 = SCENARIOS["step"]
    load = dataclasses.replace(sc0.load, amplitude=sc0.load.amplitude / 100)   # 35 N
    sc = sc0.replace(load=load)
    st = STRATEGIES["pid"]
    loaded, unloaded = run_pair(sc, st, TABLE5, NO_LIMITS, DesignModel(TABLE5, NO_LIMITS))
    d = induced_response(loaded, unloaded)
    th_lin, ff_lin = _linear_disturbance_response(TABLE5, NO_LIMITS, st.gains, load,
                                                  sc.n_samples, sc.dt)
    # Tolerance. With limits off (plant and design model: no saturation, no anti-windup)
    # and the linear valve law the plant and the PID are linear, so superposition is
    # exact: the difference has no O(load^2) terms here, and the sampling and hold are
    # the same in both computations (ZOH of the commands; F_air piecewise linear with its
    # corners on samples, which the engine integrates exactly and the augmented state
    # here does too). What is left is rounding: the engine's and scipy's matrix
    # exponentials (~1e-15 relative per step, accumulated over 5e4 steps through a stable
    # loop), and the subtraction of two ~30 mrad signals (2^-53 * 30 mrad ~ 4e-15 mrad).
    # Observed: 1.6e-11 (theta_c) and 1.6e-10 (F_fight) of the peak. 1e-8 of the peak
    # leaves room for other BLAS/expm builds, while a wrong sign (error 2 x peak), a wrong
    # load size or a shifted time axis (one sample of a 35 N/10 ms ramp: ~1e-2 of the peak)
    # fails by orders of magnitude.
    peak_th = np.max(np.abs(th_lin))
    peak_ff = np.max(np.abs(ff_lin))
    # ~ 1/100 of the 2-3 mrad the full load causes with the stored PID sets (1.9 mrad
    # fair, 3.0 step-only): a sanity band on the linear model, not the check itself
    assert 0.01 < peak_th < 0.04
    np.testing.assert_allclose(d["theta_c"], th_lin, rtol=0, atol=1e-8 * peak_th)
    np.testing.assert_allclose(d["F_fight"], ff_lin, rtol=0, atol=1e-8 * peak_ff)
    m = induced_metrics(loaded, unloaded)
    region = np.arange(sc.n_samples) * sc.dt >= sc.load.start_time
    assert m["load_induced_deviation_mrad"] == pytest.approx(
        np.max(np.abs(th_lin[region])), rel=1e-8)
    assert m["load_induced_force_fight_peak_kN"] == pytest.approx(
        np.max(np.abs(ff_lin[region])), rel=1e-8)
    # e_loaded = e_unloaded - d theta_c, so (triangle inequality) the run's own load
    # deviation is the induced one within the unloaded run's error in the load region
    # (for a step, its small settled error; metrics docstring)
    slack = unloaded.metrics()["tracking_error_max_after_load_mrad"]
    assert 0 < slack < 1e-3
    assert abs(loaded.metrics()["load_max_deviation_mrad"]
               - m["load_induced_deviation_mrad"]) <= slack * (1 + 1e-12)


# ----------------------------------------------------------------------------- (b)

@pytest.fixture(scope="module")
def zero_pair():
    """A pair with no load at all: enabled load of amplitude 0, and the disabled twin."""
    return run_pair(_short(amplitude=0.0), STRATEGIES["pid"])


def test_zero_load_gives_exactly_zero(zero_pair):
    m = induced_metrics(*zero_pair)
    assert m == {"load_induced_deviation_mrad": 0.0, "load_induced_force_fight_peak_kN": 0.0}


def test_names():
    assert INDUCED_METRICS == ("load_induced_deviation_mrad",
                               "load_induced_force_fight_peak_kN")
    m = induced_metrics(*run_pair(_short(), STRATEGIES["pid"]))
    assert tuple(m) == INDUCED_METRICS
    assert all(v > 0 for v in m.values())


def _spiked(result, k, dtheta_rad=0.0, dfight_n=0.0):
    """A copy of ``result`` whose log has x_c raised by r_c dtheta and F_s by dfight at k."""
    out = copy.copy(result)
    out.log = result.log.copy()
    out.log[k, LOG_COLUMNS.index("x_c")] += result.params.surface.radius * dtheta_rad
    out.log[k, LOG_COLUMNS.index("F_s")] += dfight_n
    return out


@pytest.mark.parametrize("k, counted", [(2499, False), (2500, True), (2501, True),
                                        (4999, True), (0, False)])
def test_region_edges(zero_pair, k, counted):
    # the load region is t_on <= t to the end: t_on = 0.25 s is sample 2500 exactly
    loaded, unloaded = zero_pair
    assert loaded.t[2500] == loaded.scenario.load.start_time
    assert loaded.t.size == 5000
    spiked = _spiked(loaded, k, dtheta_rad=2.0 ** -9, dfight_n=4096.0)
    m = induced_metrics(spiked, unloaded)
    # 2^-9 rad = 1.953125 mrad; 4096 N = 4.096 kN (x and x_c / r_c round once or twice)
    want = (1.953125, 4.096) if counted else (0.0, 0.0)
    assert m["load_induced_deviation_mrad"] == pytest.approx(want[0], rel=1e-12, abs=1e-15)
    assert m["load_induced_force_fight_peak_kN"] == pytest.approx(want[1], rel=1e-12,
                                                                   abs=1e-15)
    # the spike's sign does not matter (absolute value), the difference's does
    d = induced_response(spiked, unloaded)
    assert d["theta_c"][k] == pytest.approx(1.953125, rel=1e-12)
    neg = induced_response(unloaded, _spiked(unloaded, k, dtheta_rad=2.0 ** -9))
    assert neg["theta_c"][k] == pytest.approx(-1.953125, rel=1e-12)


def test_unloaded_scenario_keeps_the_regions():
    sc = _short()
    u = unloaded_scenario(sc)
    assert u.load.enabled is False and u.load.start_time == sc.load.start_time
    assert u.replace(name=sc.name, load=sc.load) == sc
    with pytest.raises(ParameterError, match="Scenario"):
        unloaded_scenario("step")


def test_not_a_pair_is_refused(zero_pair):
    loaded, unloaded = run_pair(_short(), STRATEGIES["pid"])
    with pytest.raises(ParameterError, match="load amplitude of 3500 N"):
        induced_metrics(unloaded, loaded)
    other = run_pair(_short(), STRATEGIES["pid"], TABLE5.replace(sha__damping=2e4))[1]
    with pytest.raises(ParameterError, match="plant parameters"):
        induced_metrics(loaded, other)
    dec = copy.copy(loaded)
    dec.log_every = 10
    with pytest.raises(ParameterError, match="log_every = 10"):
        induced_metrics(dec, unloaded)


def test_paired_metrics_as_reduce():
    jobs = [(_short(), STRATEGIES["pid"]), (_short(), STRATEGIES["pid"], None, NO_LIMITS)]
    out = simulate_many(jobs, executor=SerialExecutor(), log_every=1, reduce=paired_metrics)
    for job, m in zip(jobs, out, strict=True):
        opts = job[3] if len(job) > 3 else None
        pair = run_pair(job[0], job[1], TABLE5, opts)
        assert m == {**pair[0].metrics(), **induced_metrics(*pair)}
    with pytest.raises(ParameterError, match="log_every = 5"):
        simulate_many(jobs[:1], executor=SerialExecutor(), log_every=5, reduce=paired_metrics)


def test_paired_metrics_twin_failure(monkeypatch):
    import hasctl.simulation.engine as engine

    loaded = run_pair(_short(), STRATEGIES["pid"])[0]

    def boom(*_a, **_k):
        raise SimulationError("simulation diverged: state x_c became non-finite")

    monkeypatch.setattr(engine, "simulate", boom)
    got = paired_metrics(loaded)
    assert isinstance(got, PairFailed) and isinstance(got, SimulationError)
    assert "unloaded twin" in str(got) and "x_c" in str(got)
    with pytest.raises(PairFailed):
        paired_metrics(loaded, errors="raise")
    with pytest.raises(ParameterError, match="errors"):
        paired_metrics(loaded, errors="ignore")
