"""Frequency responses evaluated directly, without slycot.

python-control's ``frequency_response`` of a ``StateSpace`` goes through
slycot's ``tb05ad`` when slycot is installed, and the SI-scaled plant makes
some slycot routines return silently wrong results (docs/model.md, pitfall 1).
:func:`freqresp` therefore evaluates ``C (j w I - A)^-1 B + D`` itself, after
diagonal balancing of ``A`` (``scipy.linalg.matrix_balance``), with one
batched LU solve per frequency grid. The result does not depend on whether
slycot is installed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import control
import numpy as np
import scipy.linalg

from ..errors import ParameterError, shorten, suggest

# The margin search grid (one home: the margins, the frozen-loop margins and the sweep read
# it from here)
W_MIN, W_MAX = 1e-4, 1e6
"""Frequency range [rad/s] searched for crossings (covers the 0.2 rad/s slow mode
and the 2.3e3 rad/s piston mode with margin on both sides)."""

N_FULL, N_QUICK = 4000, 1500
"""Grid points (full, quick); crossings are refined with brentq, so the grid only has to
resolve the narrowest resonance (surface mode, relative half-width ~ zeta = 0.05)."""


if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

    from ..plant.coupled import Plant

__all__ = ["freqresp", "response_function", "log_grid", "signal_index", "bandwidth",
           "phase_bandwidth", "plant_bode", "PlantBode"]


def signal_index(labels: Iterable[str], key: str | int, kind: str) -> int:
    """Index of signal ``key`` (name or int) in ``labels``; ParameterError if unknown.

    Parameters
    ----------
    labels : iterable of str
        Signal names, e.g. a model's ``input_labels`` or ``output_labels``.
    key : str or int
        Signal name, or index in ``0 .. len(labels) - 1``.
    kind : str
        Signal kind (e.g. ``"input"``, ``"output"``) used in the error message.

    Returns
    -------
    int
        Index [-] of ``key`` in ``labels``.

    Raises
    ------
    ParameterError
        Index out of range, or unknown name (with the close match and the allowed names).
    """
    labels = list(labels)
    if isinstance(key, (int, np.integer)):
        if not 0 <= key < len(labels):
            raise ParameterError(f"{kind} index {key} out of range; allowed 0..{len(labels) - 1}")
        return int(key)
    if key not in labels:
        raise ParameterError(f"unknown {kind} signal {shorten(key)}{suggest(str(key), labels)}; "
                             f"allowed: {', '.join(labels)}")
    return labels.index(key)


def log_grid(w_min: float = 1e-2, w_max: float = 1e5, n: int = 2000) -> np.ndarray:
    """Logarithmically spaced frequency grid [rad/s].

    Parameters
    ----------
    w_min, w_max : float
        Grid ends [rad/s], ``0 < w_min < w_max``.
    n : int
        Number of points (>= 2).
    """
    if not (0 < w_min < w_max) or n < 2:
        raise ParameterError(f"log_grid: need 0 < w_min < w_max [rad/s] and n >= 2, got "
                             f"w_min={w_min}, w_max={w_max}, n={n}")
    return np.logspace(np.log10(w_min), np.log10(w_max), int(n))


def response_function(sys: control.StateSpace, input: str | int = 0, output: str | int = 0
                     ) -> Callable[..., Any]:
    """Return ``f(w) -> G(jw)`` for one channel, with the balancing done once.

    Parameters
    ----------
    sys : control.StateSpace
        Model (continuous time), any scaling.
    input, output : str or int
        Channel (signal name or index).

    Returns
    -------
    callable
        ``f(w)`` for an array of frequencies [rad/s] (see :func:`freqresp`).
    """
    i = signal_index(sys.input_labels, input, "input")
    o = signal_index(sys.output_labels, output, "output")
    A = np.asarray(sys.A, dtype=float)
    b = np.asarray(sys.B, dtype=float)[:, i]
    c = np.asarray(sys.C, dtype=float)[o, :]
    d = float(np.asarray(sys.D, dtype=float)[o, i])
    n = A.shape[0]
    if n == 0:
        return lambda w: np.full(np.shape(np.atleast_1d(w)), d, dtype=complex)
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Ab = A * (1.0 / scale)[:, None] * scale[None, :]
    bb = (b / scale).astype(complex)
    cb = c * scale
    eye = np.eye(n)

    def f(w):
        w = np.atleast_1d(np.asarray(w, dtype=float))
        M = 1j * w[:, None, None] * eye[None, :, :] - Ab[None, :, :]
        rhs = np.broadcast_to(bb[None, :, None], (w.size, n, 1))
        return np.linalg.solve(M, rhs)[:, :, 0] @ cb + d
    return f


def freqresp(sys: control.StateSpace, w: ArrayLike, input: str | int = 0, output: str | int = 0
            ) -> np.ndarray:
    """Complex frequency response of one channel of a continuous-time state-space model.

    Parameters
    ----------
    sys : control.StateSpace
        Model (continuous time), any scaling.
    w : array_like
        Frequencies [rad/s].
    input, output : str or int
        Channel (signal name or index).

    Returns
    -------
    ndarray of complex
        ``G(j w)`` in the model's units (output unit / input unit).

    Notes
    -----
    ``G(jw) = C (jw I - A)^{-1} B + D`` with ``A`` balanced by a diagonal
    similarity transform ``T`` (``A_b = T^-1 A T``, ``B_b = T^-1 B``,
    ``C_b = C T``), which leaves ``G`` unchanged and keeps the LU solve well
    conditioned for matrices whose entries span 15 decades (SI units).
    """
    return response_function(sys, input, output)(w)


def _first_down_crossing(w: np.ndarray, m: np.ndarray) -> float | None:
    """First frequency [rad/s] where ``m`` (threshold already subtracted) goes from >= 0
    to < 0, interpolated linearly in ``log10(w)``; None if it never does on the grid."""
    idx = np.nonzero((m[:-1] >= 0) & (m[1:] < 0))[0]
    if idx.size == 0:
        return None
    k = idx[0]
    lw = np.log10(w[k:k + 2])
    return float(10 ** (lw[0] - m[k] * (lw[1] - lw[0]) / (m[k + 1] - m[k])))


def bandwidth(w: np.ndarray, g: np.ndarray, db: float = -3.0) -> float | None:
    """First frequency [rad/s] where ``|g/g(w[0])|`` falls below ``db`` dB (log interpolation).

    Parameters
    ----------
    w : ndarray
        Increasing frequencies [rad/s].
    g : ndarray of complex
        Response on ``w``; ``g[0]`` is taken as the DC reference.
    db : float
        Threshold [dB] (negative).

    Returns
    -------
    float or None
        None if the magnitude never drops below the threshold on the grid.
    """
    return _first_down_crossing(w, 20 * np.log10(np.abs(g) / abs(g[0])) - db)


def phase_bandwidth(w: np.ndarray, g: np.ndarray, deg: float = -90.0) -> float | None:
    """First frequency [rad/s] where the unwrapped phase of ``g`` falls below ``deg`` [deg].

    Parameters
    ----------
    w : ndarray
        Increasing frequencies [rad/s].
    g : ndarray of complex
        Response on ``w``; its unwrapped phase is shifted by a multiple of 360 deg
        so that the phase at ``w[0]`` lies within +-180 deg (0 deg for a response
        with positive DC gain).
    deg : float
        Threshold [deg] (negative).

    Returns
    -------
    float or None
        Crossing frequency [rad/s] (log interpolation), or None if the phase never
        falls below the threshold on the grid.
    """
    ph = np.degrees(np.unwrap(np.angle(g))) - deg
    # reference the unwrapped phase to the DC phase branch (0 for a unit-DC response)
    ph -= 360.0 * np.round((ph[0] + deg) / 360.0)
    return _first_down_crossing(w, ph)


class PlantBode:
    """Open-loop Bode data of the SHA, the EMA and the coupled plant (result of :func:`plant_bode`).

    Attributes
    ----------
    w : ndarray
        Frequencies [rad/s].
    responses : dict
        ``label -> (complex response, unit)``; labels such as
        ``"SHA blocked x_s/u_sv"`` [m/A].
    """

    def __init__(self, w: Any, responses: Any) -> None:
        self.w = w
        self.responses = responses

    def to_dict(self) -> dict:
        """Magnitudes [unit] and unwrapped phases [deg] on a thinned grid (every 10th point)."""
        out = {"w_rad_s": self.w[::10].tolist(), "responses": {}}
        for k, (g, unit) in self.responses.items():
            out["responses"][k] = {"unit": unit, "magnitude": np.abs(g[::10]).tolist(),
                                   "phase_deg": np.degrees(np.unwrap(np.angle(g)))[::10].tolist()}
        return out

    def plot(self, fig: Figure | None = None) -> control.ControlPlot:
        """Bode plot of every response: one row per input, one magnitude panel per unit
        [dB re 1 unit] (actuator position, surface angle) and the phase [deg] of that
        input's responses, its legend on the right. Returns the figure."""
        import matplotlib.pyplot as plt

        from .._plotting import control_plot, legend_outside
        fig = fig or plt.figure(figsize=(13, 6.5), layout="constrained")
        inputs = list(dict.fromkeys(u.split("/")[1] for _g, u in self.responses.values()))
        outputs = list(dict.fromkeys(u.split("/")[0] for _g, u in self.responses.values()))
        axs = fig.subplots(len(inputs), len(outputs) + 1, sharex=True, squeeze=False)
        what = {"m": "actuator position", "rad": "surface angle"}
        for n, (k, (g, unit)) in enumerate(self.responses.items()):
            num, den = unit.split("/")
            row = inputs.index(den)
            a_m, a_p = axs[row, outputs.index(num)], axs[row, -1]
            a_m.semilogx(self.w, 20 * np.log10(np.abs(g)), color=f"C{n}")
            a_p.semilogx(self.w, np.degrees(np.unwrap(np.angle(g))), color=f"C{n}",
                         label=f"{k} [{unit}]")
            a_m.set_ylabel(f"|{what.get(num, num)}/input| [dB re 1 {unit}]", fontsize=9)
        for row, den in enumerate(inputs):
            axs[row, -1].set_ylabel("phase [deg]")
            legend_outside(axs[row, -1], fontsize=7, title=f"input in [{den}]")
            for ax in axs[row]:
                ax.grid(True, which="major", alpha=0.3)
        for ax in axs[-1]:
            ax.set_xlabel("frequency [rad/s]")
        fig.suptitle("Open-loop plant (Table 5, linear model)")
        return control_plot(fig, axs)


