"""Boundaries of the two other yes/no verdicts: strict stability and the paper's claims.

- ``analysis.interconnect.is_stable`` (used for ``LoopMargins.stable``, the closed-loop
  report, the envelope and the tuner's stability constraint): documented "True if every
  pole has ``Re < -tol * max(1, |pole|)`` (strictly stable)"; docs/assumptions.md: the
  tuner's closed loop "must be strictly stable". A pole exactly on the bound is NOT stable.
- ``study.paper.evaluate_claims``: a claim "holds here when our intelligent value is
  strictly lower than our PID value" (docs/assumptions.md); equal values do NOT hold.

(The margin requirement GM >= 6 dB, PM >= 45 deg is pinned in
``tests/analysis/test_requirements.py``.)
"""

from __future__ import annotations

import math

import pytest

from hasctl.analysis.interconnect import is_stable
from hasctl.analysis.requirements import DEFAULT_REQUIREMENTS
from hasctl.study.paper import CLAIMS, evaluate_claims

INF = math.inf


# mutation: interconnect.is_stable poles.real < bound -> <= -> fails
# mutation: interconnect.is_stable np.maximum(1.0, |p|) -> |p| -> fails
def test_is_stable_at_its_bound():
    tol = 1e-9
    # |p| < 1: the bound is the absolute -tol [rad/s]
    assert not is_stable([-tol])                                 # on the bound
    assert is_stable([math.nextafter(-tol, -INF)])               # one ulp inside
    assert not is_stable([math.nextafter(-tol, INF)])            # one ulp outside
    assert not is_stable([0.0]) and not is_stable([1e-3])
    # |p| > 1: relative bound tol |p|. p = -s + 1e6 j with s = tol x 1e6 (a double):
    # |p| = sqrt(s^2 + 1e12) rounds to 1e6 exactly (s^2 / 1e12 = 1e-18 < eps/2), so the
    # bound is -s bit for bit
    s = tol * 1e6
    p = complex(-s, 1e6)
    assert abs(p) == 1e6
    assert not is_stable([p, p.conjugate()])
    assert is_stable([complex(math.nextafter(-s, -INF), 1e6)])
    # at |p| = 1e6 an absolute bound would call Re = -1e-6 stable; the relative one does not
    assert not is_stable([complex(-1e-6, 1e6)])
    # one marginal pole among stable ones decides; the empty set is stable
    assert not is_stable([-1.0, -2.0 + 3.0j, -tol])
    assert is_stable([])
    # a custom tolerance moves the bound: Re = -0.01 against tol 0.01 (|p| < 1)
    assert not is_stable([-0.01], tol=0.01) and is_stable([-0.01], tol=0.005)


def _time_domain(pid, intelligent):
    """Every claim's metric with the same PID and intelligent value."""
    td = {}
    for _id, sc, key, *_ in CLAIMS:
        td.setdefault(sc, {"pid": {}, "intelligent": {}})
        td[sc]["pid"][key] = pid
        td[sc]["intelligent"][key] = intelligent
    return td


# mutation: paper.evaluate_claims holds = b < a -> b <= a -> fails
# mutation: paper.evaluate_claims (b / a) if a else None -> (b / a) -> fails (ZeroDivision)
@pytest.mark.parametrize("a", [3.0, 1e-300, 16.3])
def test_claim_holds_only_when_strictly_lower(a):
    for b, want in ((a, False), (math.nextafter(a, -INF), True),
                    (math.nextafter(a, INF), False), (0.0, True)):
        out = evaluate_claims(_time_domain(a, b))
        assert len(out) == len(CLAIMS) == 8
        for c in out:
            assert c["holds"] is want, (a, b, c["id"])
            assert (c["ours_pid"], c["ours_intelligent"]) == (a, b)
            # ratio intelligent / PID: one division
            assert c["ours_ratio"] == b / a


def test_claim_with_zero_or_nan_baseline():
    # PID value 0: nothing is strictly lower than 0 for a non-negative metric, no ratio
    for c in evaluate_claims(_time_domain(0.0, 0.0)):
        assert c["holds"] is False and c["ours_ratio"] is None
    # NaN (an empty region): no comparison holds
    for c in evaluate_claims(_time_domain(math.nan, 1.0)):
        assert c["holds"] is False
    for c in evaluate_claims(_time_domain(1.0, math.nan)):
        assert c["holds"] is False


