"""Performance metrics of one run, in the paper's units (Section 5).

Regions (``t_on`` = jerk-load onset, ``t_end`` = end of the run):

- *before the load*: ``0 <= t < t_on`` (the paper's "initial force fighting" region);
- *load region*: ``t_on <= t <= t_end`` (the load, its release and the recovery;
  the paper's regions 2-3 of Figure 8).

Definitions (``e = theta_ref - theta_c`` is the tracking error against the raw
command, as in the paper's Figures 7 and 10):

``initial_force_fight_peak_kN``      max |F_fight| before the load [kN]
``load_force_fight_peak_kN``         max |F_fight| in the load region [kN]
``load_max_deviation_mrad``          max |theta_ref - theta_c| in the load region [mrad]
                                     (the paper's "maximum deviation ... using reference
                                     input signal"); for a step the pre-load error is ~0, so
                                     this is the load-induced deviation
``load_extra_deviation_mrad``        the same minus max |e| over the 0.5 s before the load
                                     [mrad]: the part due to the load for moving commands
``tracking_error_rms/max_{before,after}_load_mrad``  RMS / max of |e| in the two regions
``force_fight_rms_kN``               RMS of F_fight over the whole run [kN]
``sync_error_max_um``, ``sync_error_rms_um``  x_s - x_m [um]
``iae_mrad_s``, ``itae_mrad_s2``     integral of |e| [mrad s] and of t |e| [mrad s^2]
``effort_sha_rms_A``, ``effort_ema_rms_V``  RMS commanded u_sv [A], u_m [V];
``effort_sha_max_A``, ``effort_ema_max_V``  their peaks
``effort_sha_max_over_limit``        peak |u_sv| / the valve current limit [-] (> 1: the
                                     command asked for more than the valve takes)
``effort_ema_max_over_limit``        peak |u_m| / the motor voltage limit [-]
``motor_current_rms_A``              RMS of the EMA motor current i_m [A] (heating)
``motor_current_max_A``              peak |i_m| [A]
``motor_current_max_over_limit``     peak |i_m| / the motor current limit [-]
``time_at_limit_<name>_s``           time with each plant limit active [s] (every sample):
                                     ``isv`` valve current, ``xsv`` spool stroke, ``um``
                                     motor voltage, ``im`` motor current
``fuzzy_inputs_limited_<name>``      samples in which each fuzzy input was limited
``anti_windup_<sha|ema>_s``          time an integrator was held [s]

The effort metrics are of the samples: the commands held over each sample and the motor
current at the sample instants (the state the loop logs); the limits are the simulated
plant's (``sha.max_current``, ``ema.max_voltage``, ``ema.max_current``), also with
``limits = false`` (the ratio then says how far past them the run went). Without limits
given (:func:`finish_metrics` and :func:`compute_metrics` called without ``limits``) the
ratios are NaN; without ``i_m`` (:func:`compute_metrics`) the motor-current metrics are.

Without a load (``load.enabled = false``) the load region starts at ``load.start_time``
all the same, so the regions stay comparable between runs with and without load.

Two implementations of the same definitions, checked against each other in the tests:
:func:`accumulate` (compiled, called by the engine at *every* sample, with compensated
sums; :func:`finish_metrics` turns its accumulators into the metrics) and
:func:`compute_metrics` (numpy, from logged arrays; the reference, and what a user's
own log gives). They agree to ~1e-16 relative on a full-rate log; with a decimated log
the engine's metrics still use every sample.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._jit import njit
from .layout import (
    A_AE,
    A_E2A,
    A_E2B,
    A_EMA,
    A_EMB,
    A_EMPRE,
    A_FF2,
    A_FFMA,
    A_FFMB,
    A_IM2,
    A_IMM,
    A_NA,
    A_NALL,
    A_NB,
    A_NPRE,
    A_SY2,
    A_SYM,
    A_TAE,
    A_UM2,
    A_UMM,
    A_US2,
    A_USM,
    COUNT_NAMES,
    N_ACC,
)

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike

__all__ = ["compute_metrics", "accumulate", "finish_metrics", "new_accumulators", "load_region",
           "itae", "trapezoid_integral", "peak_abs"]


def new_accumulators() -> np.ndarray:
    """Fresh accumulators for :func:`accumulate` (zeros; maxima start at -inf [units of their
    metric, e.g. kN, mrad])."""
    acc = np.zeros(N_ACC)
    for i in (A_FFMB, A_FFMA, A_EMB, A_EMA, A_EMPRE, A_SYM, A_USM, A_UMM, A_IMM):
        acc[i] = -np.inf
    return acc


@njit
def _kahan(acc, i, v):
    y = v - acc[i + 1]
    t = acc[i] + y
    acc[i + 1] = (t - acc[i]) - y
    acc[i] = t


@njit
def accumulate(acc: np.ndarray, t: float, t_on: float, x_r: float, x_c: float, r_c: float,
               f_s: float, f_m: float, x_s: float, x_m: float, u_sv: float, u_m: float, i_m: float
              ) -> None:
    """Add one sample to the metric accumulators (in place).

    Parameters
    ----------
    acc : ndarray, shape (N_ACC,)
        Accumulators (:data:`hasctl.simulation.layout.ACC_NAMES`).
    t, t_on : float
        Sample time and load onset [s].
    x_r, x_c : float
        Command and surface position at the attachment [m].
    r_c : float
        Lever arm [m] (``theta = x / r_c``).
    f_s, f_m : float
        Actuator forces [N].
    x_s, x_m : float
        Actuator positions [m].
    u_sv, u_m : float
        Commanded valve current [A] and motor voltage [V].
    i_m : float
        EMA motor current at the sample [A].
    """
    e = abs((x_r / r_c - x_c / r_c) * 1e3)
    ff = abs((f_s - f_m) * 1e-3)
    sync = (x_s - x_m) * 1e6
    if t < t_on:
        acc[A_NB] += 1.0
        acc[A_FFMB] = max(acc[A_FFMB], ff)
        acc[A_EMB] = max(acc[A_EMB], e)
        _kahan(acc, A_E2B, e * e)
        if t >= t_on - 0.5:
            acc[A_NPRE] += 1.0
            acc[A_EMPRE] = max(acc[A_EMPRE], e)
    else:
        acc[A_NA] += 1.0
        acc[A_FFMA] = max(acc[A_FFMA], ff)
        acc[A_EMA] = max(acc[A_EMA], e)
        _kahan(acc, A_E2A, e * e)
    acc[A_NALL] += 1.0
    _kahan(acc, A_FF2, ff * ff)
    acc[A_SYM] = max(acc[A_SYM], abs(sync))
    _kahan(acc, A_SY2, sync * sync)
    _kahan(acc, A_AE, e)
    _kahan(acc, A_TAE, t * e)
    _kahan(acc, A_US2, u_sv * u_sv)
    _kahan(acc, A_UM2, u_m * u_m)
    acc[A_USM] = max(acc[A_USM], abs(u_sv))
    acc[A_UMM] = max(acc[A_UMM], abs(u_m))
    _kahan(acc, A_IM2, i_m * i_m)
    acc[A_IMM] = max(acc[A_IMM], abs(i_m))


def _count_metrics(m, counts, count_names, dt):
    for name, c in zip(count_names, counts, strict=True):
        if name.startswith("lim_"):
            m[f"time_at_limit_{name[4:]}_s"] = float(c * dt)
        elif name.startswith("fzlim_"):
            m[f"fuzzy_inputs_limited_{name[6:]}"] = int(c)
        else:
            m[f"anti_windup_{name[3:]}_s"] = float(c * dt)
    return m


def _ratio(peak, limits, i):
    return peak / float(limits[i]) if limits is not None else math.nan


def finish_metrics(acc: np.ndarray, counts: np.ndarray, dt: float,
                   limits: Sequence[float] | None = None) -> dict:
    """The metrics of the module docstring from the loop's accumulators.

    Parameters
    ----------
    acc : ndarray
        Accumulators after the run (:func:`accumulate`).
    counts : ndarray
        Per-sample counters (limits, limited fuzzy inputs, anti-windup).
    dt : float
        Controller sample period [s].
    limits : sequence of 3 floats, optional
        ``(valve current [A], motor voltage [V], motor current [A])`` limits of the
        simulated plant, for the ``*_over_limit`` ratios (NaN without).

    Returns
    -------
    dict
        Metric name -> float (units in the names); NaN for an empty region.
    """
    def mx(i, n):
        return float(acc[i]) if acc[n] > 0 else math.nan

    def rms(i, n):
        return math.sqrt(acc[i] / acc[n]) if acc[n] > 0 else math.nan

    m = {
        "initial_force_fight_peak_kN": mx(A_FFMB, A_NB),
        "load_force_fight_peak_kN": mx(A_FFMA, A_NA),
        "load_max_deviation_mrad": mx(A_EMA, A_NA),
        "load_extra_deviation_mrad": mx(A_EMA, A_NA) - (float(acc[A_EMPRE])
                                                          if acc[A_NPRE] > 0 else 0.0),
        "tracking_error_rms_before_load_mrad": rms(A_E2B, A_NB),
        "tracking_error_max_before_load_mrad": mx(A_EMB, A_NB),
        "tracking_error_rms_after_load_mrad": rms(A_E2A, A_NA),
        "tracking_error_max_after_load_mrad": mx(A_EMA, A_NA),
        "force_fight_rms_kN": rms(A_FF2, A_NALL),
        "sync_error_max_um": mx(A_SYM, A_NALL),
        "sync_error_rms_um": rms(A_SY2, A_NALL),
        "iae_mrad_s": float(acc[A_AE] * dt),
        "itae_mrad_s2": float(acc[A_TAE] * dt),
        "effort_sha_rms_A": rms(A_US2, A_NALL),
        "effort_ema_rms_V": rms(A_UM2, A_NALL),
        "effort_sha_max_A": mx(A_USM, A_NALL),
        "effort_ema_max_V": mx(A_UMM, A_NALL),
    }
    m["effort_sha_max_over_limit"] = _ratio(m["effort_sha_max_A"], limits, 0)
    m["effort_ema_max_over_limit"] = _ratio(m["effort_ema_max_V"], limits, 1)
    m["motor_current_rms_A"] = rms(A_IM2, A_NALL)
    m["motor_current_max_A"] = mx(A_IMM, A_NALL)
    m["motor_current_max_over_limit"] = _ratio(m["motor_current_max_A"], limits, 2)
    return _count_metrics(m, counts, COUNT_NAMES, dt)


def load_region(t: ArrayLike, t_on: float) -> np.ndarray:
    """Mask of the *load region* of the module docstring: ``t_on <= t`` (to the run's end).

    The "before the load" region is its complement. :func:`compute_metrics` uses it, and
    so do the load-induced metrics of :mod:`hasctl.analysis.load_rejection`; the compiled
    :func:`accumulate` tests the same ``t < t_on`` per sample.

    Parameters
    ----------
    t : array_like
        Sample times [s].
    t_on : float
        Load onset [s] (``scenario.load.start_time``, also when the load is disabled).

    Returns
    -------
    ndarray of bool
    """
    return np.asarray(t) >= t_on


def trapezoid_integral(y: ArrayLike, x: ArrayLike) -> np.ndarray | float:
    """Trapezoidal rule along the last axis (numpy 1.26 and 2.x alike).

    Parameters
    ----------
    y : array_like, shape (..., n)
        Integrand samples [any unit].
    x : array_like, shape (n,)
        Sample abscissae [s], increasing.

    Returns
    -------
    float or ndarray, shape (...)
        ``sum 0.5 (y[k] + y[k+1]) (x[k+1] - x[k])`` [unit of y times s].
    """
    y = np.asarray(y)
    return 0.5 * np.sum((y[..., 1:] + y[..., :-1]) * np.diff(x), axis=-1)


def itae(t: ArrayLike, abs_error: ArrayLike, *, rule: str, t_origin: float = 0.0,
         dt: float | None = None) -> np.ndarray | float:
    """Integral of the time-weighted absolute error, ``int (t - t_origin) |e| dt``: the one home.

    Two quantities of the package are this integral, and differ on purpose:

    - the *run metric* ``itae_mrad_s2`` of :func:`compute_metrics` (and of the compiled
      :func:`accumulate`, which sums the same terms per sample): ``rule="rectangle"``,
      ``t_origin = 0`` (the run's start), every sample of the run;
    - the *tuning cost's ITAE term* of :func:`hasctl.tuning.cost.tracking_cost`:
      ``rule="trapezoid"``, ``t_origin`` = the scenario start (or the caller's), over the
      cost window only.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], increasing.
    abs_error : array_like, shape (..., n)
        ``|e|`` at the samples [mrad] (a batch along the leading axes).
    rule : {"rectangle", "trapezoid"}
        ``"rectangle"``: ``sum (t_k - t_origin) |e_k| dt`` (left rectangles of width ``dt``);
        ``"trapezoid"``: the trapezoidal rule on the samples of ``(t - t_origin) |e|``.
    t_origin : float
        Time origin of the weight [s].
    dt : float, optional
        Rectangle width [s] (``"rectangle"`` only; default ``t[1] - t[0]``).

    Returns
    -------
    float or ndarray, shape (...)
        ITAE [mrad s^2] for ``|e|`` in [mrad].
    """
    t = np.asarray(t, dtype=float)
    weighted = (t - t_origin) * np.asarray(abs_error, dtype=float)
    if rule == "trapezoid":
        return trapezoid_integral(weighted, t)
    if rule != "rectangle":
        raise ValueError(f"itae: rule = {rule!r}; allowed 'rectangle', 'trapezoid'")
    step = float(t[1] - t[0]) if dt is None else dt
    return np.sum(weighted, axis=-1) * step


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def peak_abs(x: np.ndarray) -> float:
    """Largest ``|x|`` of the samples, NaN for none: every peak metric's one rule.

    Parameters
    ----------
    x : ndarray
        Samples [any unit], e.g. one region of a run's error [mrad].

    Returns
    -------
    float
        ``max |x|`` [unit of x]; NaN for an empty region.
    """
    return float(np.max(np.abs(x))) if x.size else float("nan")


_max = peak_abs


def compute_metrics(t: np.ndarray, theta_ref: np.ndarray, theta_c: np.ndarray, f_fight: np.ndarray,
                    x_s: np.ndarray, x_m: np.ndarray, u_sv: np.ndarray, u_m: np.ndarray,
                    t_on: float, counts: np.ndarray, count_names: Sequence[str], dt: float,
                    i_m: np.ndarray | None = None, limits: Sequence[float] | None = None) -> dict:
    """Compute the metrics of the module docstring.

    Parameters
    ----------
    t : ndarray
        Logged times [s].
    theta_ref, theta_c : ndarray
        Command and surface angle [rad].
    f_fight : ndarray
        Force fight F_s - F_m [N].
    x_s, x_m : ndarray
        Actuator positions [m].
    u_sv, u_m : ndarray
        Commanded valve current [A] and motor voltage [V].
    t_on : float
        Load onset [s].
    counts : ndarray
        Per-sample counts of the engine (limits, limited fuzzy inputs, anti-windup).
    count_names : sequence of str
        Names of ``counts``.
    dt : float
        Controller sample period [s].
    i_m : ndarray, optional
        EMA motor current [A] (the motor-current metrics are NaN without).
    limits : sequence of 3 floats, optional
        ``(valve current [A], motor voltage [V], motor current [A])`` limits, for the
        ``*_over_limit`` ratios (NaN without).

    Returns
    -------
    dict
        Metric name -> float (units in the names).
    """
    e = (theta_ref - theta_c) * 1e3
    after = load_region(t, t_on)
    before = ~after
    pre = before & (t >= t_on - 0.5)
    ff = f_fight * 1e-3
    sync = (x_s - x_m) * 1e6
    dt_log = t[1] - t[0] if t.size > 1 else dt
    m = {
        "initial_force_fight_peak_kN": _max(ff[before]),
        "load_force_fight_peak_kN": _max(ff[after]),
        "load_max_deviation_mrad": _max(e[after]),
        "load_extra_deviation_mrad": _max(e[after]) - (_max(e[pre]) if pre.any() else 0.0),
        "tracking_error_rms_before_load_mrad": _rms(e[before]),
        "tracking_error_max_before_load_mrad": _max(e[before]),
        "tracking_error_rms_after_load_mrad": _rms(e[after]),
        "tracking_error_max_after_load_mrad": _max(e[after]),
        "force_fight_rms_kN": _rms(ff),
        "sync_error_max_um": _max(sync),
        "sync_error_rms_um": _rms(sync),
        "iae_mrad_s": float(np.sum(np.abs(e)) * dt_log),
        "itae_mrad_s2": float(itae(t, np.abs(e), rule="rectangle", dt=dt_log)),
        "effort_sha_rms_A": _rms(u_sv),
        "effort_ema_rms_V": _rms(u_m),
        "effort_sha_max_A": _max(u_sv),
        "effort_ema_max_V": _max(u_m),
    }
    i_m = np.zeros(0) if i_m is None else np.asarray(i_m, dtype=float)
    m["effort_sha_max_over_limit"] = _ratio(m["effort_sha_max_A"], limits, 0)
    m["effort_ema_max_over_limit"] = _ratio(m["effort_ema_max_V"], limits, 1)
    m["motor_current_rms_A"] = _rms(i_m)
    m["motor_current_max_A"] = _max(i_m)
    m["motor_current_max_over_limit"] = _ratio(m["motor_current_max_A"], limits, 2)
    return _count_metrics(m, counts, count_names, dt)
