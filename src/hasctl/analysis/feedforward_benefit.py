"""Linear feed-forward analysis: tracking error and force fight with and without Eq. 18/19.

The command ``x_r = r_c theta_ref`` [m] passes the trajectory generator's
linear part (Eq. 17), ``x_tr = omega_tr^2/(s^2 + 2 zeta_tr omega_tr s +
omega_tr^2) x_r``; ``x_tr`` is the reference of both PIDs. The feed-forward
is the plant inversion along the trajectory (Eq. 18/19 as corrected in
docs/model.md, section 'Feed-forward'), added to the PID outputs:

    u_SHA_ff = (1/(k_sv k_sq)) [A x' + (1/A)((v/4E) s + k_ce)(m x'' + B x' + F_s)]
    u_EMA_ff = (L s + R) i_ff + k_e N x',
    i_ff = (j N^2 x'' + B_m N^2 x' + F_m)/(k_t N)

(with ``N`` split into kinematic and force ratios as in
:class:`hasctl.plant.PlantOptions`). The loads ``F_s, F_m`` are the
*predicted* shares of the surface load, ``k_s/(k_s+k_ms)`` and
``k_ms/(k_s+k_ms)`` of ``(M_c s^2 + k_aero) x_tr`` (half each for Table 5),
not measured forces: measured forces would close a second, high-gain
feedback path through the 1e8 N/m attachments.

The feed-forward filters are improper (they need ``x_tr'''``); in the
frequency domain they are evaluated exactly at ``s = j w``, so the analysis
needs no extra roll-off. A time-domain implementation needs ``x_tr'''`` from
the trajectory generator's state (docs/model.md, section 'Trajectory generator').

The feed-forward model always uses the nominal parameters (Table 5); the
plant may be perturbed to show how the benefit degrades when the model is
wrong.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.gains import GainSet
from ..controllers.trajectory import OMEGA_TR, ZETA_TR
from ..controllers.tuned import DEFAULT_GAINS
from ..parameters import TABLE5, HASParameters
from ..plant import Plant, PlantOptions
from .frequency import freqresp, log_grid
from .interconnect import closed_loop
from .perturb import PERTURBATIONS, perturbed

if TYPE_CHECKING:
    from collections.abc import Sequence

    import control
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

__all__ = ["TRAJECTORY_OMEGA_RAD_S", "TRAJECTORY_ZETA", "trajectory_filter",
           "feedforward_filters", "FeedforwardAnalysis", "feedforward_analysis",
           "EVAL_FREQUENCIES_RAD_S"]

TRAJECTORY_OMEGA_RAD_S = OMEGA_TR
"""Natural frequency omega_tr [rad/s] of the trajectory generator (Eq. 17), the same
constant as the time-domain generator's :data:`hasctl.controllers.trajectory.OMEGA_TR`
(reasons in docs/assumptions.md)."""

TRAJECTORY_ZETA = ZETA_TR
"""Damping ratio zeta_tr [-] of the trajectory generator (critically damped), the same
constant as :data:`hasctl.controllers.trajectory.ZETA_TR`."""

EVAL_FREQUENCIES_RAD_S = (1.0, 10.0, 40.0)
"""Frequencies [rad/s] at which the report tabulates the feed-forward benefit."""


def trajectory_filter(w: ArrayLike, omega: float = TRAJECTORY_OMEGA_RAD_S,
                      zeta: float = TRAJECTORY_ZETA) -> np.ndarray:
    """``x_tr/x_r (jw) = omega^2/(s^2 + 2 zeta omega s + omega^2)`` (Eq. 17, linear part) [-].

    Parameters
    ----------
    w : array_like
        Frequencies [rad/s].
    omega : float
        Natural frequency ``omega_tr`` of the trajectory generator [rad/s].
    zeta : float
        Damping ratio ``zeta_tr`` of the trajectory generator [-].

    Returns
    -------
    ndarray of complex
        ``x_tr/x_r`` at ``s = j w`` [m/m].
    """
    s = 1j * np.asarray(w, dtype=float)
    return omega ** 2 / (s ** 2 + 2 * zeta * omega * s + omega ** 2)


def feedforward_filters(w: ArrayLike, params: HASParameters = TABLE5,
                        options: PlantOptions | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Frequency responses of the SHA and EMA feed-forward, ``u_ff/x_tr``.

    Parameters
    ----------
    w : array_like
        Frequencies [rad/s].
    params : HASParameters
        The feed-forward's model (normally Table 5).
    options : PlantOptions, optional
        Where the EMA efficiency enters (kinematic and force ratios).

    Returns
    -------
    ff_sha : ndarray
        ``u_sv_ff/x_tr`` [A/m] (Eq. 18, corrected).
    ff_ema : ndarray
        ``u_m_ff/x_tr`` [V/m] (Eq. 19).
    """
    options = options or PlantOptions()
    s = 1j * np.asarray(w, dtype=float)
    sh, em, su = params.sha, params.ema, params.surface
    share_s, share_m = params.load_shares
    load = su.equivalent_mass * s ** 2 + su.aero_stiffness  # [N/m] total surface load
    f_s = share_s * load
    f_m = share_m * load
    p_f = (sh.piston_mass * s ** 2 + sh.damping * s + f_s) / sh.piston_area
    ff_sha = (sh.piston_area * s + (sh.hydraulic_compliance * s + sh.total_flow_pressure) * p_f
              ) / (sh.valve_gain * sh.flow_gain)
    n_kin, n_force = options.ema_ratios(em)
    i_ff = (options.ema_inertia(em) * s ** 2 + em.damping * n_kin * s + f_m / n_force
            ) / em.torque_constant
    ff_ema = (em.inductance * s + em.resistance) * i_ff + em.back_emf_constant * n_kin * s
    return ff_sha, ff_ema


