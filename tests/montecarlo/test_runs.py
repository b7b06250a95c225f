"""The Monte Carlo's final force fight goes through the one force function."""

from __future__ import annotations

import types

import numpy as np
import pytest

from hasctl.montecarlo.runs import _final_fight
from hasctl.parameters import TABLE5


def test_final_fight_is_the_connection_force_difference_in_kn():
    x = np.array([1.2e-3, 0.0, 0.0, -0.4e-3, 0.0, 0.0, 0.3e-3, 0.0])
    res = types.SimpleNamespace(final_state=x)
    p = TABLE5.replace(ema__connection_stiffness=2.0 * TABLE5.ema.connection_stiffness)
    f_s = p.sha.connection_stiffness * (1.2e-3 - 0.3e-3)
    f_m = p.ema.connection_stiffness * (-0.4e-3 - 0.3e-3)
    assert _final_fight(res, p) == pytest.approx((f_s - f_m) / 1000.0, rel=1e-14)
