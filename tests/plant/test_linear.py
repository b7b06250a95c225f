"""The plant matrices' one home (plant.linear.plant_matrices) against an independent,
hand-written reference (Eq. 4-15 with divisions, as the linear model was typed before)."""

from __future__ import annotations

import numpy as np
import pytest

from hasctl.parameters import TABLE5
from hasctl.plant.layout import pack_parameters
from hasctl.plant.linear import linear_matrices, orifice_coefficients, plant_matrices
from hasctl.plant.options import PlantOptions


def _reciprocal_form(p):
    """The sampled-data discretisation's former copy: packed reciprocals, a * (1/b)."""
    from hasctl.plant import layout as L
    A = np.zeros((8, 8))
    B = np.zeros((8, 3))
    A[0, 1] = 1.0
    A[1, 0] = -p[L.P_KS] * p[L.P_INV_MJ]
    A[1, 1] = -p[L.P_BJ] * p[L.P_INV_MJ]
    A[1, 2] = p[L.P_AREA] * p[L.P_INV_MJ]
    A[1, 6] = p[L.P_KS] * p[L.P_INV_MJ]
    A[2, 1] = -p[L.P_G4EV] * p[L.P_AREA]
    A[2, 2] = -p[L.P_G4EV] * (p[L.P_KSC] + p[L.P_KAC])
    B[2, 0] = p[L.P_G4EV] * p[L.P_KSQ]
    A[3, 4] = 1.0
    A[4, 3] = -p[L.P_KMS] * p[L.P_INV_NF] * p[L.P_INV_JN]
    A[4, 4] = -p[L.P_BM] * p[L.P_NKIN] * p[L.P_INV_JN]
    A[4, 5] = p[L.P_KT] * p[L.P_INV_JN]
    A[4, 6] = p[L.P_KMS] * p[L.P_INV_NF] * p[L.P_INV_JN]
    A[5, 4] = -p[L.P_KE] * p[L.P_NKIN] * p[L.P_INV_L]
    A[5, 5] = -p[L.P_R] * p[L.P_INV_L]
    B[5, 1] = p[L.P_INV_L]
    A[6, 7] = 1.0
    A[7, 0] = p[L.P_KS] * p[L.P_INV_MC]
    A[7, 3] = p[L.P_KMS] * p[L.P_INV_MC]
    A[7, 6] = -(p[L.P_KS] + p[L.P_KMS] + p[L.P_KAERO]) * p[L.P_INV_MC]
    B[7, 2] = -p[L.P_INV_MC]
    return A, B


def _reference(params, options, sha=True, ema=True, surface="free", kq=None, ksc=None):
    s, e, c = params.sha, params.ema, params.surface
    n_kin, n_force = options.ema_ratios(e)
    kq = s.flow_gain if kq is None else kq
    ksc = s.flow_pressure_gain if ksc is None else ksc
    A = np.zeros((8, 8))
    B = np.zeros((8, 3))
    A[0, 1] = 1.0
    A[1, 0] = -s.connection_stiffness / s.piston_mass
    A[1, 1] = -s.damping / s.piston_mass
    A[1, 2] = s.piston_area / s.piston_mass
    A[1, 6] = s.connection_stiffness / s.piston_mass
    g = 4.0 * s.bulk_modulus / s.chamber_volume
    A[2, 1] = -g * s.piston_area
    A[2, 2] = -g * (ksc + s.leakage)
    B[2, 0] = g * kq * s.valve_gain
    jn = options.ema_inertia(e)
    A[3, 4] = 1.0
    A[4, 3] = -e.connection_stiffness / (n_force * jn)
    A[4, 4] = -e.damping * n_kin / jn
    A[4, 5] = e.torque_constant / jn
    A[4, 6] = e.connection_stiffness / (n_force * jn)
    A[5, 4] = -e.back_emf_constant * n_kin / e.inductance
    A[5, 5] = -e.resistance / e.inductance
    B[5, 1] = 1.0 / e.inductance
    mc = c.equivalent_mass
    A[6, 7] = 1.0
    A[7, 0] = s.connection_stiffness / mc if sha else 0.0
    A[7, 3] = e.connection_stiffness / mc if ema else 0.0
    A[7, 6] = -((s.connection_stiffness if sha else 0.0)
                + (e.connection_stiffness if ema else 0.0) + c.aero_stiffness) / mc
    B[7, 2] = -1.0 / mc
    keep = ([0, 1, 2] if sha else []) + ([3, 4, 5] if ema else []) + (
        [6, 7] if surface == "free" else [])
    cols = ([0] if sha else []) + ([1] if ema else []) + ([2] if surface == "free" else [])
    return A[np.ix_(keep, keep)], B[np.ix_(keep, cols)]


