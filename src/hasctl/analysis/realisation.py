"""Checks of a broken loop's state-space realisation before its margins are trusted.

Margins are read off the loop's frequency response ``L(jw)``; a mode that the
loop cannot see or cannot move (uncontrollable from the broken input or
unobservable in ``L`` - a pole-zero cancellation, a non-minimal realisation)
is invisible there. :func:`realisation_check` finds

- the *fixed modes*: open-loop eigenvalues that closing this loop does not move
  (relative shift below ``tol``); the margins say nothing about them;
- *hidden unstable* modes: fixed modes with ``Re >= 0`` - the margins of such a
  loop are meaningless however good they look;
- an *ill-conditioned* closed-loop eigenproblem: the condition number of the
  eigenvector matrix of the (balanced) closed-loop A matrix above ``cond_limit``,
  so that the poles (and the stability verdict) are unreliable.

:func:`hasctl.analysis.margins.loop_margins` runs it on every loop and stores the
result in :attr:`LoopMargins.realisation`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["RealisationCheck", "realisation_check", "FIXED_TOL", "COND_LIMIT"]

FIXED_TOL = 1e-6
"""Relative eigenvalue shift [-] below which a mode counts as not moved by the loop."""
COND_LIMIT = 1e12
"""Eigenvector-matrix condition number [-] above which the closed-loop poles are unreliable
(eigenvalue errors grow like cond x machine epsilon ~ 1e-4 relative)."""


@dataclass(frozen=True)
class RealisationCheck:
    """Result of :func:`realisation_check`.

    Attributes
    ----------
    fixed_modes : tuple of complex
        Open-loop eigenvalues not moved by closing the loop [rad/s].
    hidden_unstable : tuple of complex
        Fixed modes with non-negative real part (within ``tol``) [rad/s].
    eigvec_condition : float
        Condition number of the eigenvector matrix of the balanced closed-loop A [-].
    cond_limit : float
        Threshold used for ``eigvec_condition`` [-].
    """

    fixed_modes: tuple
    hidden_unstable: tuple
    eigvec_condition: float
    cond_limit: float = COND_LIMIT

    @property
    def ill_conditioned(self) -> bool:
        """True if the closed-loop eigenproblem is too ill-conditioned to trust the poles."""
        return not self.eigvec_condition <= self.cond_limit

    @property
    def margins_valid(self) -> bool:
        """True unless a hidden unstable mode or ill-conditioning voids the margins."""
        return not self.hidden_unstable and not self.ill_conditioned

    @property
    def warnings(self) -> tuple:
        """Human-readable reasons why the margins cannot be trusted (empty if they can)."""
        out = []
        if self.hidden_unstable:
            modes = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in self.hidden_unstable)
            out.append(f"hidden unstable mode(s) {modes} rad/s: uncontrollable or unobservable "
                       "through this loop (non-minimal realisation); the margins are meaningless")
        if self.ill_conditioned:
            out.append(f"closed-loop eigenvector matrix has condition number "
                       f"{self.eigvec_condition:.2e} > {self.cond_limit:.0e}: near-defective "
                       "realisation, poles and stability verdict unreliable")
        return tuple(out)

    def to_dict(self) -> dict:
        """JSON-ready summary (eigenvalues as ``[re, im]`` pairs in rad/s)."""
        cond = self.eigvec_condition
        return {"margins_valid": self.margins_valid,
                "n_fixed_modes": len(self.fixed_modes),
                "fixed_modes_rad_s": [[float(z.real), float(z.imag)] for z in self.fixed_modes],
                "hidden_unstable_rad_s": [[float(z.real), float(z.imag)]
                                          for z in self.hidden_unstable],
                "eigvec_condition": float(cond) if np.isfinite(cond) else None,
                "eigvec_condition_infinite": bool(not np.isfinite(cond)),
                "warnings": list(self.warnings)}


def realisation_check(A: ArrayLike, b: ArrayLike, c: ArrayLike, d: float = 0.0, *,
                      tol: float = FIXED_TOL, cond_limit: float = COND_LIMIT) -> RealisationCheck:
    """Check a SISO loop realisation ``L(s) = c (sI - A)^-1 b + d`` (negative feedback).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix [1/s] (any state scaling).
    b : array_like, shape (n,)
        Input vector of the broken loop input.
    c : array_like, shape (n,)
        Output row of ``L``.
    d : float
        Feedthrough of ``L`` [-].
    tol : float
        Relative eigenvalue shift below which a mode is "fixed" [-].
    cond_limit : float
        Condition-number threshold of the closed-loop eigenvector matrix [-].

    Returns
    -------
    RealisationCheck

    Notes
    -----
    The closed loop of ``u = -L`` is ``A_cl = A - b c / (1 + d)``. A mode that is
    uncontrollable from ``b`` or unobservable in ``c`` is an eigenvalue of both
    ``A`` and ``A_cl`` (PBH test), so matching the two spectra finds every hidden
    mode (and modes the loop moves by less than ``tol``). Both matrices are
    balanced (diagonal similarity, :func:`scipy.linalg.matrix_balance`) first:
    the SI-scaled models span many decades.
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    c = np.asarray(c, dtype=float).reshape(-1)
    a_cl = A - np.outer(b, c) / (1.0 + float(d))
    if A.shape[0] == 0:
        return RealisationCheck((), (), 1.0, cond_limit)
    _, (scale, _) = scipy.linalg.matrix_balance(a_cl, permute=False, separate=True)

    def bal(m):
        return m * (1.0 / scale)[:, None] * scale[None, :]

    ol = np.linalg.eigvals(bal(A))
    lam, vec = np.linalg.eig(bal(a_cl))
    with np.errstate(divide="ignore"):
        cond = float(np.linalg.cond(vec))
    fixed = tuple(complex(z) for z in ol
                  if np.min(np.abs(lam - z)) <= tol * max(abs(z), 1.0))
    # marginal (|Re| at rounding level) counts as unstable: a hidden integrator drifts
    hidden = tuple(z for z in fixed if z.real >= -tol * max(abs(z), 1.0))
    return RealisationCheck(fixed, hidden, cond, cond_limit)
