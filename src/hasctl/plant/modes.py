"""Eigen-modes of a linear model (numpy only)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import control
    from numpy.typing import ArrayLike

__all__ = ["Mode", "modes"]


@dataclass(frozen=True)
class Mode:
    """One eigen-mode of a linear model.

    Attributes
    ----------
    pole : complex
        Eigenvalue [rad/s] (the one with non-negative imaginary part of a pair).
    natural_frequency : float
        ``|pole|`` [rad/s].
    damping : float
        ``-Re(pole)/|pole|`` [-]; 1 for real poles in the left half plane; NaN
        for a pole at the origin.
    """

    pole: complex
    natural_frequency: float
    damping: float


def modes(sys: control.StateSpace | ArrayLike, zero_tol: float = 1e-6) -> list[Mode]:
    """Eigen-modes of a state-space model, conjugate pairs listed once, sorted by frequency.

    Parameters
    ----------
    sys : control.StateSpace or array_like
        Model, or its A matrix [1/s].
    zero_tol : float
        Poles with ``|pole|`` below ``zero_tol`` [rad/s] are reported as exactly
        at the origin (rigid-body modes).

    Returns
    -------
    list of Mode
    """
    ev = np.linalg.eigvals(np.asarray(getattr(sys, "A", sys)))
    out = []
    for lam in sorted(ev, key=lambda z: (abs(z), z.imag)):
        if lam.imag < 0:
            continue
        wn = abs(lam)
        if wn < zero_tol:
            out.append(Mode(0j, 0.0, float("nan")))
        else:
            out.append(Mode(complex(lam), float(wn), float(-lam.real / wn)))
    return out
