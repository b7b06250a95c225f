"""Gang of four and closed-loop command response of the PID position loops.

- :func:`gang_of_four` - ``S, T, PS, CS`` of one loop broken at its plant
  input (loop at a time, :func:`hasctl.analysis.interconnect.broken_loop`).
- :func:`command_response` - pilot command ``theta_ref`` [rad] to surface
  angle ``theta_c`` [rad] and to force fight ``F_fight`` [N] with both loops
  closed (``x_ref = r_c theta_ref`` to both PIDs): Bode data, -3 dB and
  -90 deg bandwidths, and step metrics (``control.step_info``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import control
import numpy as np

from ..controllers.gains import GainSet
from ..controllers.tuned import DEFAULT_GAINS
from ..errors import ParameterError
from ..plant import Plant
from .frequency import bandwidth, freqresp, log_grid, phase_bandwidth
from .interconnect import broken_loop, closed_loop, closed_loop_poles, is_stable, loop_label
from .margins import json_float

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

__all__ = ["GangOfFour", "gang_of_four", "CommandResponse", "command_response",
           "command_system", "dc_gain"]

_UNITS = {"sha": ("m/A", "A/m"), "ema": ("m/V", "V/m")}


class GangOfFour:
    """``S, T, PS, CS`` of one loop (result of :func:`gang_of_four`).

    Attributes
    ----------
    name : str
        Loop label.
    w : ndarray
        Frequencies [rad/s].
    P, C : ndarray
        Effective plant [m/A or m/V] and controller [A/m or V/m] responses.
    S, T, PS, CS : ndarray
        ``1/(1+PC)`` [-], ``PC/(1+PC)`` [-], ``P/(1+PC)`` [m/A or m/V],
        ``C/(1+PC)`` [A/m or V/m].
    units : dict
        Unit of each function.
    """

    def __init__(self, name: Any, w: Any, P: Any, C: Any, units: Any) -> None:
        self.name, self.w, self.P, self.C = name, w, P, C
        L = P * C
        self.S = 1.0 / (1.0 + L)
        self.T = L / (1.0 + L)
        self.PS = P * self.S
        self.CS = C * self.S
        self.units = {"S": "-", "T": "-", "PS": units[0], "CS": units[1]}

    def peaks(self) -> dict:
        """``{name: (max |.|, frequency [rad/s])}`` for S, T, PS, CS."""
        out = {}
        for k in ("S", "T", "PS", "CS"):
            g = np.abs(getattr(self, k))
            i = int(np.argmax(g))
            out[k] = (float(g[i]), float(self.w[i]))
        return out

    def to_dict(self) -> dict:
        """Peak magnitudes (unit in ``units``) and their frequencies [rad/s]."""
        return {"loop": self.name, "units": self.units,
                "peaks": {k: {"max": v[0], "at_rad_s": v[1]} for k, v in self.peaks().items()}}

    def plot(self, fig: Figure | None = None) -> control.ControlPlot:
        """2x2 magnitude plots of S, T, PS, CS; returns a ``control.ControlPlot`` (``.figure``:
        the matplotlib Figure)."""
        import matplotlib.pyplot as plt

        from .._plotting import control_plot
        fig = fig or plt.figure(figsize=(9, 6), layout="constrained")
        axs = fig.subplots(2, 2, sharex=True).ravel()
        for ax, k in zip(axs, ("S", "T", "PS", "CS"), strict=True):
            g = np.abs(getattr(self, k))
            ax.loglog(self.w, g)
            ax.set_ylim(g.max() * 1e-6, g.max() * 3)  # 6 decades: keeps tick layout cheap
            ax.set_title(f"|{k}| [{self.units[k]}]")
            ax.grid(True, lw=0.3)
        for ax in axs[2:]:
            ax.set_xlabel("frequency [rad/s]")
        fig.suptitle(f"gang of four, loop {self.name}")
        return control_plot(fig, [[axs[0], axs[1]], [axs[2], axs[3]]])


def gang_of_four(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS, loop: str = "sha",
                 other: str = "closed", w: ArrayLike | None = None) -> GangOfFour:
    """Gang of four of one PID loop, the other loop closed or detached.

    Parameters
    ----------
    plant, gains, loop, other
        Plant (default ``Plant()``, Table 5), PID gains, the loop broken at its plant
        input and the state of the other loop, as
        :func:`hasctl.analysis.margins.loop_margins` takes them.
    w : array_like, optional
        Frequencies [rad/s] (default 1e-3 .. 1e5, 1500 points).

    Returns
    -------
    GangOfFour

    Notes
    -----
    ``P`` is the response from the broken input to the actuator's own position
    with the rest of the system as configured; ``C`` is the PID
    ``kp + ki/s + kd s/(1 + s/omega_d)``. ``S`` maps output disturbances
    to the position, ``PS`` input (load/valve) disturbances to the position,
    ``CS`` measurement noise to the actuator command (Astrom & Murray,
    *Feedback Systems*, 2nd ed., sec. 12.1).
    """
    w = log_grid(1e-3, 1e5, 1500) if w is None else np.asarray(w, dtype=float)
    sys = broken_loop(plant, gains, loop, other)
    x = "x_s" if loop == "sha" else "x_m"
    P = freqresp(sys, w, 0, x)
    ctrl = getattr(gains, loop)
    if len(getattr(ctrl, "inputs", ("e",))) > 1:
        raise ParameterError(f"gang_of_four: the {loop} controller has inputs "
                             f"{list(ctrl.inputs)}; allowed: the error only (C P is then the "
                             "loop transfer)")
    C = ctrl.freqresp(w)
    name = loop_label(loop, other)
    return GangOfFour(name, w, P, C, _UNITS[loop])


def command_system(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS
                   ) -> control.StateSpace:
    """Closed loop from ``theta_ref`` [rad] to ``theta_c`` [rad], ``F_fight`` [N], ``x_s, x_m`` [m].

    Both PIDs get ``x_ref = r_c theta_ref`` (no trajectory filter, no
    feed-forward); ``F_air = 0``.

    Parameters
    ----------
    plant : Plant, optional
        Default ``Plant()`` (Table 5); its surface radius ``r_c`` [m] scales the command.
    gains : GainSet
        PID gains of the SHA and EMA position loops.

    Returns
    -------
    control.StateSpace
        SISO-input model (input ``theta_ref`` [rad]) with outputs ``theta_c`` [rad],
        ``F_fight`` [N], ``x_s, x_m`` [m] and the position errors ``e_s, e_m`` [m].
    """
    plant = Plant() if plant is None else plant
    return _command_from_closed(closed_loop(plant, gains), plant.params.surface.radius)


def _command_from_closed(cl, rc):
    B = rc * (np.asarray(cl.B)[:, [0]] + np.asarray(cl.B)[:, [1]])
    outs = ["theta_c", "F_fight", "x_s", "x_m", "e_s", "e_m"]
    idx = [list(cl.output_labels).index(k) for k in outs]
    return control.ss(cl.A, B, np.asarray(cl.C)[idx, :], np.zeros((len(outs), 1)),
                      inputs=["theta_ref"], outputs=outs, name="command_response")


def dc_gain(sys: control.StateSpace, output: str | int) -> float:
    """Steady-state gain ``-C A^-1 B + D`` of one output of a stable SISO-input model.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time model; only its first input is used. ``A`` must be
        invertible (no pole at ``s = 0``).
    output : str or int
        Output signal name or index.

    Returns
    -------
    float
        DC gain in the model's units (output unit / input unit), e.g. [rad/rad]
        for ``theta_c`` of :func:`command_system`.
    """
    k = list(sys.output_labels).index(output) if isinstance(output, str) else int(output)
    x = np.linalg.solve(np.asarray(sys.A), np.asarray(sys.B)[:, 0])
    return float(-np.asarray(sys.C)[k] @ x + np.asarray(sys.D)[k, 0])


class CommandResponse:
    """Closed-loop command response (result of :func:`command_response`).

    Attributes
    ----------
    w : ndarray
        Frequencies [rad/s].
    theta : ndarray
        ``theta_c/theta_ref`` on ``w`` [-].
    fight : ndarray
        ``F_fight/theta_ref`` on ``w`` [N/rad].
    bandwidth_3db_rad_s, bandwidth_90deg_rad_s : float or None
        First frequency where ``|theta_c/theta_ref|`` falls 3 dB below its DC
        value, and where its phase reaches -90 deg [rad/s].
    fight_peak : tuple
        ``(max |F_fight/theta_ref| [N/rad], frequency [rad/s])``.
    t : ndarray
        Step time [s].
    step_theta, step_fight : ndarray
        Unit-step responses [rad/rad], [N/rad].
    step_info : dict
        ``control.step_info`` of ``theta_c`` (rise time 10-90 % [s], settling
        time 2 % [s], overshoot [%], ...), with ``yfinal`` = DC gain.
    fight_step_peak : float
        ``max |F_fight|`` in the unit step [N/rad].
    stable : bool
        Closed loop stable (eigenvalues of its A matrix); if not, the step
        metrics are NaN (None in ``to_dict``) and the Bode data are not a
        steady-state response.
    """

    w: np.ndarray
    theta: np.ndarray
    fight: np.ndarray
    bandwidth_3db_rad_s: float
    bandwidth_90deg_rad_s: float
    dc_theta: float
    fight_peak: tuple[float, float]
    t: np.ndarray
    step_theta: np.ndarray
    step_fight: np.ndarray
    step_info: dict
    fight_step_peak: float
    stable: bool

    def __init__(self, **kw: Any) -> None:
        self.__dict__.update(kw)

    def to_dict(self) -> dict:
        """JSON-ready summary (SI units)."""
        return {"closed_loop_stable": self.stable,
                "bandwidth_3db_rad_s": json_float(self.bandwidth_3db_rad_s),
                "bandwidth_90deg_rad_s": json_float(self.bandwidth_90deg_rad_s),
                "dc_gain_theta": json_float(self.dc_theta),
                "resonance_peak_db": float(20 * np.log10(np.max(np.abs(self.theta)))),
                "fight_peak_n_per_rad": self.fight_peak[0],
                "fight_peak_rad_s": self.fight_peak[1],
                "step_info_theta": {k: json_float(v) for k, v in self.step_info.items()},
                "fight_step_peak_n_per_rad": json_float(self.fight_step_peak),
                "fight_step_final_n_per_rad": json_float(self.step_fight[-1]),
                "step_horizon_s": float(self.t[-1])}

    def plot(self, fig: Figure | None = None) -> control.ControlPlot:
        """Bode magnitude/phase of theta_c/theta_ref, ``|F_fight/theta_ref|``, step responses."""
        import matplotlib.pyplot as plt

        from .._plotting import control_plot, wrapped_phase_deg
        fig = fig or plt.figure(figsize=(11, 7), layout="constrained")
        (a, b), (c, d) = fig.subplots(2, 2)
        a.semilogx(self.w, 20 * np.log10(np.abs(self.theta)), label="theta_c/theta_ref")
        a.axhline(-3, color="k", lw=0.5, label="-3 dB")
        a.set_ylabel("|theta_c/theta_ref| [dB]")
        c.semilogx(*wrapped_phase_deg(self.w, self.theta), label="theta_c/theta_ref")
        c.axhline(-90, color="k", lw=0.5, label="-90 deg")
        c.set_ylim(-360, 0)
        c.set_yticks(np.arange(-360, 1, 90))
        c.set_ylabel("phase [deg], wrapped to [-360, 0)")
        for ax, v, what in ((a, self.bandwidth_3db_rad_s, "-3 dB bandwidth"),
                            (c, self.bandwidth_90deg_rad_s, "-90 deg bandwidth")):
            if v:
                ax.axvline(v, color="C1", ls="--", label=f"{what} {v:.3g} rad/s")
            ax.legend(fontsize=7, loc="lower left")
        b.loglog(self.w, np.abs(self.fight))
        b.set_ylim(np.abs(self.fight).max() * 1e-6, np.abs(self.fight).max() * 3)
        b.set_ylabel("|F_fight/theta_ref| [N/rad]")
        for ax in (a, b, c):
            ax.set_xlabel("frequency [rad/s]")
            ax.grid(True, alpha=0.3)
        d.plot(self.t, self.step_theta, label="theta_c [rad/rad] (left)")
        d2 = d.twinx()
        d2.plot(self.t, self.step_fight / 1e3, "C1", lw=0.8, label="F_fight [kN/rad] (right)")
        d.set_xlabel("time [s]")
        d.set_ylabel("theta_c [rad/rad]")
        d2.set_ylabel("F_fight [kN/rad]", color="C1")
        h1, l1 = d.get_legend_handles_labels()
        h2, l2 = d2.get_legend_handles_labels()
        d.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right")
        fig.suptitle("closed-loop command response (unit step of theta_ref)")
        return control_plot(fig, [[a, b], [c, d]])


def command_response(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS,
                     w: ArrayLike | None = None, t_final: float = 2.0, dt: float = 1e-4
                    ) -> CommandResponse:
    """Closed-loop response to the pilot command: Bode, bandwidths, step metrics.

    Parameters
    ----------
    plant, gains : Plant, GainSet
        Plant (default ``Plant()``) and PID gains.
    w : array_like, optional
        Frequencies [rad/s] (default 1e-2 .. 1e4, 1500 points).
    t_final : float
        Step horizon [s] (2 s covers the surface settling; the 0.2 rad/s
        integrator-fight mode shows as a slowly decaying force-fight tail).
    dt : float
        Step sample time [s] (1e-4 s resolves the rise time, ~25 ms, to 0.5 %;
        the response is the exact zero-order-hold solution, so dt does not
        affect accuracy at the samples).

    Returns
    -------
    CommandResponse
    """
    w = log_grid(1e-2, 1e4, 1500) if w is None else np.asarray(w, dtype=float)
    sys = command_system(plant, gains)
    th = freqresp(sys, w, 0, "theta_c")
    ff = freqresp(sys, w, 0, "F_fight")
    k = int(np.argmax(np.abs(ff)))
    t = np.arange(0.0, t_final + dt / 2, dt)
    r = control.step_response(sys, T=t)
    y_th = np.asarray(r.outputs)[0, 0] if np.ndim(r.outputs) == 3 else r.outputs[0]
    y_ff = np.asarray(r.outputs)[1, 0] if np.ndim(r.outputs) == 3 else r.outputs[1]
    stable = is_stable(closed_loop_poles(sys))
    if stable:
        dc = dc_gain(sys, "theta_c")
        info = dict(control.step_info(y_th, t, yfinal=dc))
    else:  # no steady state: step metrics are meaningless
        dc = float("nan")
        info = dict.fromkeys(("RiseTime", "SettlingTime", "SettlingMin", "SettlingMax",
                              "Overshoot", "Undershoot", "Peak", "PeakTime",
                              "SteadyStateValue"), float("nan"))
    return CommandResponse(stable=stable,
        w=w, theta=th, fight=ff, bandwidth_3db_rad_s=bandwidth(w, th),
        bandwidth_90deg_rad_s=phase_bandwidth(w, th), fight_peak=(float(abs(ff[k])),
                                                                  float(w[k])),
        t=t, step_theta=y_th, step_fight=y_ff, step_info=info, dc_theta=dc,
        fight_step_peak=float(np.max(np.abs(y_ff))))
