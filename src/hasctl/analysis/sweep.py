"""Sine-stream frequency-response estimation of the nonlinear sampled-data loop, and the
discrete-time linear prediction it validates.

Method (docs/frequency_response.md, 'Validation against the nonlinear loop'):

- **Frequencies** on a log grid from :data:`F_MIN_HZ` (0.1 Hz) to :data:`NYQUIST_FRACTION`
  (0.2) of the Nyquist frequency, each snapped so that a period is a whole number of
  samples ``N_p = d m`` with ``m >= 128`` logged samples per period where ``N_p`` allows
  (``d`` the log decimation; every sample above 78 Hz at 10 kHz): ``f = f_s / N_p``.
- **Run**: the nonlinear loop of :func:`hasctl.simulation.simulate` (every limit on, the
  command at zero, no load, ideal sensors), with ``d_k = A sin(2 pi f t_k)`` added at the
  break point (:mod:`hasctl.simulation.injection`): the SHA's valve current or the EMA's
  motor voltage. Settling: ``max(3, ceil(T_s f))`` periods with ``T_s`` =
  :data:`SETTLE_TIME_S`, then :data:`AVERAGE_PERIODS` periods are analysed.
- **First harmonic** of each record over those whole periods (the DFT bin of the
  fundamental, :func:`harmonics`); the two-signal estimate at the break point with the
  loop closed, ``L(j omega) = -C_1 / U_1``, ``U_1 = C_1 + D_1`` (controller output plus
  injection, before the actuator's saturation); ``distortion`` = RMS of the harmonics 2..
  of ``u`` over its fundamental; ``settling residue`` = relative change of ``L`` between
  the last two periods.
- **Jobs**: each frequency is one independent run of
  :func:`~hasctl.simulation.simulate_many` (its own log decimation; the analysis runs in
  the worker as the batch's ``reduce``, so only the point travels back), on the local pool
  or any executor (``hasctl sweep --dask``).
- **Closed loop** (``loop = "command"``): a command sine of amplitude ``A`` [rad] and the
  estimate ``T(j omega) = Theta_c,1 / Theta_ref,1``.

The linear prediction (the loop as implemented: ZOH plant, each PID as the kernel
computes it) is in :mod:`hasctl.analysis.sweep_predict`, the grid and the first-harmonic
estimation in :mod:`hasctl.analysis.sweep_estimate`; this module runs the sine stream,
records and validates it, and re-exports both modules' names.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, check_real
from ..parameters import TABLE5
from .sweep_estimate import (
    F_MIN_HZ,
    MIN_LOG_PER_PERIOD,
    NYQUIST_FRACTION,
    first_harmonic_ratio,
    frequency_grid,
    harmonics,
    sampled_margins,
    snap_frequency,
)
from .sweep_predict import (
    command_response_linear,
    discrete_closed_loop_poles,
    discrete_margins,
    discrete_pid_response,
    loop_response,
    nyquist_grid,
    strategy_loop_response,
)

if TYPE_CHECKING:
    from collections.abc import Callable

    import control
    from numpy.typing import ArrayLike

    from ..controllers.design import DesignModel
    from ..controllers.gains import GainSet
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions

__all__ = ["F_MIN_HZ", "NYQUIST_FRACTION", "SETTLE_TIME_S", "AVERAGE_PERIODS",
           "MIN_LOG_PER_PERIOD", "LOOPS", "snap_frequency", "frequency_grid", "harmonics",
           "discrete_pid_response", "loop_response", "strategy_loop_response",
           "first_harmonic_ratio",
           "command_response_linear", "SweepPoint", "Sweep", "sine_stream", "TOL_DB",
           "TOL_DEG", "VALIDATION_AMPLITUDE", "nyquist_grid", "discrete_margins",
           "sampled_margins", "sweep_record", "validation_study",
           "discrete_closed_loop_poles", "closed_loop_figures"]

SETTLE_TIME_S = 6.0
"""Settling before the analysed periods [s], and never less than three periods: the
slowest closed-loop pole of the pid loops (-0.94 rad/s) leaves exp(-5.6) = 4e-3 of the
start-up transient at the first analysed period, and less at the faster frequencies'
later ones; what is left is reported per point as the settling residue (measured
<= 7e-5 with the stored gains)."""
AVERAGE_PERIODS = 2
"""Periods analysed per frequency [-]."""
LOOPS = {"sha": ("u_sv", "A"), "ema": ("u_m", "V"), "command": (None, "rad")}
"""Break point -> (injected channel, unit of the amplitude)."""


@dataclass
class SweepPoint:
    """One frequency of a sine stream.

    Attributes
    ----------
    frequency_hz : float
        Snapped frequency [Hz].
    response : complex
        The estimate (``L`` or ``T``) [-].
    distortion : float
        RMS of the harmonics 2..10 of the analysed input over its fundamental [-].
    residue : float
        Relative change of the estimate between the last two periods [-].
    input_amplitude : float
        ``|U_1|`` at the break point [A or V]; for the command response ``|Theta_ref,1|``
        [rad].
    limited_fraction : float
        Fraction of the analysed samples with any actuator limit or anti-windup hold
        active, in either lane [-].
    settle_periods : int
        Periods run before the analysed ones [-].
    """

    frequency_hz: float
    response: complex
    distortion: float
    residue: float
    input_amplitude: float
    limited_fraction: float
    settle_periods: int


@dataclass
class Sweep:
    """A sine stream at one break point and amplitude (:func:`sine_stream`).

    Attributes
    ----------
    loop : str
        ``"sha"``, ``"ema"`` or ``"command"``.
    amplitude : float
        Injected amplitude [A, V or rad].
    strategy : str
        Strategy name.
    points : list of SweepPoint
    """

    loop: str
    amplitude: float
    strategy: str
    points: list

    @property
    def omega(self) -> np.ndarray:
        """Frequencies [rad/s]."""
        return 2.0 * np.pi * np.array([p.frequency_hz for p in self.points])

    @property
    def response(self) -> np.ndarray:
        """The estimate at :attr:`omega` [-]."""
        return np.array([p.response for p in self.points])

    def frd(self) -> control.FrequencyResponseData:
        """The estimate as a python-control ``FrequencyResponseData``."""
        import control
        return control.frd(self.response, self.omega)


_LIMITS = ("lim_isv", "lim_xsv", "lim_um", "lim_im", "aw_sha", "aw_ema")
"""Log columns of the limits and anti-windup holds: any of them active makes a sample
"limited" (the loop is then not the linear one, whichever lane it is in)."""


def settling_periods(f_hz: float) -> int:
    """Periods a point settles before its analysed periods: ``max(3, ceil(T_s f))`` [-].

    Parameters
    ----------
    f_hz : float
        Snapped frequency [Hz]; ``T_s`` = :data:`SETTLE_TIME_S` [s].

    Returns
    -------
    int
    """
    return max(3, math.ceil(SETTLE_TIME_S * f_hz))


def point_scenario(loop: str, amplitude: float, f_hz: float, sample_rate: float):
    """The run of one frequency: scenario and log decimation (module docstring).

    Parameters
    ----------
    loop : {"sha", "ema", "command"}
        Break point.
    amplitude : float
        Injected amplitude: [A], [V] or [rad].
    f_hz : float
        Wanted frequency [Hz] (snapped, :func:`snap_frequency`).
    sample_rate : float
        Loop rate [Hz].

    Returns
    -------
    tuple
        ``(scenario, log_every)``: the settling plus averaging periods of the snapped
        frequency, logged at ``log_every`` samples [-].
    """
    from ..simulation.injection import Injection
    from ..simulation.scenarios import Command, JerkLoad, Scenario
    f, n_p, d = snap_frequency(f_hz, sample_rate)
    settle = settling_periods(f)
    duration = (settle + AVERAGE_PERIODS) * n_p / sample_rate
    if loop == "command":
        sc = Scenario("sweep", Command("sine", amplitude=amplitude, frequency=f),
                      JerkLoad(enabled=False), duration=duration, sample_rate=sample_rate)
    else:
        sc = Scenario("sweep", Command("step", amplitude=0.0), JerkLoad(enabled=False),
                      duration=duration, sample_rate=sample_rate,
                      injection=Injection(str(LOOPS[loop][0]), amplitude, f))
    return sc, d


def analyse_point(loop: str, r) -> SweepPoint:
    """First harmonics, distortion, residue and limits of one frequency's run.

    Runs in the worker (the ``reduce`` of :func:`~hasctl.simulation.simulate_many`): only
    the point travels back.

    Parameters
    ----------
    loop : {"sha", "ema", "command"}
        Break point.
    r : SimulationResult
        The run of :func:`point_scenario`'s scenario.

    Returns
    -------
    SweepPoint
    """
    sc = r.scenario
    sample_rate = sc.sample_rate
    f = sc.command.frequency if loop == "command" else sc.injection.frequency
    # f is already snapped (f = f_s / N_p): recover N_p by rounding and take the run's own
    # decimation; snapping again could pick another d (N_p / 128 floors differently)
    n_p = int(round(sample_rate / f))
    d = r.log_every
    if n_p % d:
        raise ParameterError(f"sweep point at {f:g} Hz: {n_p} samples per period is not a "
                             f"multiple of the log decimation {d}; allowed: the scenario "
                             "and decimation of point_scenario")
    settle = settling_periods(f)
    m = n_p // d
    k = np.arange(r.log.shape[0]) * d
    if loop == "command":
        num_rec, den_rec = r.raw("x_c"), r.raw("x_r")
    else:
        c = r.raw(LOOPS[loop][0])
        inj = r.job.injection[k]
        num_rec, den_rec = -c, c + inj

    n_rec = len(num_rec)
    resp, hd = first_harmonic_ratio(num_rec[n_rec - AVERAGE_PERIODS * m:],
                                    den_rec[n_rec - AVERAGE_PERIODS * m:], m,
                                    AVERAGE_PERIODS)
    prev, _ = first_harmonic_ratio(num_rec[n_rec - 2 * m:n_rec - m],
                                   den_rec[n_rec - 2 * m:n_rec - m], m, 1)
    lastp, _ = first_harmonic_ratio(num_rec[n_rec - m:], den_rec[n_rec - m:], m, 1)
    last = slice(n_rec - AVERAGE_PERIODS * m, n_rec)
    hs = harmonics(den_rec[last], m, AVERAGE_PERIODS, 10)
    dist = float(np.sqrt(np.sum(np.abs(hs[1:]) ** 2)) / abs(hs[0]))
    flags = np.zeros(len(num_rec[last]), dtype=bool)
    for col in _LIMITS:
        flags |= r.raw(col)[last] != 0.0
    lim = float(np.mean(flags))     # x_c / x_r for the command: r_c cancels
    return SweepPoint(frequency_hz=f, response=complex(resp), distortion=dist,
                      residue=float(abs(lastp - prev) / abs(lastp)),
                      input_amplitude=float(abs(hd)), limited_fraction=lim,
                      settle_periods=int(settle))


def sine_stream(loop: str, amplitude: float, frequencies: ArrayLike | None = None,
                strategy: Strategy | None = None, params: HASParameters = TABLE5,
                options: PlantOptions | None = None, sample_rate: float = 10_000.0,
                workers: int = 1, design: DesignModel | None = None, executor: Any = None,
                progress: Callable[..., Any] | bool | None = None) -> Sweep:
    """Sine-stream estimate at one break point (module docstring).

    Parameters
    ----------
    loop : {"sha", "ema", "command"}
        Break point: SHA valve current, EMA motor voltage, or the pilot command (the
        closed-loop response ``theta_c / theta_ref``).
    amplitude : float
        Injected amplitude: [A] (``sha``), [V] (``ema``), [rad] (``command``).
    frequencies : array_like, optional
        Wanted frequencies [Hz] (each snapped); default :func:`frequency_grid`.
    strategy : Strategy, optional
        Default the ``pid`` strategy (the stored tuned gains).
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options (default: linear valve law, limits on).
    sample_rate : float
        Loop rate [Hz].
    workers : int
        Worker processes of the local pool (1: in this process).
    design : DesignModel, optional
        The controller's design model (default the strategy's, else the simulated plant,
        as in :func:`hasctl.simulation.simulate`).
    executor : object with ``map``, optional
        Where the frequencies run (one independent job each, through
        :func:`~hasctl.simulation.simulate_many`): e.g. a Dask client's
        ``get_executor()``; default the local pool of ``workers``.
    progress : callable, bool or None
        None: a tqdm bar of the frequencies on a terminal, quiet otherwise; False: quiet;
        a callable: ``progress(done)`` after each finished frequency
        (:func:`hasctl._progress.progress_bar`).

    Returns
    -------
    Sweep
    """
    from ..controllers.strategies import get_strategy
    from ..plant.options import PlantOptions
    if loop not in LOOPS:
        raise ParameterError(f"loop = {loop!r} is not allowed; allowed: "
                             f"{', '.join(LOOPS)}")
    check_real("amplitude", amplitude, LOOPS[loop][1], low=0.0)
    strategy = get_strategy("pid") if strategy is None else strategy
    options = PlantOptions() if options is None else options
    freqs = (frequency_grid(sample_rate) if frequencies is None
             else np.asarray(frequencies, dtype=float))
    for f in freqs:
        check_real("frequency", f, "Hz", low=0.0, high=0.5 * sample_rate)
    if design is not None:
        strategy = strategy.replace(design=design)
    runs = [point_scenario(loop, amplitude, float(f), sample_rate) for f in freqs]
    from .._progress import progress_bar
    from ..simulation.batch import simulate_many
    update, close = progress_bar(progress, len(runs), 0, f"sweep {loop}", "frequency")
    try:
        points = simulate_many([(sc, strategy, params, options) for sc, _ in runs],
                               executor=executor, workers=workers,
                               log_every=[d for _, d in runs],
                               reduce=functools.partial(analyse_point, loop),
                               progress=lambda done, _total: update(done))
    finally:
        close()
    return Sweep(loop=loop, amplitude=float(amplitude), strategy=strategy.name,
                 points=points)


TOL_DB = 0.1
"""Agreement the validation asks of the estimate against the discrete-time loop [dB]."""
TOL_DEG = 0.5
"""Same, phase [deg]. Derivation: the settling residue is below 1e-3 (0.009 dB) after
:data:`SETTLE_TIME_S`, harmonic leakage is zero over whole periods of a snapped frequency,
and at the validation's small amplitude no limit acts: what is left is the plant's
nonlinearity, measured at 1e-3 dB and 3e-4 deg (tests/test_sweep.py)."""
VALIDATION_AMPLITUDE = {"sha": 0.005, "ema": 0.5}
"""Small injection amplitudes of the validation [A], [V]: no limit acts (checked per
point)."""


def sweep_record(sw: Sweep, linear: ArrayLike | None = None) -> dict:
    """``results.json`` record of one sweep against an optional linear prediction.

    Parameters
    ----------
    sw : Sweep
        The estimate.
    linear : array_like of complex, optional
        The discrete-time linear prediction at ``sw.omega`` (None: none exists, e.g. a
        scheduled strategy).

    Returns
    -------
    dict
        ``frequency_rad_s``, ``estimate`` / ``linear`` (``magnitude_db``, ``phase_deg``),
        ``difference`` (dB, deg), ``distortion`` [-], ``settling_residue`` [-],
        ``input_amplitude`` [A, V or rad], ``limited_fraction`` [-], ``settle_periods``,
        ``margins`` (``estimate``, ``linear``; loops only), ``closed_loop`` (bandwidth
        [rad/s] and peak [dB] of the estimate and the prediction; command response only).
    """
    def bode(L):
        L = np.asarray(L, dtype=complex)
        return {"magnitude_db": (20 * np.log10(np.abs(L))).tolist(),
                "phase_deg": np.degrees(np.unwrap(np.angle(L))).tolist()}

    est = sw.response
    rec = {"loop": sw.loop, "amplitude": sw.amplitude, "strategy": sw.strategy,
           "frequency_rad_s": sw.omega.tolist(), "estimate": bode(est),
           "distortion": [p.distortion for p in sw.points],
           "settling_residue": [p.residue for p in sw.points],
           "input_amplitude": [p.input_amplitude for p in sw.points],
           "limited_fraction": [p.limited_fraction for p in sw.points],
           "settle_periods": [p.settle_periods for p in sw.points],
           "averaged_periods": AVERAGE_PERIODS, "linear": None, "difference": None}
    if linear is not None:
        lin = np.asarray(linear, dtype=complex)
        rec["linear"] = bode(lin)
        rec["difference"] = {"db": (20 * np.log10(np.abs(est / lin))).tolist(),
                             "deg": np.degrees(np.angle(est / lin)).tolist()}
    if sw.loop != "command":
        rec["margins"] = {"estimate": sampled_margins(sw.omega, est),
                          "linear": None if linear is None
                          else sampled_margins(sw.omega, linear)}
    else:
        rec["closed_loop"] = {"estimate": closed_loop_figures(sw.omega, est),
                              "linear": None if linear is None
                              else closed_loop_figures(sw.omega, linear)}
    return rec


def closed_loop_figures(w: ArrayLike, T: ArrayLike) -> dict:
    """Bandwidth and peak of a sampled command response.

    Parameters
    ----------
    w : array_like
        Frequencies [rad/s], ascending.
    T : array_like of complex
        ``theta_c / theta_ref`` [-].

    Returns
    -------
    dict
        ``bandwidth_3db_rad_s`` (first fall below -3 dB, interpolated in log frequency;
        None if it stays above on the grid), ``peak_db``, ``peak_rad_s``.
    """
    w = np.asarray(w, dtype=float)
    db = 20 * np.log10(np.abs(np.asarray(T, dtype=complex)))
    bw = None
    for i in range(len(w) - 1):
        if db[i] >= -3.0 > db[i + 1]:
            s = (db[i] + 3.0) / (db[i] - db[i + 1])
            bw = float(np.exp(np.log(w[i]) + s * (np.log(w[i + 1]) - np.log(w[i]))))
            break
    k = int(np.argmax(db))
    return {"bandwidth_3db_rad_s": bw, "peak_db": float(db[k]), "peak_rad_s": float(w[k])}


def validation_study(gains: GainSet, params: HASParameters = TABLE5, quick: bool = False,
                     workers: int = 1) -> dict:
    """The frequency report's validation: each pid loop estimated at small amplitude on the
    nonlinear loop against its discrete-time linear prediction.

    Parameters
    ----------
    gains : GainSet
        The analysed PID gains [A/m, V/m, ...] (a fixed-gain ``pid`` strategy with them is
        simulated).
    params : HASParameters
        Plant (SI).
    quick : bool
        Four frequencies instead of twelve.
    workers : int
        Worker processes.

    Returns
    -------
    dict
        ``{loop: record}`` (:func:`sweep_record`) with ``passed`` (every point within
        :data:`TOL_DB` and :data:`TOL_DEG` up to 0.2 x Nyquist, no limit active),
        ``max_error_db`` [dB], ``max_error_deg`` [deg], ``tolerance``.
    """
    from ..controllers.strategies import get_strategy
    st = get_strategy("pid").replace(gains=gains, name="pid")
    sr = 10_000.0
    freqs = (frequency_grid(sr, 4) if quick else frequency_grid(sr, 12))
    out = {}
    for loop in ("sha", "ema"):
        sw = sine_stream(loop, VALIDATION_AMPLITUDE[loop], freqs, st, params,
                         workers=workers, progress=False)
        lin = loop_response(loop, sw.omega, gains, params, dt=1.0 / sr)
        rec = sweep_record(sw, lin)
        edb = float(np.max(np.abs(rec["difference"]["db"])))
        edeg = float(np.max(np.abs(rec["difference"]["deg"])))
        quiet = all(p.limited_fraction == 0.0 for p in sw.points)
        rec.update(max_error_db=edb, max_error_deg=edeg,
                   tolerance={"db": TOL_DB, "deg": TOL_DEG,
                              "up_to_hz": NYQUIST_FRACTION * 0.5 * sr},
                   passed=bool(edb <= TOL_DB and edeg <= TOL_DEG and quiet))
        out[loop] = rec
    return out