def _responses(plant, gains, w, gtr, ff):
    """Tracking error (x_tr - x_c)/x_r [-] and F_fight/x_r [N/m], with (ff) or without FF."""
    cl = closed_loop(plant, gains)
    out = {}
    for y in ("x_c", "F_fight"):
        h = freqresp(cl, w, "x_ref_s", y) + freqresp(cl, w, "x_ref_m", y)
        if ff is not None:
            h = h + ff[0] * freqresp(cl, w, "d_sv", y) + ff[1] * freqresp(cl, w, "d_m", y)
        out[y] = gtr * h
    return gtr - out["x_c"], out["F_fight"]


class FeedforwardAnalysis:
    """Tracking error and force fight with and without feed-forward (:func:`feedforward_analysis`).

    Attributes
    ----------
    w : ndarray
        Frequencies [rad/s].
    error : dict
        ``"none"`` (PID only), ``"ff"`` (PID + FF, nominal plant) and
        ``"<perturbation> x<factor>"`` (PID + nominal FF on the perturbed
        plant, and ``"none <...>"`` the same plant without FF):
        ``(x_tr - x_c)/x_r`` [-].
    fight : dict
        Same keys, ``F_fight/x_r`` [N/m].
    """

    def __init__(self, w: Any, error: Any, fight: Any, omega_tr: Any, zeta_tr: Any, factors: Any
                ) -> None:
        self.w, self.error, self.fight = w, error, fight
        self.omega_tr, self.zeta_tr, self.factors = omega_tr, zeta_tr, factors

    def _at(self, data, key, w0):
        return float(np.interp(np.log(w0), np.log(self.w), np.abs(data[key])))

    def attenuation_db(self, key: str = "ff", base: str = "none", what: str = "error") -> dict:
        """``20 log10(|with FF| / |without FF|)`` [dB] at :data:`EVAL_FREQUENCIES_RAD_S`."""
        data = self.error if what == "error" else self.fight
        return {w0: 20 * np.log10(self._at(data, key, w0) / self._at(data, base, w0))
                for w0 in EVAL_FREQUENCIES_RAD_S}

    def to_dict(self) -> dict:
        """Magnitudes at the evaluation frequencies and attenuations [dB]."""
        rows = {}
        for key in self.error:
            if key.startswith("none "):
                continue
            base = "none" if key in ("none", "ff") else f"none {key}"
            rows[key] = {
                "error_abs": {str(w0): self._at(self.error, key, w0)
                              for w0 in EVAL_FREQUENCIES_RAD_S},
                "fight_n_per_m": {str(w0): self._at(self.fight, key, w0)
                                  for w0 in EVAL_FREQUENCIES_RAD_S},
                "error_attenuation_db": {str(k): float(v) for k, v in
                                         self.attenuation_db(key, base, "error").items()},
                "fight_attenuation_db": {str(k): float(v) for k, v in
                                         self.attenuation_db(key, base, "fight").items()}}
        return {"omega_tr_rad_s": self.omega_tr, "zeta_tr": self.zeta_tr,
                "eval_frequencies_rad_s": list(EVAL_FREQUENCIES_RAD_S),
                "units": {"error_abs": "m/m ((x_tr - x_c)/x_r)",
                          "fight_n_per_m": "N/m (F_fight/x_r)"},
                "cases": rows}

    def plot(self, fig: Figure | None = None) -> control.ControlPlot:
        """Tracking error and force fight vs frequency: no FF, nominal FF, perturbed plants."""
        import matplotlib.pyplot as plt

        from .._plotting import control_plot, legend_outside
        fig = fig or plt.figure(figsize=(12, 4.5), layout="constrained")
        a, b = fig.subplots(1, 2)
        for key in self.error:
            if key in ("none", "ff") or key.startswith("none "):
                continue
            a.loglog(self.w, np.abs(self.error[key]), color="0.7", lw=0.6)
            b.loglog(self.w, np.abs(self.fight[key]), color="0.7", lw=0.6)
        for key, lab, c in (("none", "PID only", "C0"), ("ff", "PID + FF (nominal)", "C1")):
            a.loglog(self.w, np.abs(self.error[key]), c, label=lab)
            b.loglog(self.w, np.abs(self.fight[key]), c, label=lab)
        a.plot([], [], color="0.7", label="PID + nominal FF, plant +-10/20 %")
        for ax in (a, b):
            ax.axvline(self.omega_tr, color="k", lw=0.5, ls=":",
                       label="" if ax is b else f"omega_tr = {self.omega_tr:.3g} rad/s")
            ax.set_xlabel("frequency [rad/s]")
            top = max(np.abs(v).max() for v in (self.error if ax is a else self.fight).values())
            ax.set_ylim(top * 1e-7, top * 3)
        a.set_ylabel("|(x_tr - x_c)/x_r| [-]")
        b.set_ylabel("|F_fight/x_r| [N/m]")
        legend_outside(b, handles=a.get_legend_handles_labels()[0], fontsize=7)
        fig.suptitle(f"feed-forward benefit (trajectory omega_tr = {self.omega_tr:g} rad/s, "
                     f"zeta_tr = {self.zeta_tr:g})")
        return control_plot(fig, [[a, b]])


