"""One-run broadband estimate of the nonlinear sampled-data loop: a periodic multisine,
chirp or PRBS at a break point, averaged over whole periods after the transients.

Method (docs/frequency_response.md, 'Broadband estimation'):

- **Run**: the loop of the sine stream (:mod:`hasctl.analysis.sweep`: every limit on, the
  command at zero, no load; ideal sensors unless ``sensors`` is given), with the periodic
  signal ``d`` of :mod:`hasctl.simulation.excitation` (peak ``amplitude`` [A or V])
  added at the break point: ``P_s`` settling periods, then ``P`` analysed periods, all
  in one simulation of ``(P_s + P) T`` simulated seconds, every sample logged.
- **Spectra per period** ``p``: the DFT bins ``k`` of the excited lines of the plant input
  at the break point ``u = c + d`` (controller output plus injection, before the
  saturation) and of ``y = -c``: ``U_p(k)``, ``Y_p(k)``.
- **Estimate** (the two-signal method of the sine stream, on every line):
  ``L(k) = sum_p Y_p / sum_p U_p`` = ``S_yd / S_ud`` (cross spectra with the known,
  identical-per-period excitation; Pintelon & Schoukens 2012, Sec. 2.5 and 7.2): unbiased
  with noise on both signals, which a closed loop puts there (the feedback correlates the
  plant input with the sensor noise, which biases ``H1`` towards ``-1``).
- **H1 and coherence**: ``H1 = S_yu / S_uu`` and ``gamma^2 = |S_yu|^2 / (S_uu S_yy)``
  with the auto and cross spectra averaged over the ``P`` periods (rectangular window,
  one period per segment: what ``scipy.signal.csd`` / ``coherence`` give with
  ``nperseg = N``, ``window = "boxcar"``, ``noverlap = 0``). Noise, and whatever the
  transient left, make the periods differ and ``gamma^2 < 1``.
- **Coherence-based error bound**: the normalised random error of a frequency-response
  estimate from ``n_d = P`` averages, ``epsilon = sqrt(1 - gamma^2) / (|gamma|
  sqrt(2 n_d))`` (Bendat & Piersol 2010, Eq. 9.90: one standard deviation of ``|L|``
  relative, and of ``angle L`` in rad).
- **Distortion** (multisine): RMS of the input spectrum on the unexcited harmonics up to
  the highest line over its RMS on the excited ones (nonlinear distortion appears at the
  unexcited harmonics, Pintelon & Schoukens 2012, ch. 3); ``limited_fraction``: fraction
  of analysed samples with any limit or anti-windup hold active (the sine stream's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, check_choice, check_real
from ..parameters import TABLE5

if TYPE_CHECKING:
    import control
    from numpy.typing import ArrayLike

    from ..controllers.design import DesignModel
    from ..controllers.gains import GainSet
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from ..plant.sensor_model import SensorModel
    from ..simulation.excitation import Excitation
    from ..simulation.results import SimulationResult
    from ..simulation.scenarios import Scenario

__all__ = ["DEFAULT_PERIOD_S", "DEFAULT_SETTLE_PERIODS", "DEFAULT_PERIODS", "F_MAX_HZ",
           "design_signal", "BroadbandEstimate", "estimate_lines", "broadband",
           "broadband_scenario", "analyse_broadband", "broadband_record",
           "sine_stream_seconds", "periods_to_agree", "DEFAULT_PEAK", "broadband_comparison",
           "REPORT_PERIOD_S", "REPORT_FIT_RMS_DB", "REPORT_MAX_ORDER"]

DEFAULT_PERIOD_S = math.pi
"""Default period ``T`` [s]: fundamental ``2 rad/s`` (31416 samples at 10 kHz)."""
DEFAULT_SETTLE_PERIODS = 2
"""Default settling periods ``P_s`` [-]: 6.3 s, where the slowest closed-loop pole of the
pid loops (-0.94 rad/s) leaves exp(-5.9) = 3e-3 of the start-up transient."""
DEFAULT_PERIODS = 3
"""Default analysed periods ``P`` [-] (the run: 5 T = 15.7 s, under 1/10 of the default
16-point sine stream's 177 s)."""
F_MAX_HZ = 1000.0
"""Highest default line [Hz]: 0.2 x Nyquist, the sine stream's top."""
DEFAULT_PEAK = {"sha": 0.05, "ema": 5.0}
"""Default peak of a broadband injection [A], [V]: no limit acts with the stored pid gains
(the limited fraction is 0 up to 0.1 A and 10 V), and the typical sensor noise leaves
the estimate within 0.5 dB after 9 (SHA) and 1 (EMA) analysed periods."""
REPORT_PERIOD_S = 2 * math.pi
"""The frequency report's multisine period [s]: fundamental 1 rad/s, below the SHA loop's
gain crossover (1.86 rad/s), which the default period's 2 rad/s would leave to the fit's
extrapolation; the run is 5 periods, 31.4 s (1/5.6 of the default sine stream)."""
REPORT_FIT_RMS_DB = 0.01
"""The frequency report fits each loop with the smallest order whose fit error is at most
this RMS [dB] (at most :data:`REPORT_MAX_ORDER`)."""
REPORT_MAX_ORDER = 14
"""Highest order the frequency report's model-order search tries [-]."""


def design_signal(kind: str, sample_rate: float = 10_000.0, period_s: float = DEFAULT_PERIOD_S,
                  f_lo: float | None = None, f_hi: float = F_MAX_HZ,
                  per_decade: float = 30.0, order: int = 14, clock: int = 2) -> Excitation:
    """The default broadband signal of a kind (the design of ``hasctl sweep --signal``).

    Parameters
    ----------
    kind : {"multisine", "chirp", "prbs"}
        Signal kind.
    sample_rate : float
        Loop rate [Hz].
    period_s : float
        Period [s] (multisine, chirp; the PRBS's is ``(2^order - 1) clock / f_s``).
    f_lo : float, optional
        Lowest analysed frequency [Hz] (default the fundamental).
    f_hi : float
        Highest analysed frequency [Hz].
    per_decade : float
        Lines per decade (multisine, chirp) [-].
    order, clock : int
        PRBS register order and samples per bit (default 14 and 2: period 3.28 s,
        clock 5 kHz, lines to 1 kHz).

    Returns
    -------
    Excitation
    """
    from ..simulation import excitation as ex
    check_choice("signal", kind, ex.SIGNALS)
    if kind == "prbs":
        f_c = sample_rate / clock
        return ex.prbs(order, clock, f_lo, sample_rate,
                       min(f_hi, ex.PRBS_BAND_FRACTION * f_c))
    f_lo = sample_rate / round(period_s * sample_rate) if f_lo is None else f_lo
    make = ex.multisine if kind == "multisine" else ex.periodic_chirp
    return make(period_s, f_lo, f_hi, sample_rate, per_decade)


@dataclass
class BroadbandEstimate:
    """A broadband estimate at one break point (:func:`broadband`).

    Attributes
    ----------
    loop : str
        ``"sha"`` or ``"ema"``.
    amplitude : float
        Peak of the injection [A or V].
    strategy : str
        Strategy name.
    excitation : Excitation
        The signal.
    omega : ndarray
        Excited lines [rad/s].
    response : ndarray of complex
        ``L = sum Y_p / sum U_p`` at each line [-].
    h1 : ndarray of complex
        ``S_yu / S_uu`` [-].
    coherence : ndarray
        ``gamma^2`` of ``u`` and ``y`` over the analysed periods [-] (1 with a single
        period: undefined, reported as NaN).
    error_bound : ndarray
        Coherence-based relative random error ``epsilon`` (1 sigma) [-].
    input_amplitude : ndarray
        ``|U|`` per line, period-averaged [A or V].
    distortion : float or None
        Unexcited over excited input RMS (multisine; None otherwise) [-].
    limited_fraction : float
        Analysed samples with a limit or anti-windup hold active [-].
    settle_periods, periods : int
        ``P_s``, ``P`` [-].
    simulated_time_s : float
        Simulated seconds of the one run [s].
    noise : str
        ``"ideal"`` or a description of the sensor model.
    """

    loop: str
    amplitude: float
    strategy: str
    excitation: Any
    omega: np.ndarray
    response: np.ndarray
    h1: np.ndarray
    coherence: np.ndarray
    error_bound: np.ndarray
    input_amplitude: np.ndarray
    distortion: float | None
    limited_fraction: float
    settle_periods: int
    periods: int
    simulated_time_s: float
    noise: str = "ideal"
    extra: dict = field(default_factory=dict)

    def frd(self) -> control.FrequencyResponseData:
        """The estimate as a python-control ``FrequencyResponseData`` (rad/s)."""
        import control
        return control.frd(self.response, self.omega)


def estimate_lines(u: np.ndarray, y: np.ndarray, excitation: Excitation, periods: int
                   ) -> dict:
    """Per-line estimate, H1, coherence and error bound from whole periods (module
    docstring).

    Parameters
    ----------
    u, y : ndarray
        Records of ``periods * N`` samples: plant input at the break point and the loop's
        return ``y = -c`` [A or V].
    excitation : Excitation
        The signal (``N``, lines).
    periods : int
        Whole periods in the records [-].

    Returns
    -------
    dict
        ``response``, ``h1`` (complex), ``coherence``, ``error_bound``,
        ``input_amplitude``, ``distortion`` (None unless a multisine).
    """
    n = excitation.samples
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    if u.size != periods * n or y.size != periods * n:
        raise ParameterError(f"records of {u.size} and {y.size} samples; allowed "
                             f"{periods * n} ({periods} periods of {n})")
    k = np.asarray(excitation.lines)
    U = np.fft.rfft(u.reshape(periods, n), axis=1) * (2.0 / n)
    Y = np.fft.rfft(y.reshape(periods, n), axis=1) * (2.0 / n)
    Uk, Yk = U[:, k], Y[:, k]
    Um, Ym = Uk.mean(axis=0), Yk.mean(axis=0)
    suu = np.mean(np.abs(Uk) ** 2, axis=0)
    syy = np.mean(np.abs(Yk) ** 2, axis=0)
    syu = np.mean(Yk * np.conj(Uk), axis=0)
    if periods > 1:
        coh = np.clip(np.abs(syu) ** 2 / (suu * syy), 0.0, 1.0)
        eps = np.sqrt(1.0 - coh) / (np.sqrt(coh) * np.sqrt(2.0 * periods))
    else:
        coh = np.full(k.size, np.nan)
        eps = np.full(k.size, np.nan)
    dist = None
    if excitation.kind == "multisine":
        Ua = U.mean(axis=0)
        other = np.setdiff1d(np.arange(1, k[-1] + 1), k)
        dist = float(np.sqrt(np.sum(np.abs(Ua[other]) ** 2) / np.sum(np.abs(Um) ** 2)))
    return {"response": Ym / Um, "h1": syu / suu, "coherence": coh, "error_bound": eps,
            "input_amplitude": np.abs(Um), "distortion": dist}


def broadband_scenario(loop: str, amplitude: float, excitation: Excitation,
                       settle_periods: int, periods: int, sensors: SensorModel | None = None
                       ) -> Scenario:
    """The one run of a broadband estimate (module docstring).

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point.
    amplitude : float
        Peak of the injection [A] or [V].
    excitation : Excitation
        The signal.
    settle_periods, periods : int
        ``P_s``, ``P`` [-].
    sensors : SensorModel, optional
        Sensor model (default ideal).

    Returns
    -------
    Scenario
    """
    from ..simulation.injection import Injection
    from ..simulation.scenarios import Command, JerkLoad, Scenario
    from .sweep import LOOPS
    if loop not in ("sha", "ema"):
        raise ParameterError(f"loop = {loop!r} is not allowed for a broadband estimate; "
                             "allowed: 'sha', 'ema' (the command response takes the sine "
                             "stream)")
    for name, v, low in (("settle periods", settle_periods, 0), ("periods", periods, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ParameterError(f"{name} = {v!r} is not allowed; allowed an integer >= {low}")
    from ..plant.sensor_model import SensorModel
    dur = (settle_periods + periods) * excitation.samples / excitation.sample_rate
    return Scenario("broadband", Command("step", amplitude=0.0), JerkLoad(enabled=False),
                    duration=dur, sample_rate=excitation.sample_rate,
                    injection=Injection.broadband(str(LOOPS[loop][0]), amplitude, excitation),
                    sensors=SensorModel() if sensors is None else sensors)


def analyse_broadband(loop: str, r: SimulationResult, settle_periods: int, periods: int,
                      first_period: int | None = None) -> dict:
    """Estimate of one broadband run (:func:`estimate_lines` on its analysed periods).

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point.
    r : SimulationResult
        The run of :func:`broadband_scenario` (every sample logged).
    settle_periods, periods : int
        ``P_s`` and how many periods to analyse [-].
    first_period : int, optional
        Index of the first analysed period (default ``P_s``).

    Returns
    -------
    dict
        :func:`estimate_lines` plus ``limited_fraction``.
    """
    from .sweep import _LIMITS, LOOPS
    exc = _run_signal(r)
    if r.log_every != 1:
        raise ParameterError(f"broadband run logged every {r.log_every} samples; allowed 1 "
                             "(every line up to the Nyquist frequency)")
    n = exc.samples
    p0 = settle_periods if first_period is None else first_period
    sl = slice(p0 * n, (p0 + periods) * n)
    c = r.raw(str(LOOPS[loop][0]))
    d = r.job.injection
    if c.size < sl.stop:
        raise ParameterError(f"the run holds {c.size // n} periods; allowed analysed periods "
                             f"up to that ({p0} + {periods} asked)")
    out = estimate_lines((c + d[:c.size])[sl], -c[sl], exc, periods)
    flags = np.zeros(sl.stop - sl.start, dtype=bool)
    for col in _LIMITS:
        flags |= r.raw(col)[sl] != 0.0
    out["limited_fraction"] = float(np.mean(flags))
    return out


def _run_signal(r: SimulationResult) -> Excitation:
    """The broadband signal of a run (refused when it has none)."""
    inj = r.scenario.injection
    if inj is None or inj.signal is None:
        raise ParameterError("this run has no broadband injection; allowed a run of "
                             "broadband_scenario")
    return inj.signal


def broadband(loop: str, amplitude: float, signal: Excitation | str = "multisine",
              strategy: Strategy | None = None, params: HASParameters = TABLE5,
              options: PlantOptions | None = None, sensors: SensorModel | None = None,
              settle_periods: int = DEFAULT_SETTLE_PERIODS, periods: int = DEFAULT_PERIODS,
              design: DesignModel | None = None) -> BroadbandEstimate:
    """Broadband estimate of the loop broken at one plant input, in one run.

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point: SHA valve current [A] or EMA motor voltage [V].
    amplitude : float
        Peak of the injected signal [A] or [V].
    signal : Excitation or {"multisine", "chirp", "prbs"}
        The signal, or a kind for :func:`design_signal`'s default.
    strategy : Strategy, optional
        Default ``pid`` (the stored tuned gains).
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options (default: linear valve law, limits on).
    sensors : SensorModel, optional
        Sensor noise and quantisation (default ideal; ``SensorModel.typical()``).
    settle_periods, periods : int
        Settling and analysed periods [-].
    design : DesignModel, optional
        The controller's design model.

    Returns
    -------
    BroadbandEstimate
    """
    from ..controllers.strategies import get_strategy
    from ..plant.options import PlantOptions
    from ..simulation import simulate
    from .sweep import LOOPS
    if loop not in ("sha", "ema"):
        raise ParameterError(f"loop = {loop!r} is not allowed for a broadband estimate; "
                             "allowed: 'sha', 'ema'")
    check_real("amplitude", amplitude, LOOPS[loop][1], low=0.0)
    exc = design_signal(signal) if isinstance(signal, str) else signal
    strategy = get_strategy("pid") if strategy is None else strategy
    if design is not None:
        strategy = strategy.replace(design=design)
    options = PlantOptions() if options is None else options
    sc = broadband_scenario(loop, amplitude, exc, settle_periods, periods, sensors)
    r = simulate(sc, strategy, params, options, log_every=1)
    est = analyse_broadband(loop, r, settle_periods, periods)
    noise = "ideal" if sensors is None else _describe_sensors(sensors)
    return BroadbandEstimate(
        loop=loop, amplitude=float(amplitude), strategy=strategy.name, excitation=exc,
        omega=exc.omega, response=est["response"], h1=est["h1"],
        coherence=est["coherence"], error_bound=est["error_bound"],
        input_amplitude=est["input_amplitude"], distortion=est["distortion"],
        limited_fraction=est["limited_fraction"], settle_periods=settle_periods,
        periods=periods, simulated_time_s=float(sc.duration), noise=noise,
        extra={"result": r})


def _describe_sensors(s) -> str:
    return (f"position noise {s.position_noise_rms:.3g} m RMS, force noise "
            f"{s.force_noise_rms:.3g} N RMS, seed {s.seed}")


def sine_stream_seconds(frequencies_hz: ArrayLike, sample_rate: float = 10_000.0) -> float:
    """Simulated seconds of a sine stream on ``frequencies_hz`` (its runs' durations) [s].

    Parameters
    ----------
    frequencies_hz : array_like
        Frequencies [Hz] (snapped as the sine stream snaps them).
    sample_rate : float
        Loop rate [Hz].

    Returns
    -------
    float
    """
    from .sweep import point_scenario
    fs = np.asarray(frequencies_hz, dtype=float).ravel()
    return float(sum(point_scenario("sha", 1.0, float(f), sample_rate)[0].duration
                     for f in fs))


def _bode(L) -> dict:
    L = np.asarray(L, dtype=complex)
    return {"magnitude_db": (20 * np.log10(np.abs(L))).tolist(),
            "phase_deg": np.degrees(np.unwrap(np.angle(L))).tolist()}


def _nan_none(x) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.asarray(x, dtype=float)]


def broadband_record(est: BroadbandEstimate, linear: ArrayLike | None = None) -> dict:
    """``results.json`` record of a broadband estimate (the sine stream's keys, plus the
    signal, coherence and simulated time).

    Parameters
    ----------
    est : BroadbandEstimate
        The estimate.
    linear : array_like of complex, optional
        The discrete-time prediction at ``est.omega``.

    Returns
    -------
    dict
        ``loop``, ``amplitude`` [A or V, peak], ``strategy``, ``signal`` (design,
        ``crest_factor``, ``sweep_rate_decade_s``, ``description``),
        ``frequency_rad_s``, ``estimate`` and ``h1`` (``magnitude_db``, ``phase_deg``),
        ``coherence`` [-], ``error_bound`` (relative [-], and as ``db``, ``deg``),
        ``input_amplitude``, ``distortion``, ``limited_fraction``, ``settle_periods``,
        ``averaged_periods``, ``simulated_time_s`` [s], ``noise``, ``linear``,
        ``difference`` (dB, deg), ``margins`` (``estimate``, ``linear``, read off the
        lines).
    """
    from .sweep import sampled_margins
    exc = est.excitation
    eps = np.asarray(est.error_bound, dtype=float)
    rec: dict[str, Any] = {
        "loop": est.loop, "amplitude": est.amplitude, "strategy": est.strategy,
        "signal": {**exc.to_dict(), "lines": len(exc.lines),
                   "crest_factor": exc.crest_factor,
                   "sweep_rate_decade_s": exc.sweep_rate_decade_s,
                   "period_s": exc.period_s, "description": exc.describe()},
        "frequency_rad_s": est.omega.tolist(), "estimate": _bode(est.response),
        "h1": _bode(est.h1), "coherence": _nan_none(est.coherence),
        "error_bound": {"relative": _nan_none(eps),
                        "db": _nan_none(20 * np.log10(1.0 + eps)),
                        "deg": _nan_none(np.degrees(eps))},
        "input_amplitude": np.asarray(est.input_amplitude).tolist(),
        "distortion": est.distortion, "limited_fraction": est.limited_fraction,
        "settle_periods": est.settle_periods, "averaged_periods": est.periods,
        "simulated_time_s": est.simulated_time_s, "noise": est.noise,
        "linear": None, "difference": None}
    if linear is not None:
        lin = np.asarray(linear, dtype=complex)
        rec["linear"] = _bode(lin)
        rec["difference"] = {"db": (20 * np.log10(np.abs(est.response / lin))).tolist(),
                             "deg": np.degrees(np.angle(est.response / lin)).tolist()}
    rec["margins"] = {"estimate": sampled_margins(est.omega, est.response),
                      "linear": None if linear is None
                      else sampled_margins(est.omega, linear)}
    return rec


def periods_to_agree(noisy_run: SimulationResult, loop: str, settle_periods: int,
                     reference: np.ndarray, omega: np.ndarray, tol_db: float = 0.5,
                     band: tuple[float, float] = (1.0, 300.0),
                     max_periods: int | None = None) -> dict:
    """How many analysed periods of a noisy run bring its estimate within ``tol_db`` of a
    reference (the noiseless estimate) on every line in ``band``.

    Parameters
    ----------
    noisy_run : SimulationResult
        A broadband run with noise, ``P_s + P_max`` periods long.
    loop : {"sha", "ema"}
        Break point.
    settle_periods : int
        ``P_s`` [-].
    reference : ndarray of complex
        The noiseless estimate at ``omega`` [-].
    omega : ndarray
        Lines [rad/s].
    tol_db : float
        Agreement [dB] (magnitude).
    band : (float, float)
        Lines compared [rad/s].
    max_periods : int, optional
        Longest prefix tried (default all the run holds).

    Returns
    -------
    dict
        ``periods`` (the smallest P from which every longer prefix tried agrees, None if
        the longest does not), and per P tried:
        ``max_error_db``, ``max_error_deg``, ``min_coherence``, ``max_error_bound_db``.
    """
    n = _run_signal(noisy_run).samples
    total = noisy_run.raw("u_m").size // n - settle_periods
    top = total if max_periods is None else min(total, max_periods)
    sel = (omega >= band[0]) & (omega <= band[1])
    rows: list[dict[str, Any]] = []
    errors: list[float] = []
    found = None
    for p in range(1, top + 1):
        e = analyse_broadband(loop, noisy_run, settle_periods, p)
        ratio = e["response"][sel] / reference[sel]
        edb = float(np.max(np.abs(20 * np.log10(np.abs(ratio)))))
        row = {"periods": p, "max_error_db": edb,
               "max_error_deg": float(np.max(np.abs(np.degrees(np.angle(ratio))))),
               "min_coherence": None if p == 1 else float(np.min(e["coherence"][sel])),
               "max_error_bound_db": None if p == 1 else float(
                   np.max(20 * np.log10(1 + e["error_bound"][sel])))}
        rows.append(row)
        errors.append(edb)
    for p in range(len(errors), 0, -1):
        if errors[p - 1] > tol_db:
            break
        found = p
    return {"periods": found, "tolerance_db": tol_db, "band_rad_s": list(band), "rows": rows}


def broadband_comparison(gains: GainSet, params: HASParameters = TABLE5, dt: float = 1e-4,
                         noise_periods: int = 20, quick: bool = False) -> dict:
    """The frequency report's broadband section: each pid loop estimated by one multisine
    run, fitted, and the fitted loop's margins against the discrete-time analysis.

    Parameters
    ----------
    gains : GainSet
        PID gains [A/m, V/m, ...] (a fixed-gain ``pid`` strategy with them is simulated).
    params : HASParameters
        Plant (SI).
    dt : float
        Loop sample period [s] (the fit is discrete-time with it).
    noise_periods : int
        Analysed periods of the run with the typical sensor noise (0: none) [-].
    quick : bool
        The order search stops at the first order that meets the target.

    Returns
    -------
    dict
        Per loop (``sha``, ``ema``), from a multisine of period :data:`REPORT_PERIOD_S`:
        the :func:`broadband_record` (against the
        discrete-time loop) with ``fit`` (:func:`hasctl.analysis.fit.loop_fit_record` at
        the smallest order in 1..:data:`REPORT_MAX_ORDER` whose RMS fit error is at most
        :data:`REPORT_FIT_RMS_DB`, else the best one) and ``order_report``,
        ``noise_study`` (:func:`periods_to_agree` of a run with
        ``SensorModel.typical()`` against the noiseless estimate, 0.5 dB on 1-300 rad/s);
        plus
        ``sine_stream_simulated_time_s`` (the default 16-point sine stream) [s].
    """
    from ..controllers.strategies import get_strategy
    from .fit import loop_fit_record, order_report
    from .sweep import frequency_grid, loop_response
    st = get_strategy("pid").replace(gains=gains, name="pid")
    out: dict[str, Any] = {"sine_stream_simulated_time_s": sine_stream_seconds(
        frequency_grid(1.0 / dt, 16), 1.0 / dt)}
    exc = design_signal("multisine", 1.0 / dt, REPORT_PERIOD_S)
    for loop in ("sha", "ema"):
        est = broadband(loop, DEFAULT_PEAK[loop], exc, st, params)
        rec = broadband_record(est, loop_response(loop, est.omega, gains, params, dt=dt))
        rep = []
        for n in range(1, REPORT_MAX_ORDER + 1):
            rep += order_report(est.frd(), (n,), dt, weight="loop")
            if quick and rep[-1]["rms_error_db"] <= REPORT_FIT_RMS_DB:
                break
        good = [r for r in rep if r["rms_error_db"] <= REPORT_FIT_RMS_DB]
        order = good[0]["order"] if good else min(rep, key=lambda r: r["rms_error_db"])["order"]
        rec["fit"] = loop_fit_record(loop, est.omega, est.response, order, st, params, dt,
                                     orders=())
        rec["fit"]["order_report"] = rep
        if noise_periods:
            from ..plant.sensor_model import SensorModel
            noisy = broadband(loop, DEFAULT_PEAK[loop], exc, st, params,
                              sensors=SensorModel.typical(), periods=noise_periods)
            agree = periods_to_agree(noisy.extra["result"], loop, DEFAULT_SETTLE_PERIODS,
                                     est.response, est.omega)
            agree["noise"] = noisy.noise
            rec["noise_study"] = agree
        out[loop] = rec
    return out
