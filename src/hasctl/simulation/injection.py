"""A sine injected at a loop's break point: the instrument of sine-stream estimation.

A scenario's ``injection`` (default None) adds ``d_k = A sin(2 pi f t_k)`` to one plant
input of the sampled-data loop, after the controller and before the actuator's
saturation: the plant sees ``u = c + d`` with ``c`` the controller's output, which the
log keeps (``u_sv`` or ``u_m`` columns). The two-signal method of
:mod:`hasctl.analysis.sweep` then estimates the loop broken there,
``L(j omega) = -C_1 / U_1`` (docs/frequency_response.md, 'Validation against the
nonlinear loop').

TOML (``[injection]`` in a scenario file)::

    [injection]
    channel = "u_sv"     # or "u_m"
    amplitude = 0.05     # [A] for u_sv, [V] for u_m
    frequency = 2.0      # [Hz], below the Nyquist frequency

A broadband injection (``hasctl sweep --signal``) replaces the sine by one period of a
periodic excitation (:mod:`hasctl.simulation.excitation`: multisine, periodic chirp,
PRBS), repeated, scaled to the peak ``amplitude``; ``frequency`` is then its fundamental
``f_s / N`` [Hz] and the ``[injection.signal]`` table holds the design
(:meth:`~hasctl.simulation.excitation.Excitation.to_dict`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, check_real, check_table, shorten, suggest

if TYPE_CHECKING:
    from .excitation import Excitation

__all__ = ["Injection", "CHANNELS", "injection_from_table", "pack_injection", "NO_INJECTION"]

CHANNELS = {"u_sv": ("A", 1), "u_m": ("V", 2)}
"""Channel -> (unit of the amplitude, code in the compiled loop)."""

NO_INJECTION = np.zeros(1)
"""The packed injection of a run without one (never read)."""
NO_INJECTION.setflags(write=False)

_KEYS = ("channel", "amplitude", "frequency", "signal")


@dataclass(frozen=True)
class Injection:
    """A sine added to one plant input (module docstring).

    Attributes
    ----------
    channel : str
        ``"u_sv"`` (SHA valve current) or ``"u_m"`` (EMA motor voltage).
    amplitude : float
        ``A`` [A] or [V] (> 0).
    frequency : float
        ``f`` [Hz] (> 0; the scenario checks ``f`` below its Nyquist frequency); with a
        ``signal``, its fundamental ``f_s / N``.
    signal : Excitation or None
        A periodic broadband excitation instead of the sine (default None: the sine;
        ``amplitude`` is then the signal's peak).
    """

    channel: str
    amplitude: float
    frequency: float
    signal: Excitation | None = None

    def __post_init__(self):
        if not isinstance(self.channel, str) or self.channel not in CHANNELS:
            raise ParameterError(f"injection.channel = {shorten(self.channel)}"
                                 f"{suggest(str(self.channel), CHANNELS)} is not allowed; "
                                 f"allowed: {', '.join(CHANNELS)}")
        unit = CHANNELS[self.channel][0]
        object.__setattr__(self, "amplitude", check_real(
            "injection.amplitude", self.amplitude, unit, low=0.0, high=1e4))
        object.__setattr__(self, "frequency", check_real(
            "injection.frequency", self.frequency, "Hz", low=0.0, high=1e7))
        if self.signal is not None:
            from .excitation import Excitation
            if not isinstance(self.signal, Excitation):
                raise ParameterError(f"injection.signal = {shorten(self.signal)} must be an "
                                     "Excitation (hasctl.simulation.excitation) or None")
            f0 = self.signal.fundamental_hz
            if abs(self.frequency - f0) > 1e-9 * f0:
                raise ParameterError(f"injection.frequency = {self.frequency:g} Hz is not "
                                     f"the signal's fundamental {f0:g} Hz; allowed {f0:g} Hz")

    @classmethod
    def broadband(cls, channel: str, amplitude: float, signal: Excitation) -> Injection:
        """A periodic broadband injection of peak ``amplitude`` [A or V].

        Parameters
        ----------
        channel : {"u_sv", "u_m"}
            Plant input.
        amplitude : float
            Peak of the injected signal [A] or [V].
        signal : Excitation
            One period of the signal (:mod:`hasctl.simulation.excitation`).

        Returns
        -------
        Injection
        """
        return cls(channel, amplitude, signal.fundamental_hz, signal)

    @property
    def code(self) -> int:
        """Channel code of the compiled loop (1 ``u_sv``, 2 ``u_m``)."""
        return CHANNELS[self.channel][1]

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict."""
        d: dict = {"channel": self.channel, "amplitude": self.amplitude,
                   "frequency": self.frequency}
        if self.signal is not None:
            d["signal"] = self.signal.to_dict()
        return d


def injection_from_table(data: object, source: str) -> Injection:
    """The ``[injection]`` table of a scenario file as an :class:`Injection`.

    Parameters
    ----------
    data : object
        The TOML table: ``channel``, ``amplitude`` [A or V], ``frequency`` [Hz].
    source : str
        Origin for messages (file path).

    Returns
    -------
    Injection
    """
    data = check_table(data, source, "[injection]", _KEYS, "injection.{}")
    missing = [k for k in _KEYS[:3] if k not in data]
    if missing:
        raise ParameterError(f"{source}: [injection] needs {', '.join(missing)} (channel, "
                             "amplitude [A or V], frequency [Hz])")
    if "signal" in data:
        from .excitation import excitation_from_dict
        data = {**data, "signal": excitation_from_dict(data["signal"], source)}
    return Injection(**data)


def pack_injection(injection: Injection | None, n: int, dt: float) -> np.ndarray:
    """The injected samples ``d_k = A sin(2 pi f k dt)`` [A or V], read-only; with a
    broadband ``signal``, ``A`` times its period repeated.

    Parameters
    ----------
    injection : Injection or None
        The scenario's injection.
    n : int
        Number of samples.
    dt : float
        Sample period [s].

    Returns
    -------
    ndarray, shape (n,) or (1,)
        :data:`NO_INJECTION` without one.
    """
    if injection is None:
        return NO_INJECTION
    if injection.signal is not None:
        sig = injection.signal
        if abs(sig.sample_rate * dt - 1.0) > 1e-12:
            raise ParameterError(f"injection.signal.sample_rate = {sig.sample_rate:g} Hz is "
                                 f"not the loop rate {1.0 / dt:g} Hz; allowed {1.0 / dt:g} Hz")
        reps = -(-n // sig.samples)
        d = injection.amplitude * np.tile(sig.period(), reps)[:n]
        d.setflags(write=False)
        return d
    k = np.arange(n)
    d = injection.amplitude * np.sin(2.0 * np.pi * injection.frequency * dt * k)
    d.setflags(write=False)
    return d
