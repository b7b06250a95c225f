"""State space to transfer function, independent of slycot and of SI scaling.

With slycot installed, python-control 0.10.2's ``control.tf(sys)`` of the
SI-scaled SHA model silently returns a zero transfer function (docs/model.md,
section 'Numerical pitfalls', pitfall 1). :func:`ss_to_tf` avoids slycot altogether:
it balances the state
scaling (``scipy.linalg.matrix_balance``), rescales time so that the poles are
of order one, converts with the characteristic polynomials (``numpy.poly``) and scales the
coefficients back. The result is the same whether or not slycot is present.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, shorten, suggest

if TYPE_CHECKING:
    import control
    from numpy.typing import ArrayLike

__all__ = ["ss_to_tf", "tf_coefficients"]

# numerator coefficients below this fraction of the largest one, in the
# time-scaled realisation where all coefficients are O(1), are rounding noise
_REL_ZERO = 1e-10


def tf_coefficients(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: float = 0.0
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and monic denominator of a SISO realisation, highest power first.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, 1)
    C : array_like, shape (1, n)
    D : float

    Returns
    -------
    num, den : ndarray
        Polynomial coefficients in s ([output/input] times [s^k]).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    C = np.asarray(C, dtype=float).reshape(1, -1)
    D = float(np.asarray(D).reshape(()))
    n = A.shape[0]
    ev = np.linalg.eigvals(A)
    nz = np.abs(ev[np.abs(ev) > 1e-12 * max(1.0, np.max(np.abs(ev)))])
    w0 = float(np.exp(np.mean(np.log(nz)))) if nz.size else 1.0
    import scipy.linalg
    _, (scale, _perm) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    T = np.diag(scale)
    Ti = np.diag(1.0 / scale)
    Ab = Ti @ A @ T / w0
    Bb = Ti @ B / w0
    Cb = C @ T
    # normalise input and output gains so the numerator is O(1) too
    bn = np.linalg.norm(Bb) or 1.0
    cn = np.linalg.norm(Cb) or 1.0
    num, den = _ss2tf(Ab, Bb / bn, Cb / cn, D / (bn * cn))
    num = np.atleast_1d(np.squeeze(num)) * (bn * cn)
    den = np.atleast_1d(np.squeeze(den))
    # In the time-scaled realisation every genuine coefficient is O(1e-3..1e3);
    # anything below _REL_ZERO of the largest is rounding noise (e.g. the
    # constant term of a rigid-body pole at the origin): set it to zero and
    # strip leading zeros of the numerator.
    big = np.max(np.abs(num)) if num.size else 0.0
    num = np.where(np.abs(num) <= _REL_ZERO * big, 0.0, num)
    den = np.where(np.abs(den) <= _REL_ZERO * np.max(np.abs(den)), 0.0, den)
    k = 0
    while k < num.size - 1 and num[k] == 0.0:
        k += 1
    num = num[k:]
    # back to physical time: coefficient of s^j is c_j / w0^j
    pn = np.arange(num.size - 1, -1, -1)
    pd = np.arange(n, -1, -1)
    num = num / w0 ** pn
    den = den / w0 ** pd
    lead = den[0]
    if big == 0.0:
        num = np.array([0.0])
    return num / lead, den / lead


def _ss2tf(A, B, C, d):
    """Polynomials of a SISO realisation: ``den = det(sI - A)``, ``num = det(sI - A + B C) +
    (d - 1) den`` (the same arithmetic as ``scipy.signal.ss2tf``, without importing it)."""
    den = np.poly(A)
    num = np.poly(A - B @ C) + (d - 1.0) * den
    return num, den


def ss_to_tf(sys: control.StateSpace, input: str | int = 0, output: str | int = 0
            ) -> control.TransferFunction:
    """SISO transfer function of one input-output channel of a state-space model.

    Parameters
    ----------
    sys : control.StateSpace
        Model (continuous time).
    input, output : str or int
        Signal name or index.

    Returns
    -------
    control.TransferFunction
        With the channel's input and output names; coefficients in the model's
        units, e.g. [m/A] times [s^k] for u_sv -> x_s.

    Raises
    ------
    ParameterError
        If a signal name is unknown.
    """
    import control
    i = _index(sys.input_labels, input, "input")
    o = _index(sys.output_labels, output, "output")
    num, den = tf_coefficients(sys.A, sys.B[:, [i]], sys.C[[o], :], sys.D[o, i])
    return control.tf(num, den, inputs=[sys.input_labels[i]],
                      outputs=[sys.output_labels[o]])


def _index(labels, key, kind) -> int:
    if isinstance(key, (int, np.integer)):
        if not 0 <= key < len(labels):
            raise ParameterError(f"{kind} index {key} out of range; allowed 0..{len(labels) - 1}")
        return int(key)
    if key not in labels:
        raise ParameterError(
            f"unknown {kind} signal {shorten(key)}{suggest(str(key), labels)}; "
            f"allowed: {', '.join(labels)}")
    return list(labels).index(key)
