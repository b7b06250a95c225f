"""Linear feed-forward (Eq. 18/19 corrected) against independent derivations."""

import numpy as np
import pytest

from hasctl.analysis.feedforward_benefit import (
    feedforward_analysis,
    feedforward_filters,
    trajectory_filter,
)
from hasctl.parameters import TABLE5
from hasctl.plant import PlantOptions
from hasctl.plant.linear import linear_matrices


def test_filters_invert_the_plant_matrix_rows():
    """Solve the SHA and EMA rows of the analytic A, B matrices for the input that makes
    x_s = x_m = x_tr with the predicted forces, and compare with the Eq. 18/19 formulas."""
    w = np.logspace(-1, 3, 50)
    s = 1j * w
    A, B, states, _ = linear_matrices(TABLE5, PlantOptions())  # N_kin = N_force = 0.9 k_gm
    p = TABLE5
    load = p.surface.equivalent_mass * s ** 2 + p.surface.aero_stiffness
    F = 0.5 * load  # equal stiffnesses in Table 5 -> half the load each
    x = np.ones_like(s)  # x_tr = 1 (per unit)
    v = s * x
    # SHA: row v_s: s v = A10 x_s + A11 v + A12 p + A16 x_c, with x_c = x_s - F/k_s
    xc = x - F / p.sha.connection_stiffness
    pf = (s * v - A[1, 0] * x - A[1, 1] * v - A[1, 6] * xc) / A[1, 2]
    # row p_f: s p = A21 v + A22 p + B20 u
    u_sv = (s * pf - A[2, 1] * v - A[2, 2] * pf) / B[2, 0]
    # EMA: rows v_m and i_m, x_c = x_m - F/k_ms
    xc = x - F / p.ema.connection_stiffness
    i = (s * v - A[4, 3] * x - A[4, 4] * v - A[4, 6] * xc) / A[4, 5]
    u_m = (s * i - A[5, 4] * v - A[5, 5] * i) / B[5, 1]
    ff_sha, ff_ema = feedforward_filters(w, TABLE5)
    # two algebraic routes to the same rational functions: rounding only
    np.testing.assert_allclose(ff_sha, u_sv, rtol=1e-9)
    np.testing.assert_allclose(ff_ema, u_m, rtol=1e-9)


def test_nominal_ff_leaves_only_the_attachment_compliance():
    """With exact feed-forward both actuators follow x_tr; the surface then lags by the
    attachment compliance alone: (x_tr - x_c)/x_r = G_tr M s^2/(M s^2 + k_s + k_ms)."""
    w = np.logspace(-1, 1, 8)
    a = feedforward_analysis(w=w, perturbations=())
    s = 1j * w
    M = TABLE5.surface.equivalent_mass
    k = TABLE5.sha.connection_stiffness + TABLE5.ema.connection_stiffness
    ref = trajectory_filter(w) * M * s ** 2 / (M * s ** 2 + k)
    # the FF predicts the load from x_tr instead of x_c; the resulting actuator errors grow
    # like w^2 (1e-8 relative at 0.1 rad/s, 0.3 % at 10 rad/s): 1 % tolerance up to 10 rad/s
    np.testing.assert_allclose(a.error["ff"], ref, rtol=1e-2)
    # force fight without FF at 10 rad/s is ~3.5e5 N/m; nominal FF removes it (symmetric
    # actuators following the same trajectory): at least 60 dB less
    assert np.all(np.abs(a.fight["ff"]) < 1e-3 * np.abs(a.fight["none"]))


def test_trajectory_filter_unit_dc_critically_damped():
    g = trajectory_filter(np.array([1e-6, 40.0]))
    # at w = 1e-6 rad/s: G = 1 - 2j zeta w/omega_tr + O(w^2) = 1 - 5e-8j
    assert g[0] == pytest.approx(1.0, abs=1e-6)
    assert abs(g[1]) == pytest.approx(0.5, rel=1e-12)  # zeta = 1: |G(j omega_tr)| = 1/(2 zeta)


def test_degradation_reported():
    a = feedforward_analysis(w=np.logspace(-1, 2, 50), factors=(0.8,),
                             perturbations=("valve_flow_gain",))
    d = a.to_dict()["cases"]
    # a 20 % flow-gain error leaves ~20 % of the SHA feed-forward uncompensated (the nominal
    # FF leaves only the 3e-4 compliance lag at 10 rad/s), so the benefit must shrink by
    # well over 10 dB
    assert d["valve_flow_gain x0.8"]["error_attenuation_db"]["10.0"] > \
        d["ff"]["error_attenuation_db"]["10.0"] + 10
