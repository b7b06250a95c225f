"""Result of one simulation: logged time series, metrics, exports, dict, plot.

The time series follow python-control's :class:`control.TimeResponseData` conventions:
:attr:`~SimulationResult.time` [s], :attr:`~SimulationResult.outputs`,
:attr:`~SimulationResult.states`, :attr:`~SimulationResult.inputs` (arrays of shape
(number of signals, number of samples)) with their ``*_labels``, indexing by name
(``res["theta_c"]``), :meth:`~SimulationResult.to_pandas` and a
:meth:`~SimulationResult.plot` returning a :class:`control.ControlPlot`. Every name and
unit is one row of :data:`SIGNALS` (docs/results.md).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..controllers.kernels.layout import OUTPUT_NAMES, OUTPUT_UNITS
from ..errors import ParameterError, shorten, suggest
from ..plant.layout import P_IM_MAX, P_ISV_MAX, P_UM_MAX, STATE_NAMES
from .layout import COUNT_NAMES, LOG_COLUMNS, STAT_NAMES
from .metrics import compute_metrics, finish_metrics

if TYPE_CHECKING:
    import control
    import pandas as pd
    from matplotlib.figure import Figure

    from .job import Job
    from .timeseries import TimeSeries

__all__ = ["SimulationResult", "SIGNALS", "STATE_LABELS", "INPUT_LABELS", "OUTPUT_LABELS"]

_IDX = {name: i for i, name in enumerate(LOG_COLUMNS)}


def _sig(name, unit, scale=1.0, src=None):
    return (name, unit, src or name, scale)


SIGNALS = (
    [_sig("t", "s"), _sig("theta_ref", "mrad", 1.0, "theta"),
     _sig("theta_tr", "mrad", 1.0, "theta"), _sig("theta_c", "mrad", 1.0, "theta"),
     _sig("x_ref", "m"), _sig("x_tr", "m"), _sig("v_tr", "m/s"), _sig("a_tr", "m/s^2"),
     _sig("j_tr", "m/s^3"),
     _sig("x_s", "m"), _sig("v_s", "m/s"), _sig("p_f", "MPa", 1e-6), _sig("x_m", "m"),
     _sig("v_m", "m/s"), _sig("i_m", "A"), _sig("x_c", "m"), _sig("v_c", "m/s"),
     _sig("F_s", "kN", 1e-3), _sig("F_m", "kN", 1e-3), _sig("F_fight", "kN", 1e-3, "fight"),
     _sig("F_load", "kN", 1e-3), _sig("sync_error", "um", 1e6, "sync"),
     _sig("lim_isv", "-"), _sig("lim_xsv", "-"), _sig("lim_um", "-"), _sig("lim_im", "-")]
    + [_sig(n, u) for n, u in zip(OUTPUT_NAMES, OUTPUT_UNITS, strict=True)
       if n not in ("x_ref", "x_tr", "v_tr", "a_tr", "j_tr")])
"""(name, display unit, source, scale) of every CSV/dict column and exported signal."""

STATE_LABELS = STATE_NAMES
"""The plant's states among :data:`SIGNALS` (:attr:`SimulationResult.states`)."""
INPUT_LABELS = ("u_sv", "u_m", "F_load")
"""The plant's inputs among :data:`SIGNALS` (:attr:`SimulationResult.inputs`): valve
current [A], motor voltage [V] and the external load ``F_air`` [kN] (logged as ``F_load``)."""
OUTPUT_LABELS = tuple(n for n, _u, _s, _c in SIGNALS[1:]
                      if n not in STATE_LABELS and n not in INPUT_LABELS)
"""Every other signal of :data:`SIGNALS` but ``t`` (:attr:`SimulationResult.outputs`)."""
UNITS = {n: u for n, u, _s, _c in SIGNALS}
"""Signal name -> display unit, from :data:`SIGNALS`."""


