"""One-run broadband estimate of the closed-loop command response ``theta_c / theta_ref``:
the periodic signal of :mod:`hasctl.simulation.excitation` as the pilot command, the
injection point of the sine stream's closed mode (:func:`hasctl.analysis.sweep.sine_stream`
with ``loop = "command"``).

Method (docs/frequency_response.md, 'Broadband estimation', 'The command response'):

- **Run**: the whole strategy in the loop of the sine stream (every limit on, no load;
  ideal sensors unless ``sensors`` is given), the command ``theta_ref = A s(t)`` with
  ``s`` one period of a multisine, chirp or PRBS (peak 1, repeated; :class:`SignalCommand`)
  and ``A`` its peak [rad]: ``P_s`` settling periods, then ``P`` analysed periods, in one
  simulation, every sample logged.
- **Estimate**: per period ``p`` the DFT bins of the excited lines of the command at the
  attachment ``x_r = r_c theta_ref`` and of the surface ``x_c = r_c theta_c`` (the sine
  stream's records; ``r_c`` cancels): ``T = sum_p X_c,p / sum_p X_r,p``
  (:func:`hasctl.analysis.broadband.estimate_lines` with ``u = x_r``, ``y = x_c``). The
  command is noise-free and the same every period, so this is also ``H1`` and unbiased
  with sensor noise; the coherence of ``x_r`` and ``x_c`` over the periods and the
  coherence-based error bound as at the loop breaks.
- **Distortion** of the output (:func:`output_distortion`, multisine only: a chirp puts
  power between its analysed lines, a PRBS excites every harmonic): the input is the
  command, exact by construction, so the nonlinearity shows on the unexcited harmonics
  of ``x_c``; ``limited_fraction`` as the sine stream's.
- **Prediction**: the discrete-time closed loop as implemented
  (:func:`hasctl.analysis.sweep.command_response_linear`, the sine stream's), for a
  plain ``pid`` strategy (no force loop, trajectory generator, feed-forward or schedule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, check_real
from ..parameters import TABLE5
from ..simulation.scenarios import Command

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..controllers.design import DesignModel
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from ..plant.sensor_model import SensorModel
    from ..simulation.excitation import Excitation
    from ..simulation.results import SimulationResult
    from ..simulation.scenarios import Scenario
    from .broadband import BroadbandEstimate

__all__ = ["DEFAULT_COMMAND_PEAK", "SignalCommand", "command_scenario",
           "analyse_command", "broadband_command", "command_record", "has_prediction",
           "output_distortion", "command_fit_record"]

DEFAULT_COMMAND_PEAK = 1e-3
"""Default peak of a broadband command [rad] (1 mrad, the sine stream's default command
amplitude): no limit acts with the stored pid gains (checked per run as
``limited_fraction``)."""


@dataclass(frozen=True)
class SignalCommand(Command):
    """A pilot command ``theta_ref(t_k) = amplitude * s_{k mod N}``: one period of a
    broadband signal, repeated from ``t = 0`` (module docstring).

    Attributes
    ----------
    signal : Excitation
        One period of the signal (peak 1, at the loop rate).
    amplitude : float
        Peak [rad] (inherited).
    """

    signal: Any = None

    def __post_init__(self):
        from ..simulation.excitation import Excitation
        super().__post_init__()
        if not isinstance(self.signal, Excitation):
            raise ParameterError(f"command.signal = {type(self.signal).__name__} is not "
                                 "allowed; allowed an Excitation "
                                 "(hasctl.simulation.excitation)")
        if self.start_time != 0.0:
            raise ParameterError(f"command.start_time = {self.start_time:g} s is not allowed "
                                 "for a periodic command; allowed 0")

    def evaluate(self, t: ArrayLike, duration: float = 5.0) -> np.ndarray:
        """theta_ref [rad] at the sample times ``t = k / f_s`` [s] (``duration`` unused)."""
        sig = self.signal
        k = np.rint(np.asarray(t, dtype=float) * sig.sample_rate).astype(np.int64)
        return self.amplitude * sig.period()[k % sig.samples]

    def to_dict(self) -> dict:
        """JSON-ready dict: ``kind = "signal"``, ``amplitude`` [rad], ``signal``."""
        return {"kind": "signal", "amplitude": self.amplitude,
                "signal": self.signal.to_dict()}


def command_scenario(amplitude: float, excitation: Excitation, settle_periods: int,
                     periods: int, sensors: SensorModel | None = None) -> Scenario:
    """The one run of a broadband command-response estimate (module docstring).

    Parameters
    ----------
    amplitude : float
        Peak of the command [rad].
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
    from ..plant.sensor_model import SensorModel
    from ..simulation.scenarios import JerkLoad, Scenario
    for name, v, low in (("settle periods", settle_periods, 0), ("periods", periods, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ParameterError(f"{name} = {v!r} is not allowed; allowed an integer >= {low}")
    dur = (settle_periods + periods) * excitation.samples / excitation.sample_rate
    return Scenario("broadband command", SignalCommand("step", amplitude=amplitude,
                                                       signal=excitation),
                    JerkLoad(enabled=False), duration=dur, sample_rate=excitation.sample_rate,
                    sensors=SensorModel() if sensors is None else sensors)


def output_distortion(y: np.ndarray, excitation: Excitation, periods: int) -> float:
    """RMS of the period-averaged output spectrum on the unexcited harmonics up to the
    highest line over its RMS on the excited ones [-].

    Parameters
    ----------
    y : ndarray
        ``periods * N`` samples of the output (any unit).
    excitation : Excitation
        The signal (``N``, lines).
    periods : int
        Whole periods [-].

    Returns
    -------
    float
    """
    n = excitation.samples
    Y = np.fft.rfft(np.asarray(y, dtype=float).reshape(periods, n), axis=1).mean(axis=0)
    k = np.asarray(excitation.lines)
    other = np.setdiff1d(np.arange(1, k[-1] + 1), k)
    return float(np.sqrt(np.mean(np.abs(Y[other]) ** 2) / np.mean(np.abs(Y[k]) ** 2)))


def analyse_command(r: SimulationResult, settle_periods: int, periods: int,
                    first_period: int | None = None) -> dict:
    """Estimate of one broadband command run (module docstring).

    Parameters
    ----------
    r : SimulationResult
        The run of :func:`command_scenario` (every sample logged).
    settle_periods, periods : int
        ``P_s`` and how many periods to analyse [-].
    first_period : int, optional
        Index of the first analysed period (default ``P_s``).

    Returns
    -------
    dict
        :func:`~hasctl.analysis.broadband.estimate_lines` (``distortion`` is the output's,
        :func:`output_distortion`) plus ``limited_fraction``.
    """
    from .broadband import estimate_lines
    from .sweep import _LIMITS
    cmd = r.scenario.command
    if not isinstance(cmd, SignalCommand):
        raise ParameterError("this run has no broadband command; allowed a run of "
                             "command_scenario")
    if r.log_every != 1:
        raise ParameterError(f"broadband run logged every {r.log_every} samples; allowed 1")
    exc = cmd.signal
    n = exc.samples
    p0 = settle_periods if first_period is None else first_period
    sl = slice(p0 * n, (p0 + periods) * n)
    xr, xc = r.raw("x_r"), r.raw("x_c")
    if xr.size < sl.stop:
        raise ParameterError(f"the run holds {xr.size // n} periods; allowed analysed periods "
                             f"up to that ({p0} + {periods} asked)")
    out = estimate_lines(xr[sl], xc[sl], exc, periods)
    out["distortion"] = (output_distortion(xc[sl], exc, periods)
                         if exc.kind == "multisine" else None)
    flags = np.zeros(sl.stop - sl.start, dtype=bool)
    for col in _LIMITS:
        flags |= r.raw(col)[sl] != 0.0
    out["limited_fraction"] = float(np.mean(flags))
    return out


def broadband_command(amplitude: float, signal: Excitation | str = "multisine",
                      strategy: Strategy | None = None, params: HASParameters = TABLE5,
                      options: PlantOptions | None = None, sensors: SensorModel | None = None,
                      settle_periods: int | None = None, periods: int | None = None,
                      design: DesignModel | None = None) -> BroadbandEstimate:
    """Broadband estimate of the command response ``theta_c / theta_ref`` in one run.

    Parameters
    ----------
    amplitude : float
        Peak of the command [rad].
    signal : Excitation or {"multisine", "chirp", "prbs"}
        The signal, or a kind for :func:`~hasctl.analysis.broadband.design_signal`'s
        default.
    strategy : Strategy, optional
        Default ``pid`` (the stored tuned gains); the whole strategy runs (trajectory
        generator, feed-forward, force loops, schedule).
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options (default: linear valve law, limits on).
    sensors : SensorModel, optional
        Sensor noise and quantisation (default ideal).
    settle_periods, periods : int, optional
        Settling and analysed periods [-] (default those of the loop breaks).
    design : DesignModel, optional
        The controller's design model.

    Returns
    -------
    BroadbandEstimate
        ``loop = "command"``; ``distortion`` is the output's.
    """
    from ..controllers.strategies import get_strategy
    from ..plant.options import PlantOptions
    from ..simulation import simulate
    from .broadband import (
        DEFAULT_PERIODS,
        DEFAULT_SETTLE_PERIODS,
        BroadbandEstimate,
        _describe_sensors,
        design_signal,
    )
    check_real("amplitude", amplitude, "rad", low=0.0, high=0.5)
    settle_periods = DEFAULT_SETTLE_PERIODS if settle_periods is None else settle_periods
    periods = DEFAULT_PERIODS if periods is None else periods
    exc = design_signal(signal) if isinstance(signal, str) else signal
    strategy = get_strategy("pid") if strategy is None else strategy
    if design is not None:
        strategy = strategy.replace(design=design)
    options = PlantOptions() if options is None else options
    sc = command_scenario(amplitude, exc, settle_periods, periods, sensors)
    r = simulate(sc, strategy, params, options, log_every=1)
    est = analyse_command(r, settle_periods, periods)
    return BroadbandEstimate(
        loop="command", amplitude=float(amplitude), strategy=strategy.name, excitation=exc,
        omega=exc.omega, response=est["response"], h1=est["h1"],
        coherence=est["coherence"], error_bound=est["error_bound"],
        input_amplitude=est["input_amplitude"], distortion=est["distortion"],
        limited_fraction=est["limited_fraction"], settle_periods=settle_periods,
        periods=periods, simulated_time_s=float(sc.duration),
        noise="ideal" if sensors is None else _describe_sensors(sensors),
        extra={"result": r})


def has_prediction(strategy: Strategy) -> bool:
    """Whether the command response of ``strategy`` has a discrete-time linear prediction
    (a plain pid: no schedule, force loop, trajectory generator or feed-forward; the
    sine stream's rule).

    Parameters
    ----------
    strategy : Strategy
        The simulated strategy (gains [A/m, V/m, ...]).

    Returns
    -------
    bool
    """
    return not (strategy.fuzzy or strategy.force_loop or strategy.trajectory
                or strategy.feedforward)


def command_record(est: BroadbandEstimate, linear: ArrayLike | None = None) -> dict:
    """``results.json`` record of a broadband command-response estimate: the loop breaks'
    record (:func:`~hasctl.analysis.broadband.broadband_record`) with the sine stream's
    ``closed_loop`` (bandwidth, peak of the estimate and the prediction, read off the
    lines) in place of ``margins``.

    Parameters
    ----------
    est : BroadbandEstimate
        A :func:`broadband_command` estimate.
    linear : array_like of complex, optional
        The discrete-time prediction ``T`` [-] at ``est.omega`` [rad/s].

    Returns
    -------
    dict
        ``frequency_rad_s`` [rad/s], ``estimate`` (``magnitude_db`` [dB], ``phase_deg``
        [deg]), ``coherence`` [-], ``simulated_time_s`` [s], ...; ``closed_loop``
        (``bandwidth_3db_rad_s`` [rad/s], ``peak_db`` [dB], ``peak_rad_s`` [rad/s]).
    """
    from .broadband import broadband_record
    from .sweep import closed_loop_figures
    rec = broadband_record(est, linear)
    del rec["margins"]
    rec["distortion_of"] = "output x_c (the command is exact)"
    rec["closed_loop"] = {"estimate": closed_loop_figures(est.omega, est.response),
                          "linear": None if linear is None
                          else closed_loop_figures(est.omega, linear)}
    return rec


def command_fit_record(omega: ArrayLike, response: ArrayLike, order: int,
                       strategy: Strategy, params: HASParameters, dt: float = 1e-4,
                       orders: Any = range(1, 13)) -> dict:
    """The ``fit`` entry of ``hasctl sweep --closed --fit``: a fitted command response
    against the discrete-time closed loop.

    Parameters
    ----------
    omega : array_like
        Frequencies of the estimate [rad/s].
    response : array_like of complex
        The estimate ``T`` [-].
    order : int
        Fit order [-].
    strategy : Strategy
        The simulated strategy (a plain pid has a discrete-time prediction).
    params : HASParameters
        Plant (SI).
    dt : float
        Loop sample period [s]: the fit is discrete-time with it.
    orders : iterable of int
        Orders of the model-order report [-].

    Returns
    -------
    dict
        :meth:`~hasctl.analysis.fit.FrdFit.to_dict` plus ``weight`` (``relative``),
        ``closed_loop`` (``fit``, ``discrete``: ``bandwidth_3db_rad_s``, ``peak_db``,
        ``peak_rad_s`` and ``low_gain_db`` (the gain at the lowest line) on a dense grid
        over the data's band, where the fit is meaningful; ``discrete`` None without a
        prediction), ``closed_loop_difference`` (fit - discrete), ``order_report``.
    """
    from .fit import fit_frd, order_report
    from .sweep import closed_loop_figures, command_response_linear
    data = (np.asarray(omega, dtype=float), np.asarray(response, dtype=complex))
    f = fit_frd(data, order, dt, weight="relative")
    rec = f.to_dict()
    w = np.geomspace(data[0].min(), data[0].max(), 2000)

    def figures(T):
        out = closed_loop_figures(w, T)
        out["low_gain_db"] = float(20 * math.log10(abs(T[0])))
        return out

    cf = figures(f.response(w))
    cd = None
    if has_prediction(strategy):
        cd = figures(command_response_linear(w, strategy.gains, params, dt=dt))
    diff = None if cd is None else {
        k: (None if cf[k] is None or cd[k] is None else cf[k] - cd[k])
        for k in ("bandwidth_3db_rad_s", "peak_db", "peak_rad_s", "low_gain_db")}
    orders = tuple(orders)
    rec.update(weight="relative", closed_loop={"fit": cf, "discrete": cd},
               closed_loop_difference=diff,
               order_report=order_report(data, orders, dt, weight="relative")
               if orders else [])
    return rec