def feedforward_analysis(params: HASParameters = TABLE5, gains: GainSet = DEFAULT_GAINS,
                         w: ArrayLike | None = None, *, omega_tr: float = TRAJECTORY_OMEGA_RAD_S,
                         zeta_tr: float = TRAJECTORY_ZETA,
                         factors: Sequence[float] = (0.8, 0.9, 1.1, 1.2),
                         perturbations: Sequence[str] = tuple(PERTURBATIONS)
                        ) -> FeedforwardAnalysis:
    """Tracking error and force fight with and without feed-forward, nominal and perturbed plant.

    Parameters
    ----------
    params : HASParameters
        Nominal parameters: the plant and the feed-forward's model.
    gains : GainSet
        PID gains.
    w : array_like, optional
        Frequencies [rad/s] (default 1e-2 .. 1e3 rad/s, 600 points).
    omega_tr, zeta_tr : float
        Trajectory generator (Eq. 17) [rad/s], [-].
    factors : sequence of float
        Plant-parameter multipliers (the FF keeps the nominal values).
    perturbations : sequence of str
        Keys of :data:`hasctl.analysis.perturb.PERTURBATIONS`.

    Returns
    -------
    FeedforwardAnalysis
    """
    w = log_grid(1e-2, 1e3, 600) if w is None else np.asarray(w, dtype=float)
    gtr = trajectory_filter(w, omega_tr, zeta_tr)
    ff = feedforward_filters(w, params)
    plant = Plant(params)
    error, fight = {}, {}
    error["none"], fight["none"] = _responses(plant, gains, w, gtr, None)
    error["ff"], fight["ff"] = _responses(plant, gains, w, gtr, ff)
    for name in perturbations:
        for f in factors:
            p = Plant(perturbed(params, name, f))
            key = f"{name} x{f:g}"
            error[key], fight[key] = _responses(p, gains, w, gtr, ff)
            error[f"none {key}"], fight[f"none {key}"] = _responses(p, gains, w, gtr, None)
    return FeedforwardAnalysis(w, error, fight, omega_tr, zeta_tr, tuple(factors))
