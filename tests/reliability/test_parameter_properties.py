"""Property-based tests of parameter validation (hypothesis).

Every valid parameter set constructs; every invalid value raises a ParameterError
that names the field and its unit. Counts of the cases hypothesis tried are kept
in ``TRIED`` and reported by ``tests/reliability/conftest.py``.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hasctl import ParameterError
from hasctl.parameters import EMAParameters, SHAParameters, SurfaceParameters

from .conftest import TRIED

CLASSES = (SHAParameters, EMAParameters, SurfaceParameters)
FIELDS = [(cls, f) for cls in CLASSES for f in dataclasses.fields(cls)]


def _valid_value(f):
    rule = f.metadata["rule"]
    if rule == "efficiency":
        return st.floats(min_value=1e-6, max_value=1.0)
    lo = 0.0 if rule == "nonneg" else 1e-30
    return st.floats(min_value=lo, max_value=1e30, allow_nan=False, allow_infinity=False)


def _invalid_value(f):
    rule = f.metadata["rule"]
    bad = st.sampled_from([math.nan, math.inf, -math.inf])
    if rule == "positive":
        bad = bad | st.floats(max_value=0.0, allow_nan=False, allow_infinity=False)
    elif rule == "nonneg":
        bad = bad | st.floats(max_value=-1e-300, allow_nan=False, allow_infinity=False)
    else:  # efficiency in (0, 1]
        bad = bad | st.floats(max_value=0.0, allow_nan=False) | st.floats(
            min_value=1.0, exclude_min=True, allow_nan=False, allow_infinity=False)
    return bad | st.text(max_size=3) | st.booleans() | st.none()


@pytest.mark.parametrize("cls, f", FIELDS, ids=[f"{c.__name__}.{f.name}" for c, f in FIELDS])
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_valid_values_construct_invalid_raise(cls, f, data):
    base = cls()
    v = data.draw(_valid_value(f))
    changes = {f.name: v}
    if cls is SHAParameters and f.name in ("supply_pressure", "return_pressure"):
        # keep the cross-field rule return < supply satisfied for the valid draw
        changes = {"supply_pressure": max(v, base.return_pressure) * 2 + 1.0} \
            if f.name == "supply_pressure" else {"return_pressure": v,
                                                 "supply_pressure": v * 2 + 1.0}
    obj = dataclasses.replace(base, **changes)
    assert getattr(obj, f.name) == pytest.approx(float(changes.get(f.name, v)))
    TRIED["valid parameter values"] += 1

    bad = data.draw(_invalid_value(f))
    with pytest.raises(ParameterError) as exc:
        dataclasses.replace(base, **{f.name: bad})
    msg = str(exc.value)
    assert f"{base._section}.{f.name}" in msg and f.metadata["unit"] in msg
    TRIED["invalid parameter values"] += 1