CONFIGS = [dict(sha=a, ema=b, surface=c) for a, b in ((True, True), (True, False), (False, True))
           for c in ("free", "blocked")]


@pytest.mark.parametrize("cfg", CONFIGS)
def test_table5_bit_identical_to_the_hand_written_matrices(cfg):
    A, B, _, _ = linear_matrices(TABLE5, PlantOptions(), **cfg)
    Ar, Br = _reference(TABLE5, PlantOptions(), **cfg)
    assert np.array_equal(A, Ar) and np.array_equal(B, Br)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("cfg", CONFIGS)
def test_other_parameter_sets_agree_to_rounding(seed, cfg):
    """Any parameter set: the same expressions, so the same bits."""
    rng = np.random.default_rng(seed)
    p = TABLE5.replace(**{
        "sha__piston_mass": TABLE5.sha.piston_mass * rng.uniform(0.7, 1.3),
        "sha__bulk_modulus": TABLE5.sha.bulk_modulus * rng.uniform(0.7, 1.3),
        "ema__inductance": TABLE5.ema.inductance * rng.uniform(0.7, 1.3),
        "ema__connection_stiffness": TABLE5.ema.connection_stiffness * rng.uniform(0.7, 1.3),
        "surface__inertia": TABLE5.surface.inertia * rng.uniform(0.7, 1.3),
    })
    opt = PlantOptions(efficiency="physical") if seed % 2 else PlantOptions()
    A, B, _, _ = linear_matrices(p, opt, **cfg)
    Ar, Br = _reference(p, opt, **cfg)
    assert np.array_equal(A, Ar) and np.array_equal(B, Br)
    assert not np.allclose(A, _reference(TABLE5, opt, **cfg)[0], rtol=1e-6, atol=0.0)


def test_orifice_operating_point_enters_the_valve_rows():
    opt = PlantOptions(valve_law="orifice")
    kq, kc = orifice_coefficients(TABLE5.sha, 0.3 * (TABLE5.sha.supply_pressure
                                                      - TABLE5.sha.return_pressure))
    A, B, _, _ = linear_matrices(TABLE5, opt, flow_gain=kq, flow_pressure=kc)
    Ar, Br = _reference(TABLE5, opt, kq=kq, ksc=kc)
    np.testing.assert_allclose(A, Ar, rtol=1e-15, atol=0.0)
    np.testing.assert_allclose(B, Br, rtol=1e-15, atol=0.0)


def test_discretisation_users_agree_with_the_former_reciprocal_form():
    """The exact discretisation used the reciprocal form: Table 5 (the golden master's
    runs) is bit-identical, other sets agree to 1e-15 relative (one rounding)."""
    A, B = plant_matrices(pack_parameters(TABLE5))
    Ar, Br = _reciprocal_form(pack_parameters(TABLE5))
    assert np.array_equal(A, Ar) and np.array_equal(B, Br)
    rng = np.random.default_rng(11)
    for _ in range(20):
        p = TABLE5.replace(sha__piston_mass=TABLE5.sha.piston_mass * rng.uniform(0.5, 2.0),
                           ema__inductance=TABLE5.ema.inductance * rng.uniform(0.5, 2.0),
                           ema__rotor_inertia=TABLE5.ema.rotor_inertia * rng.uniform(0.5, 2.0),
                           surface__inertia=TABLE5.surface.inertia * rng.uniform(0.5, 2.0))
        A, B = plant_matrices(pack_parameters(p))
        Ar, Br = _reciprocal_form(pack_parameters(p))
        np.testing.assert_allclose(A, Ar, rtol=1e-15, atol=0.0)
        np.testing.assert_allclose(B, Br, rtol=1e-15, atol=0.0)
