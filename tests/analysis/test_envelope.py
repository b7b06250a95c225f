"""Gain ranges (Eq. 21/22) and the frozen-gain envelope."""

import math

import numpy as np
import pytest

from hasctl.analysis import loop_margins
from hasctl.analysis.envelope import envelope_points, gain_envelope
from hasctl.controllers import DEFAULT_RANGES, HAND_TUNED, GainRanges
from hasctl.errors import ParameterError


def test_gains_at_hand_computed():
    # K = (Kmax - Kmin) K' + Kmin with Kmin = 0.5 g, Kmax = 1.5 g:  K' = 0.5 -> g
    g = DEFAULT_RANGES.gains_at((0.5, 0.5, 0.5), (0.1, 1.15, 0.5))
    assert g.sha.kp == pytest.approx(80.0, rel=1e-15)
    assert g.sha.ki == pytest.approx(480.0, rel=1e-15)
    assert g.ema.kp == pytest.approx(0.6 * 7000.0, rel=1e-15)   # 0.5 + 0.1
    assert g.ema.ki == pytest.approx(1.65 * 28000.0, rel=1e-15)  # 0.5 + 1.15
    assert g.ema.kd == pytest.approx(2.0, rel=1e-15)
    assert g.sha.omega_d == HAND_TUNED.sha.omega_d


def test_gains_at_rejects_outside_universe_and_bad_ranges():
    with pytest.raises(ParameterError, match=r"K'_sha\.kp = 1.2 - is out of range"):
        DEFAULT_RANGES.gains_at((1.2, 0.5, 0.5), (0.5, 0.5, 0.5))
    with pytest.raises(ParameterError, match="sha_kp"):
        GainRanges.scaled().__class__(sha_kp=(2.0, 1.0), **{
            k: v for k, v in DEFAULT_RANGES.to_dict().items() if k != "sha_kp"})


def test_points_cover_all_corners():
    pts, corner = envelope_points(5)
    assert corner.sum() == 64 and len(pts) == 70
    # corner i <-> the 6 bits of i (0 -> 0.1, 1 -> 1.15), compared after rounding
    assert {tuple(np.round(p, 9)) for p in pts[corner]} == {
        tuple(np.round(0.1 + 1.05 * np.array([(i >> (5 - b)) & 1 for b in range(6)]), 9))
        for i in range(64)}
    assert np.all((pts >= 0.1) & (pts <= 1.15))


def _reference_margins(g, loop, dt):
    """Independent paths: control.interconnect (continuous) or the discrete loop
    assembled from P_d(z) and C(z) by transfer-function algebra (hasctl.analysis.sweep)."""
    if dt is None:
        return loop_margins(gains=g, loop=loop)        # interconnect path, 4000 points
    from hasctl.analysis.sweep import discrete_margins
    return discrete_margins(loop, g, dt=dt)


@pytest.mark.parametrize("dt", [None, 1e-4])
def test_envelope_worst_case_consistent_with_full_path(dt):
    from hasctl.analysis.requirements import Requirements
    e = gain_envelope(n_interior=4, quick=True, requirements=Requirements(sample_time_s=dt))
    w = e.worst()
    for loop in ("sha", "ema"):
        kp = w[loop]["gain_margin_db_at_kprime"]
        g = DEFAULT_RANGES.gains_at([kp[f"sha_{k}"] for k in ("kp", "ki", "kd")],
                                    [kp[f"ema_{k}"] for k in ("kp", "ki", "kd")])
        ref = _reference_margins(g, loop, dt)
        # same brentq-refined crossing on different grids: 1e-6 relative
        assert w[loop]["gain_margin_db"] == pytest.approx(ref.gain_margin_db, rel=1e-6)
    assert e.to_dict()["all_frozen_stable"]


def test_uniform_scaling_shifts_gain_margin_and_detects_instability():
    """EMA gains scaled uniformly by a (SHA fixed): L_ema -> a L_ema, so GM -> GM - 20 log10 a;
    with a = 1.15 * 6 the nominal 14.6 dB margin is exceeded and the loop must be unstable."""
    base = HAND_TUNED
    c = 6.0
    d = {f"sha_{k}": (getattr(base.sha, k),) * 2 for k in ("kp", "ki", "kd")}
    d.update({f"ema_{k}": (0.0, c * getattr(base.ema, k)) for k in ("kp", "ki", "kd")})
    e = gain_envelope(ranges=GainRanges(**d), n_interior=0, quick=True)
    nominal = _reference_margins(base, "ema", e.requirements.sample_time_s).gain_margin_db
    for a_kp in (0.1, 1.15):
        sel = np.all(np.isclose(e.points[:, 3:], a_kp), axis=1)
        expect = nominal - 20 * math.log10(a_kp * c)
        # exact scaling of L; the brentq refinement is 1e-12, grids differ: 1e-6 dB
        np.testing.assert_allclose(e.gm_db["ema"][sel], expect, atol=1e-6)
    assert nominal - 20 * math.log10(1.15 * c) < 0
    assert not e.to_dict()["all_frozen_stable"]
    assert not e.worst()["ema"]["meets_requirement_everywhere"]
