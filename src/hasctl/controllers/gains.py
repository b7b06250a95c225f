"""PID gain sets of the two position loops.

A position loop is a parallel PID with a first-order filtered derivative on
the actuator's own position error ``e = x_ref - x`` [m]::

    C(s) = kp + ki/s + kd s / (1 + s/omega_d)

The SHA controller outputs valve current [A], the EMA controller motor
voltage [V], so the gains carry different units:

========  ==============  ==============
gain      SHA             EMA
========  ==============  ==============
kp        A/m             V/m
ki        A/(m*s)         V/(m*s)
kd        A*s/m           V*s/m
omega_d   rad/s           rad/s
========  ==============  ==============

:data:`HAND_TUNED` is the documented hand-tuned default (``docs/assumptions.md``):
loop crossovers of about 60 rad/s (SHA) and 40 rad/s (EMA) when each actuator
drives the surface alone, integral corners a decade below.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .._toml import read_toml
from ..errors import ParameterError, check_real, shorten, suggest, with_source
from ..fs import display_path

if TYPE_CHECKING:
    import control
    import numpy as np
    from numpy.typing import ArrayLike

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains", "gains_from_dict", "gain_unit",
           "with_file_source", "pid_matrices", "discrete_pid_matrices", "discrete_pid_response",
           "COMMAND_UNITS"]

COMMAND_UNITS = {"sha": "A", "ema": "V"}
"""Command unit of each actuator's controller: valve current [A], motor voltage [V]."""


def gain_unit(actuator: str, term: str, error_unit: str = "m") -> str:
    """Unit of a PID gain: the one table of gain units of the package.

    Parameters
    ----------
    actuator : {"sha", "ema"}
        Whose controller (command in A or V).
    term : {"kp", "ki", "kd", "omega_d"}
        Which gain.
    error_unit : str
        Unit of the controller's error: ``"m"`` for the position loops ([m]), ``"N"``
        for the force loops ([N]).

    Returns
    -------
    str
        E.g. ``"A/m"``, ``"V/(m*s)"``, ``"A*s/N"``, ``"rad/s"``.
    """
    u = COMMAND_UNITS[actuator]
    return {"kp": f"{u}/{error_unit}", "ki": f"{u}/({error_unit}*s)",
            "kd": f"{u}*s/{error_unit}", "omega_d": "rad/s"}[term]


_UNITS = {a: {t: gain_unit(a, t) for t in ("kp", "ki", "kd", "omega_d")} for a in COMMAND_UNITS}
_SIGNALS = {"sha": ("e_s", "c_sv"), "ema": ("e_m", "c_m")}


