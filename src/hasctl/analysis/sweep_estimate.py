"""Sine-stream estimation: the frequency grid and the first-harmonic analysis of a record.

Frequencies on a log grid from :data:`F_MIN_HZ` to :data:`NYQUIST_FRACTION` of the
Nyquist frequency, each snapped to a whole number of samples per period
(:func:`snap_frequency`); the Fourier coefficients over whole periods
(:func:`harmonics`, :func:`first_harmonic_ratio`); margins read off a sampled response
(:func:`sampled_margins`). Method: :mod:`hasctl.analysis.sweep` (which re-exports these
names) and docs/frequency_response.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["F_MIN_HZ", "NYQUIST_FRACTION", "MIN_LOG_PER_PERIOD", "snap_frequency",
           "frequency_grid", "harmonics", "first_harmonic_ratio", "sampled_margins"]

F_MIN_HZ = 0.1
"""Lowest default frequency [Hz]."""


NYQUIST_FRACTION = 0.2
"""Highest default frequency as a fraction of the Nyquist frequency [-] (1 kHz at 10 kHz):
above it the discrete and continuous loops part by more than the phase of half a sample."""


MIN_LOG_PER_PERIOD = 128
"""Logged samples per period at least [-] (the log decimation is chosen for it)."""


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
