"""Margins of a loop transfer you built yourself, with a minimal-realisation check.

:func:`loop_transfer_margins` takes any continuous SISO python-control LTI object
``L(s)`` (``control.StateSpace`` or ``control.TransferFunction``: e.g. ``C * P`` of your
controller and a plant from :meth:`hasctl.plant.Plant.linear`, or a
``control.interconnect`` of your own) - no internal signal names needed. Before the
margins are read off ``L(jw)`` the realisation is reduced to a minimal one
(:func:`hasctl.controllers.lti.minimal_realisation`): a pole-zero cancellation leaves
``L(jw)`` unchanged but hides a mode from it (a hidden unstable mode would make any
margin meaningless), so a non-minimal ``L`` is minimised, reported in
``removed_states`` and with a :class:`~hasctl.errors.HasctlWarning`, and the hidden
modes are listed (``hidden_modes``; :attr:`margins_valid` is False if one is not
strictly stable). The margins come from
:func:`hasctl.analysis.margins.margins_from_response`, cross-checked by python-control's
``stability_margins`` (:func:`hasctl.analysis.margins.python_control_margins`) on the
minimal realisation.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import control
import numpy as np

from ..controllers.lti import minimal_realisation
from ..errors import HasctlWarning, ParameterError
from .margins import LoopMargins, margins_from_response, python_control_margins

__all__ = ["UserLoopMargins", "loop_transfer_margins"]


@dataclass(frozen=True)
class UserLoopMargins:
    """Result of :func:`loop_transfer_margins`.

    Attributes
    ----------
    margins : LoopMargins
        Margins of the minimal realisation (``stable``: closing ``u = -L``).
    python_control : dict
        python-control's ``stability_margins`` on the same loop
        (:func:`hasctl.analysis.margins.python_control_margins`).
    order : int
        States of the given realisation.
    removed_states : int
        States removed (uncontrollable or unobservable); 0 for a minimal ``L``.
    hidden_modes : tuple of complex
        Eigenvalues of ``A`` not in the minimal realisation [rad/s].
    """

    margins: LoopMargins
    python_control: dict
    order: int
    removed_states: int
    hidden_modes: tuple

    @property
    def minimal(self) -> bool:
        """True when the given realisation was already minimal."""
        return self.removed_states == 0

    @property
    def margins_valid(self) -> bool:
        """False when a hidden mode is not strictly stable (the margins say nothing then)."""
        return all(z.real < -1e-9 * max(1.0, abs(z)) for z in self.hidden_modes)


def _hidden(full, reduced, tol=1e-6):
    left = list(reduced)
    out = []
    for z in full:
        if left:
            k = int(np.argmin([abs(z - q) for q in left]))
            if abs(z - left[k]) <= tol * max(1.0, abs(z)):
                left.pop(k)
                continue
        out.append(complex(z))
    return tuple(out)


def loop_transfer_margins(L: control.StateSpace | control.TransferFunction, *, name: str = "loop",
                          quick: bool = False) -> UserLoopMargins:
    """Margins of a user's SISO loop transfer ``L(s)`` (negative feedback, ``S = 1/(1+L)``).

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        Continuous, one input and one output, dimensionless (e.g. [A/m] x [m/A]).
    name : str
        Label.
    quick : bool
        Coarser frequency grid.

    Returns
    -------
    UserLoopMargins

    Raises
    ------
    ParameterError
        Not a continuous SISO LTI object, or non-finite entries.
    """
    if not isinstance(L, (control.StateSpace, control.TransferFunction)):
        raise ParameterError(f"L must be a control.StateSpace or TransferFunction, got "
                             f"{type(L).__name__}")
    if L.ninputs != 1 or L.noutputs != 1 or not L.isctime(strict=False) or L.isdtime(
            strict=True):
        raise ParameterError(f"L has {L.ninputs} input(s), {L.noutputs} output(s), dt = "
                             f"{L.dt}; allowed: a continuous SISO loop transfer")
    sys = control.ss(L) if isinstance(L, control.TransferFunction) else L
    A, B, C, D = (np.asarray(getattr(sys, k), dtype=float) for k in "ABCD")
    if not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise ParameterError(f"L ({name}) has a non-finite entry; allowed: finite numbers")
    Am, Bm, Cm, Dm, removed = minimal_realisation(A, B, C, D)
    hidden = _hidden(np.linalg.eigvals(A), np.linalg.eigvals(Am)) if removed else ()
    if removed:
        modes = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in hidden)
        warnings.warn(f"loop {name}: non-minimal realisation, {removed} of {A.shape[0]} states "
                      f"removed (hidden modes {modes} rad/s: pole-zero cancellation); margins "
                      "of the minimal realisation", HasctlWarning, stacklevel=2)
    n = Am.shape[0]
    eye = np.eye(n)
    d = float(Dm[0, 0])

    def lfun(w):
        w = np.atleast_1d(np.asarray(w, dtype=float))
        return np.array([(Cm @ np.linalg.solve(1j * x * eye - Am, Bm))[0, 0] + d
                         for x in w])

    poles = np.linalg.eigvals(Am - Bm @ Cm / (1.0 + d)) if n else np.zeros(0, complex)
    m = margins_from_response(lfun, name=name, quick=quick, poles=poles)
    minimal = control.ss(Am, Bm, Cm, Dm, outputs=["L"])
    return UserLoopMargins(m, python_control_margins(minimal, 0), A.shape[0], removed, hidden)