def test_paper_ratio_from_the_printed_numbers():
    out = {c["id"]: c for c in evaluate_claims(_time_domain(2.0, 1.0))}
    # Section 5.1: 16.3 -> 3.7 kN, 9.7 -> 8.0 kN, 3.0 -> 1.0 mrad (one division each)
    assert out["step_initial_ff"]["paper_ratio"] == 3.7 / 16.3
    assert out["step_load_ff"]["paper_ratio"] == 8.0 / 9.7
    assert out["step_load_dev"]["paper_ratio"] == 1.0 / 3.0
    assert out["dyn_ff"]["paper_ratio"] is None           # the paper prints no number


# ---- the frequency report's requirement line over the sensitivity cases -------------

def _sensitivity_verdict(monkeypatch, tmp_path, sha_gm, sha_pm=60.0, stable=True):
    """The report's 'Requirement over the sensitivity cases' sentence for one case with
    the given SHA margins (all other margins comfortable); no figure is drawn."""
    from types import SimpleNamespace

    import hasctl.report.frequency as fr
    from hasctl.analysis.margin_sensitivity import SensitivityResult

    ok = {"sha_gm_db": 20.0, "sha_pm_deg": 60.0, "sha_ms": 1.3, "ema_gm_db": 20.0,
          "ema_pm_deg": 60.0, "ema_ms": 1.3, "bandwidth_rad_s": 80.0, "stable": True}
    case = dict(ok, sha_gm_db=sha_gm, sha_pm_deg=sha_pm, stable=stable)
    sr = SensitivityResult(ok, {("bulk_modulus", 0.8): case}, (0.8,), ())
    sr.plot = lambda: SimpleNamespace(figure=None)      # a ControlPlot's shape, nothing drawn
    monkeypatch.setattr(fr, "_save", lambda fig, out, name: name)
    study = SimpleNamespace(sensitivity=sr, requirements=DEFAULT_REQUIREMENTS)
    lines = []
    fr._sensitivity_section(study, {}, tmp_path, lines)
    (verdict,) = [x for x in lines if x.startswith("Requirement over the sensitivity")]
    return verdict


# mutation: report/frequency._sensitivity_section gm < gain_margin_db -> gm <= -> fails
@pytest.mark.parametrize("gm, pm, met", [
    (6.0, 45.0, True),                               # exactly at both limits: met
    (math.nextafter(6.0, INF), 45.0, True),
    (math.nextafter(6.0, -INF), 60.0, False),        # one ulp below: NOT met
    (20.0, math.nextafter(45.0, -INF), False),
    (INF, INF, True),                                # no crossover: infinite margins pass
])
def test_sensitivity_requirement_line_at_the_limits(monkeypatch, tmp_path, gm, pm, met):
    req = DEFAULT_REQUIREMENTS
    assert (req.gain_margin_db, req.phase_margin_deg) == (6.0, 45.0)
    v = _sensitivity_verdict(monkeypatch, tmp_path, gm, pm)
    assert v.endswith("met in every case.") is met, v
    if not met:
        assert "sha loop at bulk_modulus x0.8" in v
    # an unstable case is never met, whatever its margins
    assert not _sensitivity_verdict(monkeypatch, tmp_path, gm, pm, stable=False).endswith(
        "met in every case.")


@pytest.mark.parametrize("gm", [math.nan, -INF])
def test_sensitivity_requirement_line_fails_a_nan_margin(monkeypatch, tmp_path, gm):
    from hasctl.analysis.margins import LoopMargins
    from hasctl.analysis.requirements import check_requirements
    # the documented rule, from the one requirement check of the package
    m = LoopMargins("sha", gm, 60.0, 1.0, 1.0, 1.0, 1.3, 1.0, 0.8, (-6.0, 6.0), 40.0)
    assert not check_requirements(m).passed
    v = _sensitivity_verdict(monkeypatch, tmp_path, gm)
    assert not v.endswith("met in every case."), v
