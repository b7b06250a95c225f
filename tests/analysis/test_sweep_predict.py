"""The sweep's linear prediction (hasctl.analysis.sweep_predict), the one loop assembler's,
against independent ``control.interconnect`` assemblies (tests/_reference_loops.py): the
broken loops and the command response, continuous and at the 10 kHz loop rate, and the
discrete closed-loop poles."""

from __future__ import annotations

import numpy as np
import pytest

from _reference_loops import reference_pid_loops
from hasctl import TABLE5
from hasctl.analysis.sweep import (
    command_response_linear,
    discrete_closed_loop_poles,
    loop_response,
    nyquist_grid,
)
from hasctl.controllers.strategies import get_strategy

DT = 1e-4
GAINS = get_strategy("pid").gains


def _response(sys, w):
    r = sys.frequency_response(w)
    return np.asarray(r.frdata if hasattr(r, "frdata") else r.fresp)[0, 0, :]


@pytest.mark.parametrize("dt", [None, DT])
@pytest.mark.parametrize("loop", ["sha", "ema", None])
def test_prediction_equals_the_interconnect_reference(loop, dt):
    w = nyquist_grid(DT, 200)
    ref = _response(reference_pid_loops(TABLE5, GAINS, dt, loop), w)
    got = (command_response_linear(w, GAINS, TABLE5, dt=dt) if loop is None
           else loop_response(loop, w, GAINS, TABLE5, dt=dt))
    # same loop, two assemblies: rounding only. The reference loses up to 1.2e-6 relative
    # (measured: its transfer functions near z = 1 at low frequency, and where |L| < 1e-6
    # far above the crossovers); the assembler agrees with the transfer-function algebra
    # it replaced to 2e-7 there and to 1.1e-9 wherever |L| > 1e-4
    np.testing.assert_allclose(got, ref, rtol=3e-6)


def test_discrete_closed_loop_poles_equal_the_interconnect_reference():
    ref = np.linalg.eigvals(np.asarray(reference_pid_loops(TABLE5, GAINS, DT).A))
    got = discrete_closed_loop_poles(GAINS, TABLE5, dt=DT)
    # the assembler's PIDs keep e_{k-1} and d_{k-1} (3 states, one more than the
    # transfer function): one extra pole at z = 0 each, which the comparison drops
    big = np.sort_complex(got[np.abs(got) > 1e-6])
    ref = np.sort_complex(ref[np.abs(ref) > 1e-6])
    assert big.size == ref.size
    np.testing.assert_allclose(big, ref, rtol=1e-9, atol=1e-12)
