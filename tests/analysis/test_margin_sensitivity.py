"""Parameter sensitivity against exact scaling identities."""

import dataclasses
import math

import pytest

from hasctl.analysis import loop_margins
from hasctl.analysis.margin_sensitivity import parameter_sensitivity
from hasctl.controllers import HAND_TUNED


@pytest.fixture(scope="module")
def sens():
    return parameter_sensitivity(gains=HAND_TUNED, factors=(0.8, 1.2), load_fractions=(0.0, 0.8),
                                 quick=True)


@pytest.mark.parametrize("f", [0.8, 1.2])
def test_flow_gain_equals_sha_gain_scaling(sens, f):
    """u_sv enters the plant only through k_sv k_sq, so scaling k_sq by f is the same system
    as scaling all SHA PID gains by f (computed here on the Table 5 plant, interconnect path)."""
    m = sens.cases[("valve_flow_gain", f)]
    sha = dataclasses.replace(HAND_TUNED.sha, kp=f * 80.0, ki=f * 480.0, kd=f * 0.05)
    g = dataclasses.replace(HAND_TUNED, sha=sha)
    # L_sha -> f L_sha exactly: GM shifts by 20 log10 f (grids differ; brentq 1e-12)
    assert m["sha_gm_db"] == pytest.approx(sens.nominal["sha_gm_db"] - 20 * math.log10(f),
                                           abs=1e-6)
    ref = loop_margins(gains=g, loop="ema")
    assert m["ema_gm_db"] == pytest.approx(ref.gain_margin_db, rel=1e-6)
    assert m["ema_pm_deg"] == pytest.approx(ref.phase_margin_deg, rel=1e-6)


def test_orifice_at_null_equals_linear_valve(sens):
    # the orifice law is calibrated so that its linearisation at p_L = 0 is k_sq, k_sc
    m = sens.cases[("load_pressure", 0.0)]
    for k in ("sha_gm_db", "sha_pm_deg", "ema_gm_db", "ema_pm_deg", "bandwidth_rad_s"):
        assert m[k] == pytest.approx(sens.nominal[k], rel=1e-9)  # identical matrices


def test_load_pressure_reduces_sha_margin(sens):
    # at 80 % of supply the orifice flow gain drops to sqrt(1 - 0.8 p_s/(p_s - p_r)) ~ 0.43
    # of k_sq: the SHA loop gain falls and its crossover moves down, where the phase of L is
    # lower (phase rises from -90 deg towards -30 deg around the 0.36 rad/s crossover), so
    # its phase margin must fall, as it does for a -20 % flow gain
    m = sens.cases[("load_pressure", 0.8)]
    assert m["sha_pm_deg"] < sens.nominal["sha_pm_deg"]
    assert sens.to_dict()["all_stable"]

