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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_real, shorten, suggest

__all__ = ["Injection", "CHANNELS", "injection_from_table", "pack_injection", "NO_INJECTION"]

CHANNELS = {"u_sv": ("A", 1), "u_m": ("V", 2)}
"""Channel -> (unit of the amplitude, code in the compiled loop)."""

NO_INJECTION = np.zeros(1)
"""The packed injection of a run without one (never read)."""
NO_INJECTION.setflags(write=False)

_KEYS = ("channel", "amplitude", "frequency")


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
        ``f`` [Hz] (> 0; the scenario checks ``f`` below its Nyquist frequency).
    """

    channel: str
    amplitude: float
    frequency: float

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

    @property
    def code(self) -> int:
        """Channel code of the compiled loop (1 ``u_sv``, 2 ``u_m``)."""
        return CHANNELS[self.channel][1]

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict."""
        return {"channel": self.channel, "amplitude": self.amplitude,
                "frequency": self.frequency}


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
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: [injection] must be a table, not "
                             f"{type(data).__name__} {shorten(data)}")
    for k in data:
        if k not in _KEYS:
            raise ParameterError(f"{source}: unknown key injection.{k}{suggest(k, _KEYS)}; "
                                 f"allowed: {', '.join(_KEYS)}")
    missing = [k for k in _KEYS if k not in data]
    if missing:
        raise ParameterError(f"{source}: [injection] needs {', '.join(missing)} (channel, "
                             "amplitude [A or V], frequency [Hz])")
    return Injection(**data)


def pack_injection(injection: Injection | None, n: int, dt: float) -> np.ndarray:
    """The injected samples ``d_k = A sin(2 pi f k dt)`` [A or V], read-only.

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
    k = np.arange(n)
    d = injection.amplitude * np.sin(2.0 * np.pi * injection.frequency * dt * k)
    d.setflags(write=False)
    return d