@dataclass(frozen=True)
class PIDGains:
    """Gains of one parallel PID with filtered derivative.

    Attributes
    ----------
    kp : float
        Proportional gain [A/m for the SHA, V/m for the EMA], >= 0.
    ki : float
        Integral gain [A/(m s) or V/(m s)], >= 0.
    kd : float
        Derivative gain [A s/m or V s/m], >= 0.
    omega_d : float
        Derivative filter corner [rad/s], > 0.
    actuator : {"sha", "ema"}
        Which loop the gains belong to (sets the units in messages).
    """

    kp: float
    ki: float
    kd: float
    omega_d: float = 1000.0
    actuator: str = "sha"

    def __post_init__(self):
        if self.actuator not in _UNITS:
            raise ParameterError(
                f"PIDGains.actuator = {shorten(self.actuator)} is not allowed; allowed: 'sha', "
                "'ema'")
        u = _UNITS[self.actuator]
        for name in ("kp", "ki", "kd"):
            object.__setattr__(self, name, check_real(
                f"gains.{self.actuator}.{name}", getattr(self, name), u[name], low=0.0,
                low_open=False))
        object.__setattr__(self, "omega_d", check_real(
            f"gains.{self.actuator}.omega_d", self.omega_d, "rad/s", low=0.0))

    def tf(self) -> control.TransferFunction:
        """The controller as a ``control.TransferFunction`` (error [m] -> command [A or V]).

        ``C(s) = kp + ki/s + kd s / (1 + s/omega_d)`` (module docstring).
        """
        import control
        s = control.tf("s")
        return self.kp + self.ki / s + self.kd * s / (1 + s / self.omega_d)

    def ss(self, name: str | None = None) -> control.StateSpace:
        """The controller as a 2-state ``control.StateSpace`` (error [m] -> command [A or V]).

        Parameters
        ----------
        name : str, optional
            System name (default ``"pid_<actuator>"``).

        Returns
        -------
        control.StateSpace
            Input ``e_s`` (or ``e_m``) [m], output ``c_sv`` [A] (or ``c_m`` [V]);
            states: the integral of the error [m s] and the derivative filter state.

        Notes
        -----
        ``C(s) = kp + ki/s + kd s/(1+s/wd) = (kp + kd wd) + ki/s - kd wd^2/(s + wd)``.
        """
        import control
        e, c = _SIGNALS[self.actuator]
        A, B, C, D = pid_matrices(self.kp, self.ki, self.kd, self.omega_d)
        return control.ss(A, B, C, D, inputs=[e], outputs=[c],
                          states=[f"int_{e}", f"der_{e}"], name=name or f"pid_{self.actuator}")

    def freqresp(self, w: ArrayLike) -> np.ndarray:
        """``C(j w)`` [A/m or V/m] at frequencies ``w`` [rad/s] (> 0), from the formula.

        Parameters
        ----------
        w : array_like
            Frequencies [rad/s].

        Returns
        -------
        ndarray of complex
        """
        import numpy as np
        s = 1j * np.asarray(w, dtype=float)
        return self.kp + self.ki / s + self.kd * s / (1.0 + s / self.omega_d)

    def to_dict(self) -> dict:
        """Return ``{"kp", "ki", "kd", "omega_d"}`` (units in the module docstring)."""
        return {"kp": self.kp, "ki": self.ki, "kd": self.kd, "omega_d": self.omega_d}


def _sha_default():
    return PIDGains(80.0, 480.0, 0.05, 1000.0, "sha")


def _ema_default():
    return PIDGains(7000.0, 28000.0, 2.0, 1000.0, "ema")


@dataclass(frozen=True)
class GainSet:
    """The PID gains of both position loops.

    Attributes
    ----------
    sha : PIDGains
        SHA loop (error [m] -> valve current [A]).
    ema : PIDGains
        EMA loop (error [m] -> motor voltage [V]).
    name : str
        Label used in reports.
    source : str
        Where the gains come from (hand tuning, a PSO run and its command).
    """

    sha: PIDGains = field(default_factory=_sha_default)
    ema: PIDGains = field(default_factory=_ema_default)
    name: str = "custom"
    source: str = ""

    def __post_init__(self):
        for key in ("sha", "ema"):
            g = getattr(self, key)
            if not isinstance(g, PIDGains) or g.actuator != key:
                raise ParameterError(f"GainSet.{key} must be PIDGains(actuator={shorten(key)})")

    def to_dict(self) -> dict:
        """Return ``{"sha": {...}, "ema": {...}, "name": ..., "source": ...}``."""
        return {"sha": self.sha.to_dict(), "ema": self.ema.to_dict(), "name": self.name,
                "source": self.source}


