"""The compiled fault monitors of the flight-control computer, one sample at a time.

:func:`monitor_step` reads only what the flight-control computer has - the measurements
``y`` (after the sensor layer and any sensor fault), which lanes it has active, and the
positions its design model predicts for the command (``xs_hat``, ``xm_hat``: the
reference run of :func:`hasctl.controllers.monitoring.reference_positions`) - never the
injected fault. The logic, its thresholds and what each monitor can isolate are in
docs/model.md, section 'Monitoring and reconfiguration', and in
:mod:`hasctl.controllers.monitoring` (the settings and their packing); this module holds
the layouts of the packed parameters ``mp`` and the state ``ms`` and the compiled step.

Monitors (each a threshold and a persistence: it trips when its signal has been above the
threshold for ``N`` consecutive samples):

- force fight ``|F_s - F_m|`` (measured forces): detects;
- position discrepancy ``|x_s - x_m|`` between the lanes' measured positions: detects;
  these two compare two controlled lanes and run only while both are active (with one
  lane passive the "fight" is the follower's drag and the discrepancy its lag);
- per-lane command-response ``|x_lane - x_hat_lane|`` (an active lane only): isolates
  that lane (the larger of the two residuals, relative to the threshold, if both trip in
  one sample).

A detection without isolation is confirmed for ``N_confirm`` samples; if no lane monitor
isolates within it, active/active operation keeps the primary lane (default the SHA; the
other is passivated), active/standby operation only records it. After one action the monitors
latch (one failure is handled; a second is outside the logic).
"""

from __future__ import annotations

import numpy as np

from ..._jit import njit
from ...plant.layout import IY_FM, IY_FS, IY_XM, IY_XS

__all__ = ["MP_ON", "MP_FF", "MP_FF_N", "MP_PD", "MP_PD_N", "MP_LANE", "MP_LANE_N",
           "MP_CONFIRM_N", "MP_STANDBY", "MP_PRIMARY", "N_MP", "MS_KDET", "MS_WHICH", "MS_KACT",
           "MS_ACTION", "MS_ISOLATED", "MS_LATCH", "N_MS", "WHICH_NAMES", "ACT_NONE",
           "ACT_SHA", "ACT_EMA", "new_monitor_state", "monitor_step"]

# packed monitor parameters
(MP_ON, MP_FF, MP_FF_N, MP_PD, MP_PD_N, MP_LANE, MP_LANE_N, MP_CONFIRM_N, MP_STANDBY,
 MP_PRIMARY) = range(10)
N_MP = 10
"""Length of ``mp``: on (0/1), force-fight threshold [N] and persistence [samples],
discrepancy threshold [m] and persistence [samples], lane threshold [m] and persistence
[samples], confirmation window [samples], operation (0 active/active, 1 active/standby),
primary lane kept on an unisolated detection (0 SHA, 1 EMA)."""

# monitor state
(MS_CFF, MS_CPD, MS_CLS, MS_CLM, MS_KDET, MS_WHICH, MS_KACT, MS_ACTION, MS_ISOLATED,
 MS_LATCH) = range(10)
N_MS = 10
"""Length of ``ms``: four persistence counters [samples], detection sample (-1 none),
which monitor detected (:data:`WHICH_NAMES`), action sample (-1 none), action
(:data:`ACT_NONE`, :data:`ACT_SHA`, :data:`ACT_EMA`: the lane passivated), isolated (1: by
a lane monitor, 0: not isolated), latched (0/1)."""

WHICH_NAMES = ("none", "force-fight", "position-discrepancy", "sha-lane", "ema-lane")
"""Names of ``ms[MS_WHICH]`` 0..4."""
ACT_NONE, ACT_SHA, ACT_EMA = 0, 1, 2
"""Actions: none, passivate the SHA, passivate the EMA."""


def new_monitor_state() -> np.ndarray:
    """A fresh monitor state (counters 0, no detection, no action).

    Returns
    -------
    ndarray, shape (N_MS,)
        Counters [samples] 0, detection and action samples -1, flags 0.
    """
    ms = np.zeros(N_MS)
    ms[MS_KDET] = -1.0
    ms[MS_KACT] = -1.0
    return ms


@njit(inline="always")
def _count(c, above):
    return c + 1.0 if above else 0.0


@njit(inline="always")
def monitor_step(k: int, y: np.ndarray, xs_hat: float, xm_hat: float, act_s: bool,
                 act_m: bool, mp: np.ndarray, ms: np.ndarray) -> int:
    """One sample of the monitors; returns the action (:data:`ACT_NONE`, ``ACT_SHA``,
    ``ACT_EMA``: the lane to passivate now).

    Parameters
    ----------
    k : int
        Sample index [-].
    y : ndarray, shape (N_MEAS,)
        Measurements [m, m, N, N, m/s, m/s].
    xs_hat, xm_hat : float
        Positions the design model predicts for this sample's command [m].
    act_s, act_m : bool
        Whether the SHA, the EMA lane is active.
    mp : ndarray, shape (N_MP,)
        Packed settings.
    ms : ndarray, shape (N_MS,)
        Monitor state, advanced in place (not called once ``ms[MS_LATCH]`` is set).
    """
    both = act_s and act_m
    ms[MS_CFF] = _count(ms[MS_CFF], both and abs(y[IY_FS] - y[IY_FM]) > mp[MP_FF])
    ms[MS_CPD] = _count(ms[MS_CPD], both and abs(y[IY_XS] - y[IY_XM]) > mp[MP_PD])
    r_s = abs(y[IY_XS] - xs_hat) / mp[MP_LANE]
    r_m = abs(y[IY_XM] - xm_hat) / mp[MP_LANE]
    ms[MS_CLS] = _count(ms[MS_CLS], act_s and r_s > 1.0)
    ms[MS_CLM] = _count(ms[MS_CLM], act_m and r_m > 1.0)
    trip_s = ms[MS_CLS] >= mp[MP_LANE_N]
    trip_m = ms[MS_CLM] >= mp[MP_LANE_N]
    if ms[MS_KDET] < 0.0:
        if ms[MS_CFF] >= mp[MP_FF_N]:
            ms[MS_KDET] = k
            ms[MS_WHICH] = 1.0
        elif ms[MS_CPD] >= mp[MP_PD_N]:
            ms[MS_KDET] = k
            ms[MS_WHICH] = 2.0
    if trip_s or trip_m:
        sha = trip_s and (not trip_m or r_s >= r_m)
        if ms[MS_KDET] < 0.0:
            ms[MS_KDET] = k
            ms[MS_WHICH] = 3.0 if sha else 4.0
        ms[MS_KACT] = k
        ms[MS_ACTION] = ACT_SHA if sha else ACT_EMA
        ms[MS_ISOLATED] = 1.0
        ms[MS_LATCH] = 1.0
        return ACT_SHA if sha else ACT_EMA
    if ms[MS_KDET] >= 0.0 and k - ms[MS_KDET] >= mp[MP_CONFIRM_N]:
        ms[MS_LATCH] = 1.0
        if both and mp[MP_STANDBY] == 0.0:       # not isolated: keep the primary lane
            act = ACT_EMA if mp[MP_PRIMARY] == 0.0 else ACT_SHA
            ms[MS_KACT] = k
            ms[MS_ACTION] = act
            return act
    return ACT_NONE
