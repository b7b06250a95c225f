"""The omega_tr bound (hasctl.analysis.trajectory_bound) against independent computations."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
from scipy import signal

from hasctl.analysis.interconnect import broken_loop
from hasctl.analysis.trajectory_bound import (
    _ff_peaks,
    feedforward_bound,
    loop_bandwidths,
    no_load_speeds,
    peak_velocity_factor,
    rate_bound,
)
from hasctl.controllers.design import DesignModel
from hasctl.controllers.strategies import STRATEGIES
from hasctl.parameters import TABLE5
from hasctl.plant import Plant
from hasctl.plant.options import PlantOptions
from hasctl.simulation import SCENARIOS

OPT = PlantOptions()


@pytest.mark.parametrize("zeta", [0.5, 0.7, 1.0, 1.3, 2.0])
def test_peak_velocity_factor_against_scipy(zeta):
    # derivative of the unit step response = impulse response of w^2/(s^2+2 z w s+w^2), w = 1
    t = np.linspace(0.0, 30.0, 300001)
    _, h = signal.impulse(([1.0], [1.0, 2 * zeta, 1.0]), T=t)
    # 1e-6: the grid (1e-4 s) resolves the smooth maximum to O(dt^2)
    assert peak_velocity_factor(zeta) == pytest.approx(h.max(), rel=1e-6)


def test_no_load_speeds_and_rate_bound_by_hand():
    v = no_load_speeds(TABLE5, OPT)
    # Table 5: 3.04e-4 m/A x 0.2 A x 2.7 m^2/s / 1.1e-3 m^2 ; 270 V / (0.161 x 0.9 x 1256)
    assert v["sha"] == pytest.approx(3.04e-4 * 0.2 * 2.7 / 1.1e-3, rel=1e-15)
    assert v["ema"] == pytest.approx(270.0 / (0.161 * 0.9 * 1256.0), rel=1e-15)
    # 30 mrad step at r_c = 0.1 m: X = 3 mm; critically damped p = 1/e
    assert rate_bound(TABLE5, OPT, 3e-3, 1.0) == pytest.approx(v["sha"] * np.e / 3e-3,
                                                               rel=1e-12)


def test_loop_bandwidths_against_python_control():
    gains = STRATEGIES["pid"].gains
    bw = loop_bandwidths(TABLE5, OPT, gains)
    for loop in ("sha", "ema"):
        sys = broken_loop(Plant(TABLE5), gains, loop, "detached")
        L = sys[sys.output_labels.index("L"), 0]
        T = control.feedback(L, 1)
        # control.bandwidth: first -3 dB crossing of |T|/|T(0)| by its own root search;
        # 1e-3 covers our log-grid interpolation (4000 points over 5 decades)
        assert bw[loop] == pytest.approx(control.bandwidth(T), rel=1e-3)


def test_feedforward_bound_is_the_largest_omega_within_the_limits():
    design = DesignModel(TABLE5, OPT)
    sc = SCENARIOS["step"]
    w = feedforward_bound(design, sc, 1.0, rtol=1e-3)
    off = sc.replace(load=dataclasses.replace(sc.load, enabled=False))
    i_in, u_in = _ff_peaks(w, 1.0, design, off)
    i_out, u_out = _ff_peaks(w * 1.003, 1.0, design, off)
    assert i_in <= 0.2 and u_in <= 270.0                 # inside at the bound
    assert i_out > 0.2 or u_out > 270.0                  # outside just above it (3 rtol)
