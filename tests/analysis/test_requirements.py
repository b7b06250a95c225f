"""Requirement boundaries: margins exactly at, just above and just below each limit.

The documented rule (``hasctl.analysis.requirements``: ``Requirements`` holds the
*minimum* margins, "gain margin >= 6 dB and phase margin >= 45 deg"; docs/assumptions.md
"GM >= 6 dB, PM >= 45 deg"; ``check_requirements``: "An infinite margin passes; a NaN
margin fails. An unstable closed loop fails regardless of the margins"): a margin equal
to its limit PASSES, the next double below FAILS, the next double above PASSES.

The margins are given directly (a hand-made ``LoopMargins``), so the verdict depends on
the comparison alone and every expected PASS/FAIL follows from the rule above.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl.analysis.envelope import GainEnvelope
from hasctl.analysis.margins import LoopMargins
from hasctl.analysis.realisation import RealisationCheck
from hasctl.analysis.requirements import DEFAULT_REQUIREMENTS, Requirements, check_requirements
from hasctl.controllers.ranges import DEFAULT_RANGES
from hasctl.errors import ParameterError

INF = math.inf


def _below(x):
    return math.nextafter(x, -INF)


def _above(x):
    return math.nextafter(x, INF)


def _margins(gm, pm, stable=True, poles=None, realisation=None):
    """A LoopMargins with the given gain margin [dB], phase margin [deg] and stability."""
    return LoopMargins(name="loop", gain_margin_db=gm, phase_margin_deg=pm,
                       gain_crossover_rad_s=10.0, phase_crossover_rad_s=30.0,
                       delay_margin_s=0.05, sensitivity_peak=1.5,
                       sensitivity_peak_rad_s=20.0, disk_margin=0.8,
                       disk_gain_margin_db=(-6.0, 6.0), disk_phase_margin_deg=40.0,
                       stable=stable,
                       poles=np.zeros(0, complex) if poles is None else np.asarray(poles),
                       realisation=realisation)


def test_default_limits_are_the_documented_ones():
    assert (DEFAULT_REQUIREMENTS.gain_margin_db, DEFAULT_REQUIREMENTS.phase_margin_deg) == \
        (6.0, 45.0)


LIMITS = [(6.0, 45.0), (10.5, 30.25), (0.0, 0.0), (3.0, 180.0)]
"""(GM [dB], PM [deg]) limits: the default, an arbitrary pair, the lowest and the highest
allowed."""


@pytest.mark.parametrize("gm_lim, pm_lim", LIMITS)
def test_margin_exactly_at_the_limit_passes(gm_lim, pm_lim):
    req = Requirements(gm_lim, pm_lim)
    c = check_requirements(_margins(gm_lim, pm_lim), req)
    assert c.passed and c.reasons == []
    assert c.to_dict() == {"loop": "loop", "passed": True, "reasons": []}


@pytest.mark.parametrize("gm_lim, pm_lim", LIMITS)
def test_gain_margin_one_ulp_each_side(gm_lim, pm_lim):
    req = Requirements(gm_lim, pm_lim)
    above = check_requirements(_margins(_above(gm_lim), pm_lim), req)
    assert above.passed
    below = check_requirements(_margins(_below(gm_lim), pm_lim), req)
    assert not below.passed
    assert len(below.reasons) == 1 and below.reasons[0].startswith("gain margin")
    assert "30 rad/s" in below.reasons[0]          # names the phase crossover frequency


@pytest.mark.parametrize("gm_lim, pm_lim", LIMITS)
def test_phase_margin_one_ulp_each_side(gm_lim, pm_lim):
    req = Requirements(gm_lim, pm_lim)
    if pm_lim < 180.0:        # a PM above 180 deg does not exist; the limit 180 is the top
        assert check_requirements(_margins(gm_lim, _above(pm_lim)), req).passed
    below = check_requirements(_margins(gm_lim, _below(pm_lim)), req)
    assert not below.passed
    assert len(below.reasons) == 1 and below.reasons[0].startswith("phase margin")
    assert "10 rad/s" in below.reasons[0]          # names the gain crossover frequency


def test_both_margins_below_give_two_reasons():
    c = check_requirements(_margins(_below(6.0), _below(45.0)))
    assert not c.passed and [r.split()[0] for r in c.reasons] == ["gain", "phase"]


def test_negative_margins_fail():
    # GM < 0 dB (the loop gain may not even stay as it is) and PM < 0 deg
    c = check_requirements(_margins(-3.0, -20.0))
    assert not c.passed and len(c.reasons) == 2


@pytest.mark.parametrize("gm, pm", [(INF, INF), (INF, 45.0), (6.0, INF), (INF, 60.0)])
def test_infinite_margins_pass(gm, pm):
    """No phase (gain) crossover: infinite gain (phase) margin, which meets any minimum."""
    assert check_requirements(_margins(gm, pm)).passed
    assert check_requirements(_margins(gm, pm), Requirements(0.0, 180.0)).passed \
        == (pm == INF or pm >= 180.0)


def test_minus_infinite_gain_margin_fails():
    c = check_requirements(_margins(-INF, 60.0))
    assert not c.passed and c.reasons[0].startswith("gain margin")


@pytest.mark.parametrize("gm, pm", [(math.nan, 60.0), (20.0, math.nan), (math.nan, math.nan),
                                    (math.nan, INF), (INF, math.nan)])
def test_nan_margin_fails_and_says_so(gm, pm):
    c = check_requirements(_margins(gm, pm))
    assert not c.passed
    assert any("NaN" in r for r in c.reasons)
    # a NaN margin is not mistaken for one that passes through the limit check
    assert c.to_dict()["passed"] is False


def test_none_margin_never_passes():
    """None is how ``LoopMargins.to_dict`` writes an infinite margin (JSON has no inf); it
    is not a margin the check accepts: it must not come out as a PASS."""
    for gm, pm in ((None, 60.0), (20.0, None)):
        try:
            c = check_requirements(_margins(gm, pm))
        except (TypeError, ParameterError):
            continue
        assert not c.passed


def test_unstable_closed_loop_fails_whatever_the_margins():
    # eigenvalues with Re >= 0, counted by hand: 0, 1 + 2j, 1 - 2j -> 3
    poles = [-1.0, 0.0, 1.0 + 2.0j, 1.0 - 2.0j]
    c = check_requirements(_margins(INF, INF, stable=False, poles=poles))
    assert not c.passed and len(c.reasons) == 1
    assert "unstable" in c.reasons[0] and "(3 eigenvalue(s)" in c.reasons[0]
    # margins exactly at the limit do not rescue it either
    assert not check_requirements(_margins(6.0, 45.0, stable=False, poles=poles)).passed
    # stability not checked (None) is not "unstable": the margins decide
    assert check_requirements(_margins(6.0, 45.0, stable=None)).passed
    assert check_requirements(_margins(6.0, 45.0, stable=True, poles=[-1.0])).passed


def test_void_margins_do_not_pass():
    """A failed realisation check voids the margins (docs/model.md): the loop fails."""
    ill = RealisationCheck(fixed_modes=(), hidden_unstable=(), eigvec_condition=1e15)
    assert not ill.margins_valid             # 1e15 > COND_LIMIT = 1e12
    assert not check_requirements(_margins(20.0, 60.0, realisation=ill)).passed


@pytest.mark.parametrize("field, value, ok", [
    ("gain_margin_db", 0.0, True), ("gain_margin_db", _below(0.0), False),
    ("phase_margin_deg", 0.0, True), ("phase_margin_deg", _below(0.0), False),
    ("phase_margin_deg", 180.0, True), ("phase_margin_deg", _above(180.0), False),
    ("gain_margin_db", INF, False), ("gain_margin_db", math.nan, False),
    ("phase_margin_deg", math.nan, False)])
def test_requirement_limits_validated_at_their_bounds(field, value, ok):
    """Limits: GM in [0, inf) dB, PM in [0, 180] deg, both finite (Requirements.__post_init__:
    check_real with low=0 closed, PM high=180 closed)."""
    kwargs = {field: value}
    if ok:
        assert getattr(Requirements(**kwargs), field) == value
    else:
        with pytest.raises(ParameterError, match=f"requirements.{field}"):
            Requirements(**kwargs)


def _envelope(gm_sha, pm_sha, stable, req=DEFAULT_REQUIREMENTS):
    n = len(gm_sha)
    arr = np.asarray
    return GainEnvelope(points=np.full((n, 6), 0.5), is_corner=np.zeros(n, bool),
                        gm_db={"sha": arr(gm_sha), "ema": np.full(n, 20.0)},
                        pm_deg={"sha": arr(pm_sha), "ema": np.full(n, 60.0)},
                        ms={"sha": np.full(n, 1.2), "ema": np.full(n, 1.2)},
                        stable=arr(stable), ranges=DEFAULT_RANGES, requirements=req)


def test_envelope_meets_requirement_at_the_limit():
    """GainEnvelope.worst()['meets_requirement_everywhere'] follows the same >= rule."""
    ok = _envelope([6.0, 9.0], [50.0, 45.0], [True, True]).worst()
    assert ok["sha"]["meets_requirement_everywhere"] and ok["ema"]["meets_requirement_everywhere"]
    assert ok["sha"]["gain_margin_db"] == 6.0 and ok["sha"]["phase_margin_deg"] == 45.0
    for gm, pm in (([_below(6.0), 9.0], [50.0, 45.0]), ([6.0, 9.0], [50.0, _below(45.0)]),
                   ([6.0, math.nan], [50.0, 45.0])):
        assert not _envelope(gm, pm, [True, True]).worst()["sha"][
            "meets_requirement_everywhere"], (gm, pm)
    # an unstable frozen point fails both loops
    bad = _envelope([6.0, 9.0], [50.0, 45.0], [True, False]).worst()
    assert not bad["sha"]["meets_requirement_everywhere"]
    assert not bad["ema"]["meets_requirement_everywhere"]
    # infinite margins pass
    assert _envelope([INF, INF], [INF, 45.0], [True, True]).worst()["sha"][
        "meets_requirement_everywhere"]
