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

The linear prediction is the loop as implemented: the plant discretised with a zero-order
hold at the loop rate (``control.c2d``, method ``"zoh"``) and each PID as the kernel
computes it, ``C(z) = k_p + k_i T/(z - 1) + k_d b (z - 1)/(z - a)`` (forward-Euler
integral updated after the output, Tustin derivative filter ``(a, b)``,
:func:`hasctl.controllers.kernels.pid.tustin_coefficients`), no extra computation delay
(the command of sample k is computed from the measurement of sample k). The continuous
prediction uses ``C(s)`` and ``P(s)``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, check_real
from ..parameters import TABLE5

if TYPE_CHECKING:
    from collections.abc import Callable

    import control
    from numpy.typing import ArrayLike

    from ..controllers.design import DesignModel
    from ..controllers.gains import GainSet, PIDGains
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from .margins import LoopMargins

__all__ = ["F_MIN_HZ", "NYQUIST_FRACTION", "SETTLE_TIME_S", "AVERAGE_PERIODS",
           "MIN_LOG_PER_PERIOD", "LOOPS", "snap_frequency", "frequency_grid", "harmonics",
           "discrete_pid_response", "loop_response", "strategy_loop_response",
           "first_harmonic_ratio",
           "command_response_linear", "SweepPoint", "Sweep", "sine_stream", "TOL_DB",
           "TOL_DEG", "VALIDATION_AMPLITUDE", "nyquist_grid", "discrete_margins",
           "sampled_margins", "sweep_record", "validation_study",
           "discrete_closed_loop_poles", "closed_loop_figures"]

F_MIN_HZ = 0.1
"""Lowest default frequency [Hz]."""
NYQUIST_FRACTION = 0.2
"""Highest default frequency as a fraction of the Nyquist frequency [-] (1 kHz at 10 kHz):
above it the discrete and continuous loops part by more than the phase of half a sample."""
SETTLE_TIME_S = 6.0
"""Settling before the analysed periods [s], and never less than three periods: the
slowest closed-loop pole of the pid loops (-0.94 rad/s) leaves exp(-5.6) = 4e-3 of the
start-up transient at the first analysed period, and less at the faster frequencies'
later ones; what is left is reported per point as the settling residue (measured
<= 7e-5 with the stored gains)."""
AVERAGE_PERIODS = 2
"""Periods analysed per frequency [-]."""
MIN_LOG_PER_PERIOD = 128
"""Logged samples per period at least [-] (the log decimation is chosen for it)."""
LOOPS = {"sha": ("u_sv", "A"), "ema": ("u_m", "V"), "command": (None, "rad")}
"""Break point -> (injected channel, unit of the amplitude)."""


