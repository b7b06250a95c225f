"""study.paper.judge_claims: a strategy against a baseline, raw and induced claims, and
the meaningfulness rule of the fair protocol (docs/assumptions.md), by hand."""

from __future__ import annotations

import math

from hasctl.study.paper import CLAIMS, INDUCED_CLAIMS, judge_claims

KEYS = {key for _i, _s, key, *_ in CLAIMS} | {key for _i, _s, key, _t in INDUCED_CLAIMS}


def _td(values: dict) -> dict:
    """scenario -> strategy -> every claimed metric = values[strategy]."""
    return {sc: {st: dict.fromkeys(KEYS, v) for st, v in values.items()}
            for sc in ("step", "dynamic")}


def test_every_claim_judged_once_with_its_kind():
    out = judge_claims(_td({"pid": 2.0, "classical": 1.0}), "classical")
    assert [c["id"] for c in out] == ([c[0] for c in CLAIMS] + [c[0] for c in INDUCED_CLAIMS])
    # the raw load claims are shown, not counted: the induced ones replace them
    assert [c["id"] for c in out if not c["counted"]] == ["step_load_ff", "step_load_dev"]
    assert sum(c["counted"] for c in out) == len(CLAIMS)
    assert all(c["counted"] for c in judge_claims(_td({"pid": 2.0, "x": 1.0}), "x",
                                                  induced=False))
    assert {c["kind"] for c in out[:len(CLAIMS)]} == {"paper"}
    assert {c["kind"] for c in out[len(CLAIMS):]} == {"induced"}
    assert all("classical" in c["statement"] and "intelligent" not in c["statement"]
               for c in out)
    assert all(c["holds"] and c["ours_ratio"] == 0.5 and c["meaningful"] is None for c in out)
    assert len(judge_claims(_td({"pid": 2.0, "x": 1.0}), "x", induced=False)) == len(CLAIMS)


def test_strictly_lower_and_beyond_the_spread():
    td = _td({"pid": 2.0, "intelligent": 1.5})
    spread = {sc: dict.fromkeys(KEYS, 0.5) for sc in ("step", "dynamic")}
    # |1.5 - 2.0| = 0.5 is not larger than the spread 0.5: lower, but not meaningful
    for c in judge_claims(td, "intelligent", spread=spread):
        assert c["lower"] and c["meaningful"] is False and not c["holds"]
    spread = {sc: dict.fromkeys(KEYS, 0.4999) for sc in ("step", "dynamic")}
    assert all(c["holds"] for c in judge_claims(td, "intelligent", spread=spread))
    # higher by more than the spread: meaningful, but the claim does not hold
    for c in judge_claims(_td({"pid": 1.0, "intelligent": 2.0}), "intelligent",
                          spread=spread):
        assert c["meaningful"] and not c["lower"] and not c["holds"]


def test_equal_nan_and_zero_baseline():
    assert not any(c["holds"] for c in judge_claims(_td({"pid": 1.0, "s": 1.0}), "s"))
    assert not any(c["holds"] for c in judge_claims(_td({"pid": math.nan, "s": 1.0}), "s"))
    out = judge_claims(_td({"pid": 0.0, "s": -1.0}), "s")
    assert all(c["ours_ratio"] is None and c["holds"] for c in out)


def test_missing_spread_is_never_meaningful():
    td = _td({"pid": 2.0, "s": 1.0})
    spread = {sc: dict.fromkeys(KEYS, math.nan) for sc in ("step", "dynamic")}
    for c in judge_claims(td, "s", spread=spread):
        assert c["lower"] and c["meaningful"] is False and not c["holds"]
