"""Periodic broadband excitations: multisine, periodic chirp and PRBS on one FFT grid.

Each signal is one period of ``N`` samples at the loop rate ``f_s``, repeated, and
normalised to a peak of 1 (the injection's amplitude is then its peak, in [A] or [V]).
Its spectrum lies on the grid of one period, ``f_k = k f_s / N`` (``k`` integer): over
whole periods in steady state there is no leakage, and the estimator
(:mod:`hasctl.analysis.broadband`) reads each excited line ``k`` from its DFT bin.

- **Multisine** (Schroeder 1970; Pintelon & Schoukens 2012, ch. 5): equal amplitudes on a
  chosen set of harmonics ``k_1 < ... < k_K`` (default: log-spaced, distinct), phases
  ``phi_k = -2 pi sum_{l < k} (k - l) p_l`` over the full grid with ``p_l`` the relative
  power (``1/K`` on an excited line, 0 elsewhere): Schroeder's low-crest-factor rule,
  which for consecutive harmonics is ``phi_k = -pi k (k - 1) / K``. On a sparse
  (log-spaced) set Schroeder's rule alone leaves a crest factor near 4; ``crest``
  iterations of clipping (Van der Ouderaa, Schoukens & Renneboog 1988: clip the period
  at a fraction of its peak, keep the phases of the excited lines of its spectrum, reset
  their amplitudes, repeat; the lowest-crest period is kept) bring it to about 2.8 (the
  default 85-line design: 4.1 -> 2.84 in 100 iterations).
  Crest factor ``CF = max|x| / rms(x)`` is reported (a random-phase multisine has 3-4).
- **Periodic chirp** (exponential sweep): ``x(t) = sin(phi(t))`` with instantaneous
  frequency ``f(t) = f_1 (f_2/f_1)^(t/T)`` over one period ``T = N/f_s``; the sweep rate is
  ``log10(f_2/f_1) / T`` [decade/s], the same dwell per decade at every frequency.
  ``f_2`` is nudged so that ``phi(T) = 2 pi M`` with ``M`` integer (the period closes, the
  spectrum lies on the grid). Crest factor sqrt(2).
- **PRBS** (maximal-length sequence of a Fibonacci linear-feedback shift register of
  order ``n``, primitive feedback polynomials of :data:`LFSR_TAPS`; Godfrey 1993): period
  ``2^n - 1`` bits, each held ``clock`` samples (clock frequency ``f_c = f_s / clock``),
  values +-1 (crest factor 1). Its power spectrum is flat to within
  ``sinc^2(f/f_c)``: -3 dB at ``0.44 f_c``; the excited band is taken up to
  :data:`PRBS_BAND_FRACTION` ``f_c`` (power within 1.5 dB of the lowest line's).

Periodic signals let the estimator average whole periods after the transients and
measure the noise (and any non-periodic residue) from the spread between periods.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_choice, check_real, check_table

__all__ = ["Excitation", "SIGNALS", "LFSR_TAPS", "PRBS_BAND_FRACTION", "multisine",
           "periodic_chirp", "prbs", "log_lines", "schroeder_phases", "lfsr_sequence",
           "excitation_from_dict"]

SIGNALS = ("multisine", "chirp", "prbs")
"""The broadband signal kinds."""

LFSR_TAPS = {2: (2, 1), 3: (3, 2), 4: (4, 3), 5: (5, 3), 6: (6, 5), 7: (7, 6),
             8: (8, 6, 5, 4), 9: (9, 5), 10: (10, 7), 11: (11, 9), 12: (12, 11, 10, 4),
             13: (13, 12, 11, 8), 14: (14, 13, 12, 2), 15: (15, 14), 16: (16, 15, 13, 4),
             17: (17, 14), 18: (18, 11), 19: (19, 18, 17, 14), 20: (20, 17)}
"""Order -> feedback taps of a maximal-length Fibonacci LFSR (exponents of a primitive
polynomial over GF(2), e.g. ``x^9 + x^5 + 1``; Xilinx application note XAPP 052 table).
The period ``2^n - 1`` is checked when the sequence is generated."""

PRBS_BAND_FRACTION = 0.25
"""Highest excited PRBS line as a fraction of the clock frequency [-]: ``sinc^2(0.25)``
= -0.9 dB, so every excited line has power within 1 dB of the lowest."""


@dataclass(frozen=True)
class Excitation:
    """One period of a broadband signal (module docstring).

    Attributes
    ----------
    kind : {"multisine", "chirp", "prbs"}
        Signal kind.
    sample_rate : float
        Loop rate ``f_s`` [Hz].
    samples : int
        Samples per period ``N`` [-]; fundamental ``f_0 = f_s / N`` [Hz].
    lines : tuple of int
        Excited harmonics ``k`` of ``f_0`` (the lines the estimator reads) [-].
    order : int
        PRBS register order ``n`` (0 otherwise) [-].
    clock : int
        PRBS samples per bit (0 otherwise) [-].
    f_start, f_stop : float
        Chirp start and (closing) stop frequency [Hz] (0 otherwise).
    crest : int
        Multisine clipping iterations after Schroeder's phases (0: Schroeder's alone) [-].
    """

    kind: str
    sample_rate: float
    samples: int
    lines: tuple
    order: int = 0
    clock: int = 0
    f_start: float = 0.0
    f_stop: float = 0.0
    crest: int = 0

    def __post_init__(self):
        check_choice("excitation.kind", self.kind, SIGNALS)
        check_real("excitation.sample_rate", self.sample_rate, "Hz", low=0.0)
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or \
                self.samples < 4:
            raise ParameterError(f"excitation.samples = {self.samples!r} is not allowed; "
                                 "allowed an integer >= 4 (samples per period)")
        lines = tuple(int(k) for k in self.lines)
        if not lines or min(lines) < 1 or max(lines) >= self.samples / 2 or \
                len(set(lines)) != len(lines):
            raise ParameterError(f"excitation.lines = {len(lines)} harmonics in "
                                 f"[{min(lines, default=0)}, {max(lines, default=0)}] are not "
                                 f"allowed; allowed distinct integers in [1, {self.samples / 2:g})"
                                 " (below the Nyquist frequency)")
        object.__setattr__(self, "lines", tuple(sorted(lines)))

    @property
    def fundamental_hz(self) -> float:
        """``f_0 = f_s / N`` [Hz]."""
        return self.sample_rate / self.samples

    @property
    def period_s(self) -> float:
        """``T = N / f_s`` [s]."""
        return self.samples / self.sample_rate

    @property
    def omega(self) -> np.ndarray:
        """Excited frequencies ``2 pi k f_0`` [rad/s]."""
        return 2.0 * np.pi * self.fundamental_hz * np.asarray(self.lines, dtype=float)

    def period(self) -> np.ndarray:
        """One period of the signal, peak 1 [-] (module docstring).

        Returns
        -------
        ndarray, shape (samples,)
        """
        if self.kind == "multisine":
            x = _multisine_period(self.samples, self.lines, self.crest).copy()
        elif self.kind == "chirp":
            t = np.arange(self.samples) / self.sample_rate
            r = math.log(self.f_stop / self.f_start)
            x = np.sin(2 * np.pi * self.f_start * self.period_s / r
                       * np.expm1(r * t / self.period_s))
        else:
            bits = lfsr_sequence(self.order)
            x = np.repeat(2.0 * bits - 1.0, self.clock)
        return x / np.max(np.abs(x))

    @property
    def crest_factor(self) -> float:
        """``max|x| / rms(x)`` of one period [-]."""
        x = self.period()
        return float(np.max(np.abs(x)) / np.sqrt(np.mean(x * x)))

    @property
    def sweep_rate_decade_s(self) -> float:
        """Chirp sweep rate ``log10(f_2/f_1) / T`` [decade/s] (0 for other kinds)."""
        if self.kind != "chirp":
            return 0.0
        return math.log10(self.f_stop / self.f_start) / self.period_s

    def describe(self) -> str:
        """One line: kind, period, band, lines and the kind's design figures."""
        w = self.omega
        head = (f"{self.kind}: period {self.period_s:.4g} s ({self.samples} samples), "
                f"{len(self.lines)} excited lines {w[0]:.4g}-{w[-1]:.4g} rad/s, crest "
                f"factor {self.crest_factor:.3g}")
        if self.kind == "chirp":
            head += (f", exponential sweep {self.f_start:.4g}-{self.f_stop:.4g} Hz at "
                     f"{self.sweep_rate_decade_s:.3g} decade/s")
        elif self.kind == "prbs":
            head += (f", LFSR order {self.order} (period {2 ** self.order - 1} bits), clock "
                     f"{self.sample_rate / self.clock:.4g} Hz ({self.clock} samples per bit)")
        return head

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict (:func:`excitation_from_dict` reads it back)."""
        d = {"kind": self.kind, "sample_rate": self.sample_rate, "samples": self.samples,
             "lines": list(self.lines)}
        if self.kind == "prbs":
            d.update(order=self.order, clock=self.clock)
        if self.kind == "chirp":
            d.update(f_start=self.f_start, f_stop=self.f_stop)
        if self.crest:
            d["crest"] = self.crest
        return d


def excitation_from_dict(data: dict, source: str = "excitation") -> Excitation:
    """An :class:`Excitation` from :meth:`Excitation.to_dict` (e.g. a scenario's
    ``[injection.signal]`` table).

    Parameters
    ----------
    data : dict
        ``kind``, ``sample_rate`` [Hz], ``samples``, ``lines`` and the kind's fields.
    source : str
        Origin for messages (the scenario file's path).

    Returns
    -------
    Excitation
    """
    allowed = ("kind", "sample_rate", "samples", "lines", "order", "clock", "f_start",
               "f_stop", "crest")
    check_table(data, source, "[injection.signal]", allowed, "injection.signal.{}")
    return Excitation(**{**data, "lines": tuple(data.get("lines", ()))})


def log_lines(k_min: int, k_max: int, per_decade: float) -> tuple:
    """Distinct harmonics log-spaced from ``k_min`` to ``k_max``, about ``per_decade``
    per decade (fewer where the grid is coarser than that) [-].

    Parameters
    ----------
    k_min, k_max : int
        First and last harmonic [-] (``1 <= k_min <= k_max``).
    per_decade : float
        Wanted lines per decade [-].

    Returns
    -------
    tuple of int
    """
    if k_min < 1 or k_max < k_min:
        raise ParameterError(f"harmonics {k_min}..{k_max} are not allowed; allowed "
                             "1 <= k_min <= k_max")
    n = max(2, int(round(per_decade * math.log10(max(k_max / k_min, 1.0 + 1e-12)))) + 1)
    return tuple(int(k) for k in np.unique(np.round(np.geomspace(k_min, k_max, n))))


def schroeder_phases(lines: tuple) -> np.ndarray:
    """Schroeder's phases for equal amplitudes on ``lines`` [rad].

    ``phi_k = -2 pi sum_{l < k} (k - l) p_l``, ``p_l = 1/K`` on each of the ``K``
    excited harmonics (Schroeder 1970, Eq. 11, with the power spectrum zero on the
    unexcited harmonics); consecutive harmonics ``1..K`` give ``-pi k (k - 1) / K``.

    Parameters
    ----------
    lines : tuple of int
        Excited harmonics, ascending [-].

    Returns
    -------
    ndarray
        One phase per line [rad].
    """
    k = np.asarray(lines, dtype=float)
    p = 1.0 / len(k)
    # sum over excited l < k of (k - l) p, computed with cumulative sums (exact integers)
    idx = np.arange(len(k))
    csum = np.concatenate(([0.0], np.cumsum(k)[:-1]))
    return -2.0 * np.pi * p * (idx * k - csum)


CLIP_FRACTION = 0.5
"""Clipping level of the crest-factor iterations, as a fraction of the period's peak [-]."""


@functools.lru_cache(maxsize=16)
def _multisine_period(n: int, lines: tuple, crest: int) -> np.ndarray:
    """One period (peak not normalised) of the equal-amplitude multisine (module
    docstring): Schroeder's phases, then ``crest`` clipping iterations."""
    k = np.asarray(lines)
    spec = np.zeros(n // 2 + 1, dtype=complex)
    spec[k] = np.exp(1j * schroeder_phases(lines))
    x = np.fft.irfft(spec, n)
    best, best_cf = x, _cf(x)
    for _ in range(crest):
        peak = np.max(np.abs(x))
        s = np.fft.rfft(np.clip(x, -CLIP_FRACTION * peak, CLIP_FRACTION * peak))
        spec = np.zeros_like(s)
        spec[k] = np.exp(1j * np.angle(s[k]))
        x = np.fft.irfft(spec, n)
        cf = _cf(x)
        if cf < best_cf:
            best, best_cf = x, cf
    best.setflags(write=False)
    return best


def _cf(x):
    return float(np.max(np.abs(x)) / np.sqrt(np.mean(x * x)))


def lfsr_sequence(order: int) -> np.ndarray:
    """One period (``2^n - 1`` bits) of the maximal-length LFSR sequence of order ``n``.

    Parameters
    ----------
    order : int
        Register length ``n`` (a key of :data:`LFSR_TAPS`) [-].

    Returns
    -------
    ndarray of float, shape (2^n - 1,)
        Bits 0/1 (all-ones start state).
    """
    if order not in LFSR_TAPS:
        raise ParameterError(f"PRBS order = {order!r} is not allowed; allowed an integer in "
                             f"[{min(LFSR_TAPS)}, {max(LFSR_TAPS)}]")
    taps = LFSR_TAPS[order]
    n = 2 ** order - 1
    state = [1] * order
    out = np.empty(n)
    for i in range(n):
        out[i] = state[-1]
        fb = 0
        for t in taps:
            fb ^= state[t - 1]
        state = [fb] + state[:-1]
    if state != [1] * order or int(out.sum()) != 2 ** (order - 1):
        raise ParameterError(f"LFSR taps {taps} of order {order} are not maximal-length")
    return out


def _samples_for(period_s: float, sample_rate: float) -> int:
    check_real("period", period_s, "s", low=0.0)
    n = int(round(period_s * sample_rate))
    if n < 4:
        raise ParameterError(f"period = {period_s:g} s is {n} samples at {sample_rate:g} Hz; "
                             "allowed at least 4 samples")
    return n


def _band_lines(name, f_lo, f_hi, sample_rate, n):
    f0 = sample_rate / n
    check_real(f"{name} lowest frequency", f_lo, "Hz", low=0.0)
    check_real(f"{name} highest frequency", f_hi, "Hz", low=0.0, high=0.5 * sample_rate,
               high_open=True)
    k_lo, k_hi = max(1, math.ceil(f_lo / f0 - 1e-9)), math.floor(f_hi / f0 + 1e-9)
    if k_hi < k_lo:
        raise ParameterError(
            f"{name} band {f_lo:g}-{f_hi:g} Hz holds no line of the period's grid "
            f"(f_0 = {f0:g} Hz); allowed a band containing a multiple of f_0, or a longer "
            "period")
    return k_lo, k_hi


def multisine(period_s: float, f_lo: float, f_hi: float, sample_rate: float = 10_000.0,
              per_decade: float = 30.0, crest: int = 100) -> Excitation:
    """A Schroeder-phased multisine, crest factor lowered by clipping (module docstring).

    Parameters
    ----------
    period_s : float
        Period ``T`` [s] (rounded to whole samples; ``f_0 = 1/T``).
    f_lo, f_hi : float
        Band [Hz]: lines from the first multiple of ``f_0`` at or above ``f_lo`` to the
        last at or below ``f_hi``.
    sample_rate : float
        Loop rate [Hz].
    per_decade : float
        Lines per decade (log-spaced distinct harmonics) [-].
    crest : int
        Clipping iterations (0: Schroeder's phases alone) [-].

    Returns
    -------
    Excitation
    """
    n = _samples_for(period_s, sample_rate)
    k_lo, k_hi = _band_lines("multisine", f_lo, f_hi, sample_rate, n)
    check_real("lines per decade", per_decade, "-", low=0.0)
    return Excitation("multisine", float(sample_rate), n, log_lines(k_lo, k_hi, per_decade),
                      crest=int(crest))


def periodic_chirp(period_s: float, f_lo: float, f_hi: float,
                   sample_rate: float = 10_000.0, per_decade: float = 30.0) -> Excitation:
    """An exponential chirp that closes on itself after one period (module docstring).

    The analysed lines are log-spaced (``per_decade``) in ``[f_lo, f_hi]``; the sweep
    itself runs from ``f_lo / 1.5`` to about ``1.5 f_hi`` so that the band's edges see the
    full sweep (the spectrum of a finite sweep rolls off at its ends).

    Parameters
    ----------
    period_s : float
        Period = sweep time ``T`` [s].
    f_lo, f_hi : float
        Analysed band [Hz].
    sample_rate : float
        Loop rate [Hz].
    per_decade : float
        Analysed lines per decade [-].

    Returns
    -------
    Excitation
    """
    n = _samples_for(period_s, sample_rate)
    k_lo, k_hi = _band_lines("chirp", f_lo, f_hi, sample_rate, n)
    t = n / sample_rate
    f1 = f_lo / 1.5
    f2 = min(1.5 * f_hi, 0.45 * sample_rate)
    # close the phase: 2 pi f1 T (f2/f1 - 1)/ln(f2/f1) = 2 pi M; solve for f2 given M
    m = round(f1 * t * (f2 / f1 - 1.0) / math.log(f2 / f1))

    def g(x):
        return f1 * t * (x / f1 - 1.0) / math.log(x / f1) - m

    from scipy.optimize import brentq
    f2 = brentq(g, f1 * 1.0001, 0.49 * sample_rate, xtol=1e-13, rtol=1e-15)
    return Excitation("chirp", float(sample_rate), n, log_lines(k_lo, k_hi, per_decade),
                      f_start=float(f1), f_stop=float(f2))


def prbs(order: int, clock: int, f_lo: float | None = None, sample_rate: float = 10_000.0,
         f_hi: float | None = None) -> Excitation:
    """A maximal-length PRBS (module docstring).

    Parameters
    ----------
    order : int
        Register order ``n`` (period ``2^n - 1`` bits) [-].
    clock : int
        Samples per bit (clock ``f_c = f_s / clock``) [-].
    f_lo : float, optional
        Lowest analysed frequency [Hz] (default ``f_0``).
    sample_rate : float
        Loop rate [Hz].
    f_hi : float, optional
        Highest analysed frequency [Hz] (default and at most
        :data:`PRBS_BAND_FRACTION` ``f_c``).

    Returns
    -------
    Excitation
        Every harmonic of ``f_0`` in the band is excited and analysed.
    """
    if isinstance(clock, bool) or not isinstance(clock, int) or clock < 1:
        raise ParameterError(f"PRBS clock = {clock!r} samples per bit is not allowed; "
                             "allowed an integer >= 1")
    if order not in LFSR_TAPS:
        lfsr_sequence(order)                 # the one message for an order without taps
    n = (2 ** order - 1) * clock
    f_c = sample_rate / clock
    top = PRBS_BAND_FRACTION * f_c
    f_hi = top if f_hi is None else f_hi
    if f_hi > top * (1 + 1e-12):
        raise ParameterError(f"PRBS highest frequency = {f_hi:g} Hz is above "
                             f"{PRBS_BAND_FRACTION:g} x the clock {f_c:g} Hz = {top:g} Hz; "
                             "allowed <= that (or a faster clock)")
    f0 = sample_rate / n
    k_lo, k_hi = _band_lines("PRBS", f0 if f_lo is None else f_lo, f_hi, sample_rate, n)
    return Excitation("prbs", float(sample_rate), n, tuple(range(k_lo, k_hi + 1)),
                      order=int(order), clock=int(clock))