def pid_matrices(kp: float, ki: float, kd: float, omega_d: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """State-space matrices of ``C(s) = kp + ki/s + kd s/(1 + s/omega_d)`` (one home of C(s)).

    Parameters
    ----------
    kp, ki, kd : float
        Gains [u/e], [u/(e s)], [u s/e] in the units of the error e and output u
        (position loops: e [m], u [A] or [V]; force loops: e [N]).
    omega_d : float
        Derivative-filter corner [rad/s].

    Returns
    -------
    A, B, C, D : ndarray
        ``(2, 2), (2, 1), (1, 2), (1, 1)``; states: the integral of the error and the
        derivative filter state. ``C(s) = (kp + kd wd) + ki/s - kd wd^2/(s + wd)``.
    """
    import numpy as np
    wd = omega_d
    return (np.array([[0.0, 0.0], [0.0, -wd]]), np.array([[1.0], [1.0]]),
            np.array([[ki, -kd * wd * wd]]), np.array([[kp + kd * wd]]))


def discrete_pid_matrices(kp: float, ki: float, kd: float, omega_d: float, dt: float, *,
                          gained_integral: bool = False
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Discrete state-space matrices of the PID exactly as the compiled kernel runs it.

    ``u_k = kp e_k + I_k + kd d_k`` with ``d_k = a d_{k-1} + b (e_k - e_{k-1})`` (Tustin
    filter of ``omega_d s/(s + omega_d)``) and ``I_{k+1} = I_k + ki dt e_k`` (forward Euler,
    after the output), :mod:`hasctl.controllers.kernels.pid`; no limit active. As a transfer
    function ``C(z) = kp + ki dt/(z - 1) + kd b (z - 1)/(z - a)``.

    Parameters
    ----------
    kp, ki, kd : float
        Gains [u/e], [u/(e s)], [u s/e] (as :func:`pid_matrices`).
    omega_d : float
        Derivative-filter corner [rad/s].
    dt : float
        Sample period [s].
    gained_integral : bool
        The kernel's own realisation instead: states ``I_k = ki S_k`` [u] (the integral
        term with its gain, as the kernel stores it), ``d_{k-1}``, ``e_{k-1}`` (the same
        transfer function; the discrete margins' closed-loop poles use it).

    Returns
    -------
    A, B, C, D : ndarray
        ``(3, 3), (3, 1), (1, 3), (1, 1)``; states ``S_k = dt sum_{i<k} e_i`` [e s] (the
        integral without its gain, so that two PIDs driven by one error share it),
        ``e_{k-1}`` and ``d_{k-1}`` [e/s]: ``z_{k+1} = A z_k + B e_k``,
        ``u_k = C z_k + D e_k``.
    """
    import numpy as np

    from .kernels.pid import tustin_coefficients
    a, b = tustin_coefficients(omega_d, dt)
    if gained_integral:
        return (np.array([[1.0, 0.0, 0.0], [0.0, a, -b], [0.0, 0.0, 0.0]]),
                np.array([[ki * dt], [b], [1.0]]),
                np.array([[1.0, kd * a, -kd * b]]), np.array([[kp + kd * b]]))
    return (np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, -b, a]]),
            np.array([[dt], [1.0], [b]]),
            np.array([[ki, -kd * b, kd * a]]), np.array([[kp + kd * b]]))


def discrete_pid_response(kp: float, ki: float, kd: float, omega_d: float, dt: float,
                          w: ArrayLike) -> np.ndarray:
    """``C(e^{j w dt})`` of the PID as the kernel runs it (:func:`discrete_pid_matrices`).

    ``C(z) = kp + ki dt/(z - 1) + kd b (z - 1)/(z - a)`` with the Tustin coefficients
    ``(a, b)`` of :func:`~hasctl.controllers.kernels.pid.tustin_coefficients`.

    Parameters
    ----------
    kp, ki, kd : float
        Gains [u/e], [u/(e s)], [u s/e].
    omega_d : float
        Derivative-filter corner [rad/s].
    dt : float
        Sample period [s].
    w : array_like
        Frequencies [rad/s].

    Returns
    -------
    ndarray of complex
        [u/e].
    """
    import numpy as np

    from .kernels.pid import tustin_coefficients
    a, b = tustin_coefficients(omega_d, dt)
    z = np.exp(1j * np.asarray(w, dtype=float) * dt)
    return kp + ki * dt / (z - 1.0) + kd * b * (z - 1.0) / (z - a)


HAND_TUNED = GainSet(name="hand-tuned",
                     source="hand tuning on the linear model, docs/assumptions.md")
"""Hand-tuned default gains (until a PSO-tuned set replaces them as the default)."""


def gains_from_dict(data: dict, base: GainSet = HAND_TUNED, source: str = "gains") -> GainSet:
    """Build a gain set from ``{"sha": {"kp": ...}, "ema": {...}}`` overriding ``base``.

    Parameters
    ----------
    data : dict
        Sections ``sha`` and ``ema`` with keys ``kp, ki, kd, omega_d`` (SHA in
        [A/m], [A/(m s)], [A s/m]; EMA in [V/m], [V/(m s)], [V s/m]; omega_d
        [rad/s]); optional top-level ``name`` and ``source`` strings and a
        ``tuning`` metadata table (written by
        :func:`hasctl.tuning.store.write_tuned_gains`, ignored here).
    base : GainSet
        Values kept where ``data`` is silent.
    source : str
        Origin (a file path) used in error messages and as provenance.

    Returns
    -------
    GainSet
        Named truthfully: the ``name`` given in ``data``, else the base's name when no
        gain changed, else ``"<base name> with <gains> from <source>"``; ``source`` the
        one given in ``data``, else the origin when any gain came from it.

    Raises
    ------
    ParameterError
        Unknown keys (with the close match), wrong types, invalid values.
    """
    allowed_top = ("sha", "ema", "name", "source", "tuning")
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: gains must be a table with [sha] and/or [ema], not "
                             f"{type(data).__name__} {shorten(data)}")
    out = {}
    changed = []
    for key, val in data.items():
        if key not in allowed_top:
            raise ParameterError(f"{source}: unknown key '{key}'{suggest(key, allowed_top)}; "
                                 f"allowed: {', '.join(allowed_top)}")
        if key == "tuning":
            # metadata of a PSO-tuned file (hasctl.tuning.store checks it); no gains in it
            if not isinstance(val, dict):
                raise ParameterError(f"{source}: [tuning] must be a table, "
                                     f"got {type(val).__name__}")
            continue
        if key in ("name", "source"):
            if not isinstance(val, str):
                raise ParameterError(f"{source}: '{key}' must be a string")
            out[key] = val
            continue
        if not isinstance(val, dict):
            raise ParameterError(f"{source}: [{key}] must be a table, got {type(val).__name__}")
        names = ("kp", "ki", "kd", "omega_d")
        for k in val:
            if k not in names:
                raise ParameterError(f"{source}: unknown gain {key}.{k}{suggest(k, names)}; "
                                     f"allowed: {', '.join(names)}")
        changed += [f"{key}.{k}" for k in val]
        out[key] = dataclasses.replace(getattr(base, key), **val)
    if "source" not in out and changed:
        out["source"] = source
    if "name" not in out and changed:
        out["name"] = f"{base.name} with {', '.join(changed)} from {source}"
    return dataclasses.replace(base, **out)  # type: ignore[arg-type]  # per-field types checked above


def with_file_source(gains: GainSet, path: str | Path) -> GainSet:
    """The gains with a file as their ``source`` (and how it was made, in parentheses).

    Parameters
    ----------
    gains : GainSet
        Gains read from ``path`` (values in [A/m], [V/m], ...).
    path : str or pathlib.Path
        The file.

    Returns
    -------
    GainSet
    """
    where = display_path(path)
    made = f" ({gains.source})" if gains.source and gains.source != where else ""
    return dataclasses.replace(gains, source=f"{where}{made}")


def load_gains(path: str | Path, base: GainSet = HAND_TUNED) -> GainSet:
    """Read a gain set from TOML (sections ``[sha]`` and ``[ema]``).

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file.
    base : GainSet
        Defaults for missing values.

    Returns
    -------
    GainSet
    """
    p = Path(path)
    data = read_toml(p, "gain", "is empty; expected [sha] and/or [ema] "
                                "(an empty or truncated file is rejected)")
    try:
        return with_file_source(gains_from_dict(data, base=base, source=display_path(p)), p)
    except ParameterError as exc:
        raise with_source(exc, p) from None