def snap_frequency(f_hz: float, sample_rate: float) -> tuple[float, int, int]:
    """The nearest frequency with a whole number of samples per period.

    Parameters
    ----------
    f_hz : float
        Wanted frequency [Hz] (below the Nyquist frequency).
    sample_rate : float
        Loop rate [Hz].

    Returns
    -------
    (float, int, int)
        ``f = f_s / N_p`` [Hz], ``N_p`` [samples per period], the log decimation ``d``
        [-] (``N_p = d m``; ``m >= MIN_LOG_PER_PERIOD`` logged samples per period when
        ``N_p`` allows, every sample logged (``d = 1``) above ``f_s / 128``).
    """
    n = sample_rate / f_hz
    d = max(1, int(n // MIN_LOG_PER_PERIOD))
    m = max(2, int(round(n / d)))           # d = 1 above f_s / 128: every sample logged
    n_p = d * m
    return sample_rate / n_p, n_p, d


def frequency_grid(sample_rate: float, n: int = 24, f_min: float = F_MIN_HZ,
                   fraction: float = NYQUIST_FRACTION) -> np.ndarray:
    """The default log grid, snapped (:func:`snap_frequency`) [Hz].

    Parameters
    ----------
    sample_rate : float
        Loop rate [Hz].
    n : int
        Points before snapping.
    f_min : float
        Lowest frequency [Hz].
    fraction : float
        Highest frequency as a fraction of the Nyquist frequency [-].

    Returns
    -------
    ndarray
        Distinct snapped frequencies [Hz], ascending.
    """
    f = np.geomspace(f_min, fraction * 0.5 * sample_rate, n)
    return np.unique([snap_frequency(x, sample_rate)[0] for x in f])


def harmonics(x: ArrayLike, samples_per_period: int, periods: int, n_harm: int = 10) -> np.ndarray:
    """Fourier coefficients of the harmonics 1..n_harm over whole periods.

    Parameters
    ----------
    x : array_like
        Record of ``samples_per_period * periods`` samples (any unit).
    samples_per_period : int
        Samples per period of the fundamental [-].
    periods : int
        Whole periods in the record [-].
    n_harm : int
        Harmonics to return [-].

    Returns
    -------
    ndarray of complex, shape (n_harm,)
        ``X_h`` such that ``x_k = sum_h Re(X_h exp(j 2 pi h k / N_p))`` for a record made
        of those harmonics (``X_1`` is the amplitude and phase of the fundamental; a sine
        ``A sin(theta)`` has ``X_1 = -j A``).
    """
    x = np.asarray(x, dtype=float)
    n = samples_per_period * periods
    if x.size != n:
        raise ParameterError(f"record has {x.size} samples; allowed {n} "
                             f"({periods} periods of {samples_per_period})")
    spec = np.fft.rfft(x) * (2.0 / n)
    idx = periods * np.arange(1, n_harm + 1)
    idx = idx[idx < spec.size]
    return spec[idx]


def discrete_pid_response(g: PIDGains, w: ArrayLike, dt: float) -> np.ndarray:
    """``C(e^{j w T})`` of the PID as the kernel implements it [A/m or V/m].

    Parameters
    ----------
    g : PIDGains
        Gains (kp, ki, kd, omega_d [rad/s]).
    w : array_like
        Frequencies [rad/s].
    dt : float
        Sample period [s].

    Returns
    -------
    ndarray of complex
    """
    from ..controllers.gains import discrete_pid_response as response
    return response(g.kp, g.ki, g.kd, g.omega_d, dt, w)


def _plant_responses(w, params, options, dt, outputs=("x_s", "x_m", "x_c")):
    """``P(jw)`` or ``P_d(e^{jwT})`` from (u_sv, u_m) to ``outputs``: shape (len(w), n_o, 2)."""
    import control

    from ..plant import Plant
    P = Plant(params, options).linear()
    ins = [list(P.input_labels).index(u) for u in ("u_sv", "u_m")]
    outs = [list(P.output_labels).index(o) for o in outputs]
    A = np.asarray(P.A, dtype=float)
    B = np.asarray(P.B, dtype=float)[:, ins]
    C = np.asarray(P.C, dtype=float)[outs]
    D = np.asarray(P.D, dtype=float)[np.ix_(outs, ins)]
    if dt is not None:
        Pd = control.c2d(control.ss(A, B, C, D), dt, method="zoh")
        A, B, C, D = (np.asarray(m, dtype=float) for m in (Pd.A, Pd.B, Pd.C, Pd.D))
        zs = np.exp(1j * np.asarray(w, dtype=float) * dt)
    else:
        zs = 1j * np.asarray(w, dtype=float)
    eye = np.eye(A.shape[0])
    return np.array([C @ np.linalg.solve(z * eye - A, B) + D for z in zs])


def _controllers(gains, w, dt):
    if dt is None:
        return gains.sha.freqresp(w), gains.ema.freqresp(w)
    return discrete_pid_response(gains.sha, w, dt), discrete_pid_response(gains.ema, w, dt)


def loop_response(loop: str, w: ArrayLike, gains: GainSet, params: HASParameters = TABLE5,
                  options: PlantOptions | None = None, dt: float | None = None) -> np.ndarray:
    """The loop broken at one plant input with the other loop closed, ``L = C P_eff``.

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point (``u_sv`` [A] or ``u_m`` [V]).
    w : array_like
        Frequencies [rad/s].
    gains : GainSet
        PID gains.
    params : HASParameters
        Plant parameters (SI).
    options : PlantOptions, optional
        Plant options (default ``PlantOptions()``).
    dt : float, optional
        Sample period [s]: the discrete-time loop as implemented; None: continuous.

    Returns
    -------
    ndarray of complex
        ``L`` [-] (negative-feedback convention, ``S = 1/(1 + L)``).
    """
    from ..plant.options import PlantOptions
    options = PlantOptions() if options is None else options
    if loop not in ("sha", "ema"):
        raise ParameterError(f"loop = {loop!r} is not allowed; allowed: 'sha', 'ema'")
    P = _plant_responses(w, params, options, dt, ("x_s", "x_m"))
    cs, cm = _controllers(gains, w, dt)
    i, o = (0, 1) if loop == "sha" else (1, 0)
    c_own, c_other = (cs, cm) if loop == "sha" else (cm, cs)
    p_ii, p_io, p_oi, p_oo = P[:, i, i], P[:, i, o], P[:, o, i], P[:, o, o]
    # the other loop closed with zero reference: u_o = -C_o x_o
    eff = p_ii - p_io * c_other * p_oi / (1.0 + p_oo * c_other)
    return c_own * eff


def strategy_loop_response(loop: str, w: ArrayLike, strategy: Strategy,
                           params: HASParameters = TABLE5, options: PlantOptions | None = None,
                           dt: float | None = None) -> np.ndarray:
    """The loop of a fixed-gain strategy broken at one plant input, force loops included.

    The frozen loop of :func:`hasctl.analysis.frozen.frozen_loop` (the other position
    loop and, when on, both force loops closed); for a ``pid`` strategy the same response
    as :func:`loop_response`, which assembles it independently from transfer functions.

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point.
    w : array_like
        Frequencies [rad/s].
    strategy : Strategy
        A strategy that does not schedule (``strategy.fuzzy`` False).
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options.
    dt : float, optional
        Sample period [s] (the discrete-time loop as implemented); None: continuous.

    Returns
    -------
    ndarray of complex
        ``L`` [-] (negative-feedback convention).
    """
    from ..plant import Plant
    from ..plant.options import PlantOptions
    from .frozen import frozen_gains, frozen_loop, loop_frequency_function
    if strategy.fuzzy:
        raise ParameterError(f"strategy {strategy.name!r} schedules its gains: it has no "
                             "single loop; allowed a fixed-gain strategy")
    lin = Plant(params, PlantOptions() if options is None else options).linear()
    A, b, c, d, _ = frozen_loop(lin, params, frozen_gains(strategy), loop, dt)
    return loop_frequency_function(A, b, c, d, dt)(np.asarray(w, dtype=float))


def command_response_linear(w: ArrayLike, gains: GainSet, params: HASParameters = TABLE5,
                            options: PlantOptions | None = None, dt: float | None = None
                           ) -> np.ndarray:
    """``theta_c / theta_ref`` of the pid loops (both fed the same reference) [-].

    Parameters
    ----------
    w : array_like
        Frequencies [rad/s].
    gains : GainSet
        PID gains.
    params : HASParameters
        Plant parameters (SI).
    options : PlantOptions, optional
        Plant options.
    dt : float, optional
        Sample period [s] (discrete loop as implemented); None: continuous.

    Returns
    -------
    ndarray of complex
    """
    from ..plant.options import PlantOptions
    options = PlantOptions() if options is None else options
    P = _plant_responses(w, params, options, dt)
    cs, cm = _controllers(gains, w, dt)
    out = np.empty(len(cs), dtype=complex)
    for k in range(len(cs)):
        Cd = np.diag([cs[k], cm[k]])
        Pa = P[k, :2, :]
        # x_a = Pa C (r 1 - x_a) -> x_a = (I + Pa C)^-1 Pa C 1 r; x_c = Pc C (r 1 - x_a)
        xa = np.linalg.solve(np.eye(2) + Pa @ Cd, Pa @ Cd @ np.ones(2))
        out[k] = P[k, 2, :] @ Cd @ (np.ones(2) - xa)
    return out


def first_harmonic_ratio(num: ArrayLike, den: ArrayLike, samples_per_period: int, periods: int
                        ) -> tuple[complex, complex]:
    """``N_1 / D_1`` of two records over whole periods, and ``D_1``.

    The two-signal estimate: with ``num = -c`` and ``den = c + d`` (controller output
    ``c``, injection ``d``) it is ``L = -C_1 / U_1``; with ``num = x_c``, ``den = x_r`` the
    command response.

    Parameters
    ----------
    num, den : array_like
        Records of ``samples_per_period * periods`` samples [any units].
    samples_per_period : int
        Samples per period [-].
    periods : int
        Whole periods [-].

    Returns
    -------
    (complex, complex)
        The ratio [num unit / den unit] and ``D_1`` [den unit].
    """
    hn = harmonics(num, samples_per_period, periods, 1)[0]
    hd = harmonics(den, samples_per_period, periods, 1)[0]
    return hn / hd, hd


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


def nyquist_grid(dt: float, n: int) -> np.ndarray:
    """Log grid from 0.01 rad/s to just below the Nyquist frequency ``pi/dt`` [rad/s].

    Parameters
    ----------
    dt : float
        Sample period [s].
    n : int
        Points [-].

    Returns
    -------
    ndarray
    """
    from .frozen import MARGIN_GRID_NYQUIST_FRACTION
    return np.geomspace(1e-2, MARGIN_GRID_NYQUIST_FRACTION * np.pi / dt, n)


def discrete_margins(loop: str, gains: GainSet, params: HASParameters = TABLE5,
                     options: PlantOptions | None = None, dt: float = 1e-4, quick: bool = False
                    ) -> LoopMargins:
    """Margins of the discrete-time loop as implemented (module docstring).

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point.
    gains : GainSet
        PID gains.
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options.
    dt : float
        Sample period [s]; the search grid stops below the Nyquist frequency ``pi/dt``
        (the discrete response repeats beyond it).
    quick : bool
        Coarser grid.

    Returns
    -------
    LoopMargins
        GM [dB], PM [deg], crossovers [rad/s], delay margin [s], Ms [-].
    """
    from .margins import N_FULL, N_QUICK, margins_from_response
    w = nyquist_grid(dt, N_QUICK if quick else N_FULL)
    z = discrete_closed_loop_poles(gains, params, options, dt)
    return margins_from_response(
        lambda x: loop_response(loop, x, gains, params, options, dt=dt), w,
        name=f"{loop} (discrete, dt = {dt:g} s)", poles=np.log(z.astype(complex)) / dt,
        gains=getattr(gains, loop).to_dict())


def discrete_closed_loop_poles(gains: GainSet, params: HASParameters = TABLE5,
                               options: PlantOptions | None = None, dt: float = 1e-4) -> np.ndarray:
    """Poles ``z`` of the discrete-time loop as implemented, both PIDs closed.

    Parameters
    ----------
    gains : GainSet
        PID gains.
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options.
    dt : float
        Sample period [s].

    Returns
    -------
    ndarray of complex
        Eigenvalues of the closed loop's transition matrix [-] (stable: ``|z| < 1``;
        ``log(z)/dt`` is the equivalent continuous pole [rad/s]).

    Notes
    -----
    Plant ``x' = A_d x + B_d u`` (zero-order hold), ``y = (x_s, x_m)``; each PID with
    states ``(I, d_{k-1}, e_{k-1})``: ``u = k_p e + I + k_d (a d_{k-1} + b (e - e_{k-1}))``,
    ``I' = I + k_i T e``, ``e = -y`` (zero reference)
    (:func:`~hasctl.controllers.gains.discrete_pid_matrices`, ``gained_integral=True``).
    """
    import control

    from ..controllers.gains import discrete_pid_matrices
    from ..plant import Plant
    from ..plant.options import PlantOptions
    options = PlantOptions() if options is None else options
    P = Plant(params, options).linear()
    ins = [list(P.input_labels).index(u) for u in ("u_sv", "u_m")]
    outs = [list(P.output_labels).index(o) for o in ("x_s", "x_m")]
    Pd = control.c2d(control.ss(np.asarray(P.A), np.asarray(P.B)[:, ins],
                                np.asarray(P.C)[outs], np.zeros((2, 2))), dt, method="zoh")
    Ad, Bd, Cy = (np.asarray(m, dtype=float) for m in (Pd.A, Pd.B, Pd.C))
    n = Ad.shape[0]
    Ac, Bc, Cc, Dc = np.zeros((6, 6)), np.zeros((6, 2)), np.zeros((2, 6)), np.zeros((2, 2))
    for j, g in enumerate((gains.sha, gains.ema)):
        a, b, c, d = discrete_pid_matrices(g.kp, g.ki, g.kd, g.omega_d, dt,
                                           gained_integral=True)
        i = 3 * j
        Ac[i:i + 3, i:i + 3] = a
        Bc[i:i + 3, j] = b[:, 0]
        Cc[j, i:i + 3] = c[0]
        Dc[j, j] = d[0, 0]
    A = np.zeros((n + 6, n + 6))
    A[:n, :n] = Ad - Bd @ Dc @ Cy
    A[:n, n:] = Bd @ Cc
    A[n:, :n] = -Bc @ Cy
    A[n:, n:] = Ac
    return np.linalg.eigvals(A)


def sampled_margins(w: ArrayLike, L: ArrayLike) -> dict:
    """Gain and phase margins read off a sampled response (the estimate's grid) by
    interpolation between grid points.

    Parameters
    ----------
    w : array_like
        Frequencies [rad/s], ascending.
    L : array_like of complex
        Loop response [-].

    Returns
    -------
    dict
        ``gain_margin_db`` (at the first -180 deg crossing; None without one),
        ``phase_margin_deg`` (at the first |L| = 1 crossing; None without one),
        ``gain_crossover_rad_s``, ``phase_crossover_rad_s``.
    """
    w = np.asarray(w, dtype=float)
    L = np.asarray(L, dtype=complex)
    lw = np.log(w)
    mag = np.log(np.abs(L))
    ph = np.unwrap(np.angle(L))
    out: dict[str, float | None] = {"gain_margin_db": None, "phase_margin_deg": None,
                                    "gain_crossover_rad_s": None,
           "phase_crossover_rad_s": None}
    for i in range(len(w) - 1):
        if out["phase_margin_deg"] is None and mag[i] >= 0.0 > mag[i + 1]:
            s = mag[i] / (mag[i] - mag[i + 1])
            out["gain_crossover_rad_s"] = float(np.exp(lw[i] + s * (lw[i + 1] - lw[i])))
            out["phase_margin_deg"] = float(180.0 + np.degrees(ph[i] + s * (ph[i + 1] - ph[i])))
        a, b = ph[i] + np.pi, ph[i + 1] + np.pi
        if out["gain_margin_db"] is None and a >= 0.0 > b:
            s = a / (a - b)
            out["phase_crossover_rad_s"] = float(np.exp(lw[i] + s * (lw[i + 1] - lw[i])))
            out["gain_margin_db"] = float(-20.0 / np.log(10.0)
                                          * (mag[i] + s * (mag[i + 1] - mag[i])))
    return out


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
