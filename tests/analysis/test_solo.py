"""Stored solo gains (src/hasctl/data/solo_gains.toml) meet the margin requirement.

Second path: the loop is evaluated here as ``C(jw) P(jw)`` with ``P`` solved directly
from the degraded plant's matrices and ``C`` from the PID formula, wrapped in a
``control.frd`` and handed to python-control's ``stability_margins`` (FRD interpolation),
independently of :func:`hasctl.analysis.margins.margins_from_response`.
"""

from __future__ import annotations

import tomllib

import control
import numpy as np
import pytest

from hasctl.analysis.interconnect import survivor_closed_loop
from hasctl.analysis.requirements import DEFAULT_REQUIREMENTS
from hasctl.analysis.solo import (
    A_GRID,
    B_GRID,
    design_solo_gains,
    shaped_gains,
    solo_gains,
    solo_path,
)
from hasctl.controllers.tuned import DEFAULT_GAINS
from hasctl.plant import Plant

CONFIG = {"sha": ("active", "freewheel", "u_sv", "x_s"),
          "ema": ("damping", "active", "u_m", "x_m")}


def _frd_margins(loop, g):
    sm, em, u, x = CONFIG[loop]
    P = Plant().degraded_linear(sm, em)
    A, B, C = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C))
    b = B[:, list(P.input_labels).index(u)]
    c = C[list(P.output_labels).index(x)]
    w = np.logspace(-3, 5, 40001)  # 5000 points per decade: interpolation error << 0.01 dB
    p = np.array([c @ np.linalg.solve(1j * wk * np.eye(A.shape[0]) - A, b) for wk in w])
    s = 1j * w
    L = (g.kp + g.ki / s + g.kd * s / (1 + s / g.omega_d)) * p
    gm, pm, _, wpc, wgc, _ = control.stability_margins(control.frd(L, w))
    return 20 * np.log10(gm), pm, wgc


@pytest.mark.slow  # 17-29 s loaded
@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_solo_gains_meet_requirement_second_path(loop):
    g = getattr(solo_gains(), loop)
    gm_db, pm, wgc = _frd_margins(loop, g)
    req = DEFAULT_REQUIREMENTS
    # the design asked for 0.5 dB / 2 deg more than the requirement: the second path
    # must see the requirement met outright
    assert gm_db >= req.gain_margin_db and pm >= req.phase_margin_deg
    meta = tomllib.loads(solo_path().read_text())["tuning"][loop]["solo_gains"]
    # FRD interpolation on 5000 points/decade vs brentq on the exact response:
    # 0.02 dB, 0.05 deg, 1e-3 relative in frequency
    assert gm_db == pytest.approx(meta["gain_margin_db"], abs=0.02)
    assert pm == pytest.approx(meta["phase_margin_deg"], abs=0.05)
    assert wgc == pytest.approx(meta["gain_crossover_rad_s"], rel=1e-3)
    # the closed loop itself (not only its margins) is stable: eigenvalues
    ev = np.linalg.eigvals(np.asarray(survivor_closed_loop(None, solo_gains(), loop).A))
    assert np.all(ev.real < 0)


@pytest.mark.slow  # 17-29 s loaded
def test_stored_gains_fail_where_expected_and_mutation():
    """The tuned pair's SHA gains fail with the EMA free-wheeling (PM ~12 deg): the FRD path
    agrees with the interconnect path of loop_margins (other = "passive").

    Mutations tried on the stored file: EMA solo kp x 1.2 -> PM 40.0 deg by this path,
    the requirement test above fails; SHA solo kd x 0.5 -> PM 45.9 deg, still meets the
    requirement, but the comparison with the stored margins (47.0 deg) fails.
    """
    from hasctl.analysis.margins import loop_margins
    gm_db, pm, _ = _frd_margins("sha", DEFAULT_GAINS.sha)
    assert pm < DEFAULT_REQUIREMENTS.phase_margin_deg
    ref = loop_margins(Plant(), DEFAULT_GAINS, "sha", "passive").phase_margin_deg
    assert pm == pytest.approx(ref, abs=0.05)   # FRD interpolation vs brentq: 0.05 deg


def test_shaped_gains_is_a_c_of_s_over_b():
    g = DEFAULT_GAINS.sha
    a, b = 0.3, 0.2
    h = shaped_gains(g, a, b)
    w = np.array([0.7, 13.0, 410.0])
    # a C(s/b) at jw equals the formula of C evaluated at jw/b, times a (rounding 1e-13)
    assert np.allclose(h.freqresp(w), a * g.freqresp(w / b), rtol=1e-13, atol=0)


@pytest.mark.slow
@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_stored_file_regenerates(loop):
    d = design_solo_gains(loop)
    stored = getattr(solo_gains(), loop)
    for k in ("kp", "ki", "kd", "omega_d"):  # deterministic grid search: same floats
        assert getattr(d.gains, k) == pytest.approx(getattr(stored, k), rel=1e-12)
    assert A_GRID[0] <= d.a <= A_GRID[-1] and B_GRID[0] <= d.b <= B_GRID[-1]
