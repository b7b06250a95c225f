"""Stability margins of SISO loops from their frequency response, slycot-free.

:func:`margins_from_response` computes gain and phase margins, both crossover
frequencies, the delay margin, the peak sensitivity and the symmetric disk
margin of a loop transfer ``L(jw)`` given as a function of frequency:

1. ``L`` is evaluated on a dense logarithmic grid;
2. every sign change of ``log|L|`` (gain crossover) and of ``Im L`` with
   ``Re L < 0`` (phase crossover, phase = -180 deg) between grid points is
   refined with :func:`scipy.optimize.brentq`;
3. of several crossings the one with the smallest margin is reported, with
   the same convention as python-control's ``stability_margins`` (GM closest
   to 1 in the log sense, PM smallest in absolute value).

The tests cross-check it against python-control's ``stability_margins`` on a
well-scaled transfer function (polynomial method) and on an ``frd`` model,
and against hand-computed margins of ``K/(s(s+1)(s+2))``.

Infinite margins (no crossing) are ``math.inf`` in Python and ``null`` plus a
flag in :meth:`LoopMargins.to_dict`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import control
import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..controllers.gains import GainSet
from ..controllers.tuned import DEFAULT_GAINS
from ..plant import Plant, ss_to_tf
from .frequency import N_FULL, N_QUICK, W_MAX, W_MIN, log_grid, response_function
from .interconnect import broken_loop, loop_label
from .realisation import realisation_check

if TYPE_CHECKING:
    from matplotlib.figure import FigureBase
    from numpy.typing import ArrayLike

    from .realisation import RealisationCheck

__all__ = ["LoopMargins", "margins_from_response", "loop_margins", "python_control_margins",
           "closed_loop_from_broken", "disk_margin_from_sensitivity", "json_float",
           "scaled_loop_tf"]

def json_float(v: float | None) -> float | None:
    """``float(v)`` or None for inf/nan (JSON has no infinity).

    Parameters
    ----------
    v : float or None
        Value in any unit (e.g. a margin in [dB]).

    Returns
    -------
    float or None
    """
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def disk_margin_from_sensitivity(S: np.ndarray) -> tuple[float, float, float, float]:
    """Symmetric (skew 0) disk margin from the sensitivity on a grid.

    Parameters
    ----------
    S : ndarray of complex
        ``S(jw) = 1/(1 + L(jw))`` on a frequency grid.

    Returns
    -------
    alpha : float
        Disk margin ``alpha = 1/max|S - 1/2| = 2/max|S - T|`` [-].
    gain_low_db, gain_high_db : float
        Disk-based gain margin interval [dB]: ``20 log10((2 -+ alpha)/(2 +- alpha))``
        (``gain_high_db = inf`` when ``alpha >= 2``).
    phase_deg : float
        Disk-based phase margin ``2 atan(alpha/2)`` [deg].

    Notes
    -----
    Blight, Dailey, Gangsaas (1994); Seiler, Packard, Gahinet, "An introduction
    to disk margins", IEEE Control Systems 40(5), 2020, with skew sigma = 0:
    the loop stays stable for every gain ``f`` in the disk
    ``|(f - 1)/(f + 1)| < alpha/2``. Same definition as python-control's
    ``disk_margins(L, omega, skew=0)``.
    """
    peak = float(np.max(np.abs(np.asarray(S) - 0.5)))
    alpha = 1.0 / peak
    low = 20 * math.log10((2 - alpha) / (2 + alpha)) if alpha < 2 else -math.inf
    high = 20 * math.log10((2 + alpha) / (2 - alpha)) if alpha < 2 else math.inf
    return alpha, low, high, math.degrees(2 * math.atan(alpha / 2))


@dataclass
class LoopMargins:
    """Margins of one SISO loop (result of :func:`margins_from_response`/:func:`loop_margins`).

    Attributes
    ----------
    name : str
        Loop label (``"sha"``, ``"ema"``, ``"sha_alone"`` ...).
    gain_margin_db : float
        Gain margin [dB] (``inf`` without phase crossover).
    phase_margin_deg : float
        Phase margin [deg] (``inf`` without gain crossover).
    gain_crossover_rad_s : float
        Frequency of the gain crossover that sets the phase margin [rad/s] (nan if none).
    phase_crossover_rad_s : float
        Frequency of the phase crossover that sets the gain margin [rad/s] (nan if none).
    delay_margin_s : float
        Smallest extra loop delay that destabilises [s]: ``min_i PM_i/w_i``
        over all gain crossovers, PM_i in [0, 2 pi) [rad] (inf without gain crossover).
    sensitivity_peak : float
        ``Ms = max |S(jw)|`` [-].
    sensitivity_peak_rad_s : float
        Frequency of the peak [rad/s].
    disk_margin : float
        Symmetric disk margin alpha [-] (:func:`disk_margin_from_sensitivity`).
    disk_gain_margin_db : tuple of float
        Disk-based gain margin interval [dB].
    disk_phase_margin_deg : float
        Disk-based phase margin [deg].
    gain_crossovers, phase_crossovers : list of float
        All crossings found [rad/s].
    stable : bool or None
        Closed-loop stability from the eigenvalues of the closed-loop A matrix
        (None if not checked). Margins of an unstable loop are meaningless.
    poles : ndarray
        Closed-loop poles [rad/s] (empty if not checked).
    w, L : ndarray
        Grid [rad/s] and loop response on it (for plots).
    gains : dict
        ``kp, ki, kd, omega_d`` of the broken loop's PID (units in docs/frequency_response.md).
    open_loop_unstable : int
        Number of poles of ``L`` with ``Re > 0`` (the broken loop's own A matrix; with
        the other loop closed, non-zero means that loop is unstable by itself).
    realisation : RealisationCheck or None
        Fixed/hidden modes and conditioning of the loop's realisation
        (:func:`hasctl.analysis.realisation.realisation_check`; set by :func:`loop_margins`).
        If ``realisation.margins_valid`` is False the margins must not be used.
    """

    name: str
    gain_margin_db: float
    phase_margin_deg: float
    gain_crossover_rad_s: float
    phase_crossover_rad_s: float
    delay_margin_s: float
    sensitivity_peak: float
    sensitivity_peak_rad_s: float
    disk_margin: float
    disk_gain_margin_db: tuple
    disk_phase_margin_deg: float
    gain_crossovers: list = field(default_factory=list)
    phase_crossovers: list = field(default_factory=list)
    stable: bool | None = None
    poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    w: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    L: np.ndarray = field(default_factory=lambda: np.zeros(0, complex), repr=False)
    gains: dict = field(default_factory=dict)
    open_loop_unstable: int = 0
    realisation: RealisationCheck | None = None

    def to_dict(self) -> dict:
        """JSON-ready summary (SI units; inf -> None with ``*_infinite`` flags)."""
        d: dict[str, Any] = {"gain_margin_db": json_float(self.gain_margin_db),
             "gain_margin_infinite": bool(math.isinf(self.gain_margin_db)),
             "phase_margin_deg": json_float(self.phase_margin_deg),
             "phase_margin_infinite": bool(math.isinf(self.phase_margin_deg)),
             "gain_crossover_rad_s": json_float(self.gain_crossover_rad_s),
             "phase_crossover_rad_s": json_float(self.phase_crossover_rad_s),
             "delay_margin_s": json_float(self.delay_margin_s),
             "delay_margin_infinite": bool(math.isinf(self.delay_margin_s)),
             "sensitivity_peak": json_float(self.sensitivity_peak),
             "sensitivity_peak_rad_s": json_float(self.sensitivity_peak_rad_s),
             "disk_margin": json_float(self.disk_margin),
             "disk_gain_margin_db": [json_float(v) for v in self.disk_gain_margin_db],
             "disk_phase_margin_deg": json_float(self.disk_phase_margin_deg),
             "gain_crossovers_rad_s": [float(v) for v in self.gain_crossovers],
             "phase_crossovers_rad_s": [float(v) for v in self.phase_crossovers],
             "closed_loop_stable": self.stable,
             "open_loop_unstable_poles": int(self.open_loop_unstable)}
        if self.poles.size:
            slow = self.poles[np.argmax(self.poles.real)]
            d["slowest_pole_rad_s"] = [float(slow.real), float(slow.imag)]
        if self.stable is False:
            d["note"] = ("closed loop UNSTABLE (eigenvalues of the closed-loop A matrix): "
                         "the margins above are meaningless")
        if self.realisation is not None:
            d["realisation"] = self.realisation.to_dict()
            if not self.realisation.margins_valid:
                d["note"] = "; ".join(self.realisation.warnings)
        d.update(self.gains)
        return d

    def _repr_html_(self) -> str:
        """Notebook display: the margins with their units."""
        from ..display import margins_html
        return margins_html(self)

    def plot(self, fig: FigureBase | None = None) -> control.ControlPlot:
        """Bode (magnitude, phase) and Nyquist plot of ``L`` with the margins marked.

        Parameters
        ----------
        fig : matplotlib.figure.Figure or SubFigure, optional
            Figure to draw into (default: a new 12 x 5 in figure).

        Returns
        -------
        control.ControlPlot
            As python-control's plots and :meth:`SimulationResult.plot`: ``.figure``,
            ``.axes`` (shape (3, 1): magnitude [dB], phase [deg], Nyquist), ``.lines``
            (the Line2D objects of each axes), ``.legend``.
        """
        import matplotlib.pyplot as plt

        from .._plotting import legend_outside
        fig = fig or plt.figure(figsize=(12, 5), layout="constrained")
        gs = fig.add_gridspec(2, 2)
        a_m, a_p, a_n = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0]), \
            fig.add_subplot(gs[:, 1])
        mag = 20 * np.log10(np.abs(self.L))
        ph = np.degrees(np.unwrap(np.angle(self.L)))
        ph -= 360 * np.round((ph[np.argmin(np.abs(mag))] + 180) / 360) if mag.size else 0
        a_m.semilogx(self.w, mag, label="L")
        a_m.axhline(0, color="k", lw=0.5, label="0 dB")
        a_p.semilogx(self.w, ph, label="L")
        a_p.axhline(-180, color="k", lw=0.5, label="-180 deg")
        if math.isfinite(self.gain_crossover_rad_s):
            a_m.axvline(self.gain_crossover_rad_s, color="C1", ls="--",
                        label=f"gain crossover: PM {self.phase_margin_deg:.1f} deg")
            a_p.axvline(self.gain_crossover_rad_s, color="C1", ls="--")
        if math.isfinite(self.phase_crossover_rad_s):
            a_m.axvline(self.phase_crossover_rad_s, color="C2", ls=":",
                        label=f"phase crossover: GM {self.gain_margin_db:.1f} dB")
            a_p.axvline(self.phase_crossover_rad_s, color="C2", ls=":")
        a_m.set_ylabel("|L| [dB]")
        legend_outside(a_m, fontsize=7)
        a_p.set_ylabel("phase L [deg]")
        a_p.set_xlabel("frequency [rad/s]")
        # |L| >= 5 is off the plot: NaN there breaks the line instead of joining across
        near = np.where(np.abs(self.L) < 5, self.L, np.nan)
        a_n.plot(near.real, near.imag, "C0", lw=0.9, label="L(jw), w > 0")
        a_n.plot(near.real, -near.imag, "C0", lw=0.9, alpha=0.35, label="L(jw), w < 0")
        a_n.plot([-1], [0], "r+", ms=10, label="-1")
        t = np.linspace(0, 2 * np.pi, 200)
        a_n.plot(np.cos(t), np.sin(t), "k", lw=0.4, label="unit circle")
        a_n.set_xlim(-3, 2)
        a_n.set_ylim(-2.5, 2.5)
        a_n.set_aspect("equal")
        a_n.set_xlabel("Re L [-]")
        a_n.set_ylabel("Im L [-]")
        a_n.grid(True, alpha=0.3)
        a_n.set_title("Nyquist (|L| < 5)")
        legend_outside(a_n, fontsize=7)
        fig.suptitle(f"loop {self.name}: L = C P")
        axes = np.empty((3, 1), dtype=object)
        lines = np.empty((3, 1), dtype=object)
        legends = np.empty((3, 1), dtype=object)
        for k, a in enumerate((a_m, a_p, a_n)):
            axes[k, 0], lines[k, 0], legends[k, 0] = a, list(a.get_lines()), a.get_legend()
        return control.ControlPlot(lines, axes, fig, legend=legends)


def _crossings(w, vals, scalar):
    idx = np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)[0]
    out = []
    for k in idx:
        try:
            r = brentq(lambda lw: scalar(10 ** lw), math.log10(w[k]), math.log10(w[k + 1]),
                       xtol=1e-13, rtol=1e-12)
        except ValueError:  # sign change lost on the scalar function (rounding): keep grid point
            r = math.log10(w[k])
        out.append(10 ** r)
    return out


def margins_from_response(Lfun: Callable, w: np.ndarray | None = None, *, name: str = "loop",
                          quick: bool = False, poles: ArrayLike | None = None,
                          gains: dict | None = None) -> LoopMargins:
    """Margins of a loop from its frequency response function.

    Parameters
    ----------
    Lfun : callable
        ``Lfun(w) -> L(jw)`` for an array of frequencies [rad/s] (vectorised).
    w : ndarray, optional
        Search grid [rad/s]; default :func:`log_grid` from ``W_MIN`` to
        ``W_MAX`` with ``N_FULL`` (or ``N_QUICK``) points.
    name : str
        Loop label.
    quick : bool
        Coarser default grid.
    poles : array_like, optional
        Closed-loop poles [rad/s]; sets ``stable``.
    gains : dict, optional
        Controller gains stored with the result.

    Returns
    -------
    LoopMargins

    Notes
    -----
    GM = ``1/|L(j w_pc)|`` at ``angle L = -180 deg`` (reported in dB);
    PM = ``180 deg + angle L(j w_gc)`` at ``|L| = 1``; delay margin
    ``PM/w_gc`` (minimum over crossings); ``Ms = max|1/(1+L)|``, refined with
    a bounded scalar search around the grid maximum.
    """
    w = log_grid(W_MIN, W_MAX, N_QUICK if quick else N_FULL) if w is None else np.asarray(w)
    L = np.asarray(Lfun(w))

    def one(x):
        return complex(np.asarray(Lfun(np.array([x])))[0])

    # gain crossovers: log|L| = 0
    wg = _crossings(w, np.log(np.abs(L)), lambda x: math.log(abs(one(x))))
    # phase crossovers: Im L = 0 with Re L < 0 (sin of the phase avoids unwrapping)
    wp_all = _crossings(w, L.imag / np.abs(L), lambda x: one(x).imag / abs(one(x)))
    # ... but not where L passes through 0 (a zero on the imaginary axis, e.g. the EMA
    # loop's at 1000/sqrt(6) rad/s): sin(phase) changes sign there with a 180 deg jump,
    # and the sign of Re L at the root (|L| ~ 1e-13) is rounding noise
    def through_zero(x):
        k = int(np.clip(np.searchsorted(w, x) - 1, 0, w.size - 2))
        return abs(one(x)) < 1e-6 * min(abs(L[k]), abs(L[k + 1]))
    wp = [x for x in wp_all if one(x).real < 0 and not through_zero(x)]

    if wg:
        pms = [((math.degrees(np.angle(one(x))) + 180.0 + 180.0) % 360.0) - 180.0 for x in wg]
        k = int(np.argmin(np.abs(pms)))
        pm, wgc = pms[k], wg[k]
        dm = min(math.radians(p % 360.0) / x for p, x in zip(pms, wg, strict=True))
    else:
        pm, wgc, dm = math.inf, math.nan, math.inf
    if wp:
        gms = [1.0 / abs(one(x)) for x in wp]
        k = int(np.argmin(np.abs(np.log(gms))))
        gm_db, wpc = 20 * math.log10(gms[k]), wp[k]
    else:
        gm_db, wpc = math.inf, math.nan

    S = 1.0 / (1.0 + L)
    k = int(np.argmax(np.abs(S)))
    lo, hi = math.log10(w[max(k - 1, 0)]), math.log10(w[min(k + 1, w.size - 1)])
    ms, wms = float(abs(S[k])), float(w[k])
    if hi > lo:
        res = minimize_scalar(lambda lw: -abs(1.0 / (1.0 + one(10 ** lw))), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-10})
        if -res.fun > ms:
            ms, wms = float(-res.fun), float(10 ** res.x)
    # disk margin: refine max|S - 1/2| around its grid maximum as for Ms
    k = int(np.argmax(np.abs(S - 0.5)))
    lo, hi = math.log10(w[max(k - 1, 0)]), math.log10(w[min(k + 1, w.size - 1)])
    peak = float(abs(S[k] - 0.5))
    if hi > lo:
        res = minimize_scalar(lambda lw: -abs(1.0 / (1.0 + one(10 ** lw)) - 0.5),
                              bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
        peak = max(peak, float(-res.fun))
    alpha, dlo, dhi, dpm = disk_margin_from_sensitivity(np.array([0.5 + peak]))
    poles = np.zeros(0, complex) if poles is None else np.asarray(poles)
    stable = None
    if poles.size:
        from .interconnect import is_stable
        stable = is_stable(poles)
    return LoopMargins(name=name, gain_margin_db=gm_db, phase_margin_deg=pm,
                       gain_crossover_rad_s=wgc, phase_crossover_rad_s=wpc, delay_margin_s=dm,
                       sensitivity_peak=ms, sensitivity_peak_rad_s=wms, disk_margin=alpha,
                       disk_gain_margin_db=(dlo, dhi), disk_phase_margin_deg=dpm,
                       gain_crossovers=wg, phase_crossovers=wp, stable=stable, poles=poles,
                       w=w, L=L, gains=dict(gains or {}))


def closed_loop_from_broken(sys: control.StateSpace) -> np.ndarray:
    """Closed-loop A matrix of a broken loop (:func:`~hasctl.analysis.interconnect.broken_loop`).

    Closing ``u = -y_L`` with ``y_L = C_L x + D_L u`` gives
    ``A_cl = A - B (1 + D_L)^-1 C_L``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time broken-loop model, e.g. :func:`~hasctl.analysis.interconnect.broken_loop`
        (first input: loop-breaking point [A or V]).

    Returns
    -------
    ndarray
        Closed-loop state matrix [1/s].
    """
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    k = list(sys.output_labels).index("L")
    C, D = np.asarray(sys.C)[[k], :], float(np.asarray(sys.D)[k, 0])
    return A - B @ C / (1.0 + D)


def loop_margins(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS, loop: str = "sha",
                 other: str = "closed", *, quick: bool = False, load_pressure: float = 0.0,
                 name: str | None = None, bypass_damping: float | None = None) -> LoopMargins:
    """Loop-at-a-time margins of the SHA or EMA position loop.

    Parameters
    ----------
    plant : Plant, optional
        Default ``Plant()`` (Table 5).
    gains : GainSet
        PID gains.
    loop : {"sha", "ema"}
        Loop broken at its plant input (``u_sv`` [A] / ``u_m`` [V]).
    other : {"closed", "detached", "passive"}
        Other loop closed (coupled MIMO plant), other actuator detached, or
        other actuator attached and passive (EMA free-wheeling / SHA in damping mode).
    quick : bool
        Coarser search grid.
    load_pressure : float
        SHA operating load pressure [Pa] (orifice valve law only).
    name : str, optional
        Label (default :func:`~hasctl.analysis.interconnect.loop_label`: ``loop``,
        ``loop + "_alone"``, ``"sha_ema_freewheel"``, ``"ema_sha_damping"``).
    bypass_damping : float, optional
        Damping c_b of the SHA's damping mode [N s/m] (passive SHA only).

    Returns
    -------
    LoopMargins
        With closed-loop poles and ``stable`` from the closed-loop A matrix, and
        ``realisation`` (hidden modes, conditioning) of the broken loop.
    """
    sys = broken_loop(plant, gains, loop, other, load_pressure=load_pressure,
                      bypass_damping=bypass_damping)
    poles = np.linalg.eigvals(closed_loop_from_broken(sys))
    label = name or loop_label(loop, other)
    res = margins_from_response(response_function(sys, 0, "L"), name=label, quick=quick,
                                poles=poles, gains=getattr(gains, loop).to_dict())
    ol = np.linalg.eigvals(np.asarray(sys.A))
    k = list(sys.output_labels).index("L")
    check = realisation_check(sys.A, np.asarray(sys.B)[:, 0], np.asarray(sys.C)[k, :],
                              float(np.asarray(sys.D)[k, 0]))
    return dataclasses.replace(
        res, realisation=check,
        open_loop_unstable=int(np.sum(ol.real > 1e-9 * np.maximum(1.0, np.abs(ol)))))


def scaled_loop_tf(sys: control.StateSpace, output: str | int = "L"
                  ) -> tuple[control.TransferFunction, float]:
    """Slycot-free, time-scaled transfer function of a broken loop.

    Returns ``(tf, w0)`` with ``tf(s') = L(w0 s')``: the loop converted with
    :func:`hasctl.plant.ss_to_tf` and the Laplace variable scaled by ``w0``,
    the geometric mean of the pole magnitudes [rad/s], so that the polynomial
    coefficients are O(1). Frequencies of ``tf`` are in units of ``w0``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time broken-loop model, e.g. :func:`~hasctl.analysis.interconnect.broken_loop`
        (first input: loop-breaking point [A or V]).
    output : str or int
        Output carrying the loop transfer ``L`` [-].

    Returns
    -------
    tf : control.TransferFunction
        ``L(w0 s')`` [-].
    w0 : float
        Time scale [rad/s].
    """
    tf = ss_to_tf(sys, 0, output)
    num, den = np.asarray(tf.num[0][0], float), np.asarray(tf.den[0][0], float)
    ev = np.abs(np.roots(den))
    ev = ev[ev > 1e-12 * ev.max()]
    w0 = float(np.exp(np.mean(np.log(ev))))
    ns = num * w0 ** np.arange(num.size - 1, -1, -1)
    ds = den * w0 ** np.arange(den.size - 1, -1, -1)
    return control.tf(ns / ds[0], ds / ds[0]), w0


def python_control_margins(sys: control.StateSpace, output: str | int = "L") -> dict:
    """Margins by python-control's ``stability_margins`` on a time-scaled transfer function.

    The loop is converted by :func:`scaled_loop_tf` (slycot-free, ``s = w0 s'``
    so that the polynomial coefficients are O(1)); python-control's polynomial
    method then gives the margins in ``s'``, and the crossover frequencies are
    scaled back by ``w0``. Used as the independent cross-check of
    :func:`margins_from_response`.

    Parameters
    ----------
    sys, output : control.StateSpace, str or int
        The broken loop and its output ``L`` [-], as :func:`scaled_loop_tf` takes them.

    Returns
    -------
    dict
        ``gain_margin_db, phase_margin_deg, phase_crossover_rad_s, gain_crossover_rad_s,
        stability_margin`` (inf where python-control returns inf).
    """
    tf, w0 = scaled_loop_tf(sys, output)
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(tf)
    gm_db = 20 * math.log10(gm) if gm not in (None, math.inf) and gm > 0 else math.inf
    return {"gain_margin_db": gm_db, "phase_margin_deg": float(pm),
            "phase_crossover_rad_s": float(wpc) * w0, "gain_crossover_rad_s": float(wgc) * w0,
            "stability_margin": float(sm)}