class SimulationResult:
    """Time series and bookkeeping of one run (returned by :func:`hasctl.simulate`).

    Attributes
    ----------
    job : hasctl.simulation.engine.Job
        The packed run; ``scenario``, ``strategy``, ``params``, ``options`` (the
        simulated plant) and ``design`` (the controller's design model) are its fields.
    log : ndarray, shape (n_log, len(LOG_COLUMNS)), or None
        Raw log in SI units (``hasctl.simulation.layout.LOG_COLUMNS``); None for a
        metrics-only run (``log_every=0``).
    counts : ndarray
        Per-sample counts (limits, limited fuzzy inputs, anti-windup), names in
        ``COUNT_NAMES``.
    log_every : int
        Logging decimation.
    final_state : ndarray, shape (8,)
        Plant state at the end [SI].
    wall_time : float
        Wall time of the compiled loop [s].
    accumulators : ndarray
        The loop's metric accumulators (every sample; :func:`.metrics.accumulate`).
    stats : ndarray
        How each sample's plant step was taken (:data:`.layout.STAT_NAMES`).
    monitor_state : ndarray or None
        The fault monitors' final state (:mod:`hasctl.controllers.kernels.monitor`);
        :attr:`events` reads it.
    """

    def __init__(self, job: Job, log: np.ndarray | None, counts: np.ndarray, log_every: int,
                 final_state: np.ndarray, wall_time: float,
                 accumulators: np.ndarray, stats: np.ndarray,
                 monitor_state: np.ndarray | None = None) -> None:
        self.job = job
        self.monitor_state = monitor_state
        self.accumulators = accumulators
        self.stats = stats
        self.scenario = job.scenario
        self.strategy = job.strategy
        self.params = job.params
        self.options = job.options
        self.design = job.design
        self.log = log
        self.counts = counts
        self.log_every = log_every
        self.final_state = final_state
        self.wall_time = wall_time

    @property
    def events(self) -> dict:
        """What the fault monitors did (docs/model.md, 'Monitoring and reconfiguration').

        Returns
        -------
        dict
            ``monitored`` (bool), ``operation``, ``detection_time_s`` (time of the first
            trip [s] or None), ``detected_by`` (monitor name or None), ``action_time_s``
            (the reconfiguration [s] or None), ``passivated`` (``"sha"``, ``"ema"`` or
            None), ``isolated`` (True: a lane monitor isolated the lane; False: the
            logic reverted to the primary lane without isolation; None: no action).
        """
        from ..controllers.kernels.monitor import (
            ACT_SHA,
            MS_ACTION,
            MS_ISOLATED,
            MS_KACT,
            MS_KDET,
            MS_WHICH,
            WHICH_NAMES,
        )
        ms, dt = self.monitor_state, self.scenario.dt
        out = {"monitored": self.scenario.monitoring, "operation": self.scenario.operation,
               "detection_time_s": None, "detected_by": None, "action_time_s": None,
               "passivated": None, "isolated": None}
        if ms is None or not self.scenario.monitoring:
            return out
        if ms[MS_KDET] >= 0:
            out["detection_time_s"] = float(ms[MS_KDET] * dt)
            out["detected_by"] = WHICH_NAMES[int(ms[MS_WHICH])]
        if ms[MS_KACT] >= 0:
            out["action_time_s"] = float(ms[MS_KACT] * dt)
            out["passivated"] = "sha" if ms[MS_ACTION] == ACT_SHA else "ema"
            out["isolated"] = bool(ms[MS_ISOLATED])
        return out

    # ------------------------------------------- python-control conventions

    @property
    def time(self) -> np.ndarray:
        """Logged times [s] (python-control's ``time``; the same as :attr:`t`)."""
        return self.t

    state_labels = STATE_LABELS
    input_labels = INPUT_LABELS
    output_labels = OUTPUT_LABELS
    units = UNITS

    @property
    def states(self) -> np.ndarray:
        """The plant's states, shape (8, number of samples), rows :attr:`state_labels`,
        units :attr:`units` (e.g. ``p_f`` [MPa])."""
        return np.vstack([self[n] for n in self.state_labels])

    @property
    def inputs(self) -> np.ndarray:
        """The plant's inputs, shape (3, number of samples), rows :attr:`input_labels`
        (``u_sv`` [A], ``u_m`` [V], ``F_load`` [kN])."""
        return np.vstack([self[n] for n in self.input_labels])

    @property
    def outputs(self) -> np.ndarray:
        """Every other logged signal, rows :attr:`output_labels`, units :attr:`units`
        (e.g. ``theta_c`` [mrad], ``F_fight`` [kN])."""
        return np.vstack([self[n] for n in self.output_labels])

    def __getitem__(self, name: str) -> np.ndarray:
        """The signal ``name`` of :data:`SIGNALS` in its unit, e.g. ``res["theta_c"]`` [mrad].

        Raises
        ------
        ParameterError
            An unknown name (one line: the closest name and every allowed one), or a run
            that kept no time series.
        """
        if not isinstance(name, str) or name not in UNITS:
            from .timeseries import unknown_signal_message
            raise ParameterError(unknown_signal_message(name, tuple(UNITS)))
        return self.signal(name)

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in UNITS

    def series(self) -> TimeSeries:
        """The logged signals as a :class:`~hasctl.simulation.timeseries.TimeSeries`
        (every row of :data:`SIGNALS`, in its unit) with the run's facts in ``meta``
        (scenario, strategy, loop and log rates [Hz], decimation, provenance)."""
        from .timeseries import TimeSeries
        names = tuple(UNITS)
        fs = float(self.scenario.sample_rate)
        meta = {"scenario": self.scenario.name, "strategy": self.strategy.name,
                "loop_rate_hz": fs, "log_every": int(self.log_every),
                "log_rate_hz": fs / self.log_every if self.log_every else 0.0,
                "provenance": self.provenance_line()}
        return TimeSeries(names, [UNITS[n] for n in names],
                          np.vstack([self.signal(n) for n in names]), meta)

    def to_pandas(self) -> pd.DataFrame:
        """The signals as a :class:`pandas.DataFrame` (python-control's ``to_pandas``): one
        column per row of :data:`SIGNALS` (time is column ``t`` [s]), units in
        ``df.attrs["units"]``, the run's facts in ``df.attrs["meta"]``.

        Raises
        ------
        ParameterError
            pandas is not installed (``pip install pandas``).
        """
        return self.series().to_pandas()

    def to_npz(self, path: str | Path) -> Path:
        """Write the signals to a NumPy ``.npz`` file, atomically (exact float64;
        layout in :mod:`hasctl.simulation.export`; read back with
        :func:`~hasctl.simulation.export.load_result`). Returns ``path``
        (str or pathlib.Path) as a pathlib.Path."""
        return self._export(path, "npz")

    def to_mat(self, path: str | Path) -> Path:
        """Write the signals to a MATLAB ``.mat`` file, atomically: one column vector per
        signal named as in :data:`SIGNALS` (``t``, ``theta_c``, ...), a struct ``units``
        and a struct ``meta`` (layout in :mod:`hasctl.simulation.export`). Returns ``path``
        (str or pathlib.Path) as a pathlib.Path."""
        return self._export(path, "mat")

    def _export(self, path: str | Path, fmt: str) -> Path:
        from .export import write
        return write(self.series(), path, fmt)

    def _repr_html_(self) -> str:
        from ..display import result_html
        return result_html(self)

    # ------------------------------------------------------------ raw log

    def raw(self, name: str) -> np.ndarray:
        """A raw logged column in SI units (name from ``LOG_COLUMNS``)."""
        if self.log is None:
            raise ParameterError("this run kept no time series (log_every=0, metrics only); "
                                 "simulate again with log_every >= 1 to get signals")
        if name not in _IDX:
            raise ParameterError(f"unknown log column {shorten(name)}{suggest(name, _IDX)}; "
                                 f"allowed: {', '.join(_IDX)}")
        return self.log[:, _IDX[name]]

    def signal(self, name: str) -> np.ndarray:
        """A signal in its display unit (see :data:`SIGNALS`), e.g. ``theta_c`` [mrad]."""
        for n, _unit, src, scale in SIGNALS:
            if n == name:
                return self._eval(src, name) * scale
        raise KeyError(f"unknown signal '{name}'")

    def _eval(self, src, name):
        r_c = self.params.surface.radius
        if src == "theta":
            col = {"theta_ref": "x_r", "theta_tr": "x_tr", "theta_c": "x_c"}[name]
            return self.raw(col) / r_c * 1e3
        if src == "fight":
            return self.raw("F_s") - self.raw("F_m")
        if src == "sync":
            return self.raw("x_s") - self.raw("x_m")
        return self.raw(src)

    def measured(self, name: str) -> np.ndarray:
        """What the controllers read of a sensor channel at the logged samples [SI].

        The true logged value plus the job's noise of those samples, quantised
        (:func:`hasctl.plant.sensors.corrupt`, recomputed here with the same floating-point
        operations, so equal to the loop's measurements); for ideal sensors the true value.

        Parameters
        ----------
        name : str
            ``"x_s"`` [m], ``"x_m"`` [m], ``"F_s"`` [N] or ``"F_m"`` [N]
            (:data:`hasctl.plant.sensor_model.SENSOR_CHANNELS`).

        Returns
        -------
        ndarray
            Measured values at :attr:`t` [m or N].
        """
        from ..plant.sensor_model import SENSOR_CHANNELS, quantise_array
        if name not in SENSOR_CHANNELS:
            raise ParameterError(f"unknown sensor channel {shorten(name)}"
                                 f"{suggest(str(name), SENSOR_CHANNELS)}; allowed: "
                                 f"{', '.join(SENSOR_CHANNELS)}")
        true = self.raw(name)
        if not self.job.sensors_on:
            return true.copy()
        c = SENSOR_CHANNELS.index(name)
        noise = self.job.sensor_noise[::self.log_every, c]
        return quantise_array(true + noise, float(self.job.sensor_quanta[c]))

    @property
    def t(self) -> np.ndarray:
        """Logged times [s]."""
        return self.raw("t")

    def metrics(self) -> dict:
        """Metrics of :mod:`hasctl.simulation.metrics` (paper units), from every sample.

        Returns
        -------
        dict
            Metric name -> value (units in the names, e.g. [kN], [mrad]).
        """
        return finish_metrics(self.accumulators, self.counts, self.scenario.dt,
                              self.effort_limits())

    def effort_limits(self) -> tuple:
        """The simulated plant's limits ``(valve current [A], motor voltage [V], motor
        current [A])``, the denominators of the ``*_over_limit`` metrics."""
        p = self.job.p
        return (float(p[P_ISV_MAX]), float(p[P_UM_MAX]), float(p[P_IM_MAX]))

    def step_stats(self) -> dict:
        """How the plant was propagated: samples per path (:data:`.layout.STAT_NAMES`)."""
        return dict(zip(STAT_NAMES, (int(v) for v in self.stats), strict=True))

    def log_metrics(self) -> dict:
        """The metrics recomputed from the logged samples with
        :func:`~hasctl.simulation.metrics.compute_metrics` (numpy; the reference; equal to
        :meth:`metrics` to ~1e-16 for a full-rate log)."""
        r_c = self.params.surface.radius
        return compute_metrics(self.t, self.raw("x_r") / r_c, self.raw("x_c") / r_c,
                               self.raw("F_s") - self.raw("F_m"), self.raw("x_s"),
                               self.raw("x_m"), self.raw("u_sv"), self.raw("u_m"),
                               self.scenario.load.start_time, self.counts, COUNT_NAMES,
                               self.scenario.dt, i_m=self.raw("i_m"),
                               limits=self.effort_limits())

    def columns(self) -> dict:
        """``{"name [unit]": array}`` of every signal in :data:`SIGNALS`."""
        return {f"{n} [{u}]": self.signal(n) for n, u, _s, _c in SIGNALS}

    def to_csv(self, path: str | Path) -> Path:
        """Write plain CSV: one column per signal, one header row ``name [unit]`` (e.g.
        ``theta_c [mrad]``), one row per sample; written atomically
        (:mod:`hasctl.simulation.export`). What was run (:meth:`provenance`) is not in the
        file: ``hasctl simulate --out`` writes it to ``metrics.json`` beside it, and the
        ``.npz`` / ``.mat`` exports keep it in their ``meta``. Returns ``path``
        (str or pathlib.Path) as a pathlib.Path."""
        return self._export(path, "csv")

    def provenance(self) -> dict:
        """What was run, by name: scenario, strategy, gain set (with its source file),
        design model (with where it came from), plant parameters and options."""
        g = self.strategy.gains
        out = {"scenario": self.scenario.name, "strategy": self.strategy.name,
               "gains": {"name": g.name, "source": g.source},
               "design_model": {"name": self.design.name, "source": self.job.design_source},
               "plant": {"name": self.params.name, "options": self.options.to_dict()}}
        if self.strategy.has_lti:       # a loop runs the user's own controller, not its PID
            own = self.strategy.own_controllers
            out["controllers"] = {loop: _controller_label(c) for loop, c in own.items()
                                  if loop in ("sha", "ema") or c is not None}
        return out

    def provenance_line(self) -> str:
        """:meth:`provenance` as one line (the CSV's comment line, the CLI's text)."""
        p = self.provenance()
        o = p["plant"]["options"]
        own = "".join(f"; {k} loop: {v}" for k, v in p.get("controllers", {}).items()
                      if v != "pid")
        return (f"scenario {p['scenario']}; strategy {p['strategy']}{own}; gains "
                f"{p['gains']['name']} ({p['gains']['source']}); design model "
                f"{p['design_model']['name']} (from the {p['design_model']['source']}); "
                f"plant {p['plant']['name']} (valve law {o['valve_law']}, efficiency "
                f"{o['efficiency']}, limits {'on' if o['limits'] else 'off'})")

    def to_dict(self, series: bool = True) -> dict:
        """JSON-ready dict: what was run, metrics, and (optionally) the series.

        Non-finite metric values are written as ``None`` with ``nonfinite`` listing them.
        """
        met = self.metrics()
        bad = [k for k, v in met.items() if isinstance(v, float) and not math.isfinite(v)]
        d = {"provenance": self.provenance(),
             "scenario": self.scenario.to_dict(), "strategy": self.strategy.to_dict(),
             "params": self.params.to_dict(), "options": self.options.to_dict(),
             "design_model": {"source": self.job.design_source, **self.design.to_dict()},
             "log_every": self.log_every, "wall_time_s": self.wall_time,
             "metrics": {k: (None if k in bad else v) for k, v in met.items()},
             "nonfinite": bad,
             "counts": dict(zip(COUNT_NAMES, self.counts.tolist(), strict=True))}
        if self.scenario.monitoring or self.scenario.operation != "active-active":
            d["events"] = self.events
        if series:
            d["series"] = {k: v.tolist() for k, v in self.columns().items()}
        return d

    def plot(self, fig: Figure | None = None) -> control.ControlPlot:
        """Surface angle, tracking error, force fight and commands against time.

        Parameters
        ----------
        fig : matplotlib.figure.Figure, optional
            Figure to draw into (default: a new 9 x 9 in figure).

        Returns
        -------
        control.ControlPlot
            As python-control's plots: ``.figure``, ``.axes`` (shape (4, 1)), ``.lines``
            (the Line2D objects of each axes), ``.legend``.
        """
        import control
        import matplotlib.pyplot as plt
        if fig is None:
            fig = plt.figure(figsize=(9, 9))
        ax = fig.subplots(4, 1, sharex=True)
        t = self.t
        ax[0].plot(t, self.signal("theta_ref"), "k--", label="theta_ref")
        if self.strategy.trajectory:
            ax[0].plot(t, self.signal("theta_tr"), ":", label="theta_tr")
        ax[0].plot(t, self.signal("theta_c"), label="theta_c")
        ax[0].set_ylabel("angle [mrad]")
        ax[1].plot(t, self.signal("theta_ref") - self.signal("theta_c"))
        ax[1].set_ylabel("tracking error [mrad]")
        ax[2].plot(t, self.signal("F_fight"), label="F_fight")
        ax[2].plot(t, self.signal("F_load"), "--", label="F_load")
        ax[2].set_ylabel("force [kN]")
        ax[3].plot(t, self.signal("u_sv") * 1e3, label="u_sv [mA]")
        ax[3].plot(t, self.signal("u_m"), label="u_m [V]")
        ax[3].set_ylabel("commands")
        ax[3].set_xlabel("t [s]")
        legends = np.empty((4, 1), dtype=object)
        for k in (0, 2, 3):
            legends[k, 0] = ax[k].legend(loc="best")
        fig.suptitle(f"{self.scenario.name} / {self.strategy.name}")
        lines = np.empty((4, 1), dtype=object)
        for k, a in enumerate(ax):
            lines[k, 0] = list(a.get_lines())
        return control.ControlPlot(lines, np.asarray(ax).reshape(4, 1), fig, legend=legends)


assert set(STATE_LABELS) <= set(UNITS) and set(INPUT_LABELS) <= set(UNITS)


def _controller_label(c) -> str:
    """What runs a loop (position or force): ``"pid"``, or the user's controller and where it
    came from."""
    if c is None:
        return "pid"
    if hasattr(c, "n_states"):
        kind = "discrete" if c.dt is not None else "continuous, Tustin at the loop period"
        return f"lti ({c.n_states} states, {kind}; {c.source or 'given'})"
    return f"python callable ({getattr(c, 'fn', c)!r})"