def plant_bode(plant: Plant | None = None, w: ArrayLike | None = None) -> PlantBode:
    """Open-loop frequency responses of the SHA, the EMA and the coupled plant.

    Parameters
    ----------
    plant : hasctl.plant.Plant, optional
        Default ``Plant()`` (Table 5).
    w : array_like, optional
        Frequencies [rad/s]; default 1e-1 .. 1e4 rad/s, 800 points.

    Returns
    -------
    PlantBode
        SHA alone (blocked, free) ``x_s/u_sv`` [m/A]; EMA alone ``x_m/u_m``
        [m/V]; coupled plant (both attached, loops open) ``x_s/u_sv``,
        ``x_m/u_m`` and ``theta_c/u_sv`` [rad/A], ``theta_c/u_m`` [rad/V]
        (Eq. 4-15, corrected, docs/model.md).
    """
    from ..plant import Plant
    plant = Plant() if plant is None else plant
    w = log_grid(1e-1, 1e4, 800) if w is None else np.asarray(w, dtype=float)
    lin = plant.linear()
    r = {}
    for surf in ("blocked", "free"):
        r[f"SHA {surf} x_s/u_sv"] = (freqresp(plant.sha_linear(surf), w, "u_sv", "x_s"), "m/A")
        r[f"EMA {surf} x_m/u_m"] = (freqresp(plant.ema_linear(surf), w, "u_m", "x_m"), "m/V")
    r["coupled x_s/u_sv"] = (freqresp(lin, w, "u_sv", "x_s"), "m/A")
    r["coupled x_m/u_m"] = (freqresp(lin, w, "u_m", "x_m"), "m/V")
    r["coupled theta_c/u_sv"] = (freqresp(lin, w, "u_sv", "theta_c"), "rad/A")
    r["coupled theta_c/u_m"] = (freqresp(lin, w, "u_m", "theta_c"), "rad/V")
    return PlantBode(w, r)
