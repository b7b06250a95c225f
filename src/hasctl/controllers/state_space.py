"""State-space realisations of a controller: minimal, and of a transfer function.

:func:`minimal_realisation` removes the uncontrollable and unobservable states of a
realisation (no slycot needed); :func:`tf_realisation` is the controllable canonical form of
``num(s)/den(s)``. Used by :mod:`hasctl.controllers.lti` (every controller is reduced on
construction) and by :mod:`hasctl.analysis.user_loop`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, shorten

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["minimal_realisation", "tf_realisation", "MINREAL_TOL"]

MINREAL_TOL = 1e-9
"""Relative singular-value threshold [-] below which a direction counts as uncontrollable or
unobservable in :func:`minimal_realisation` (relative to the balanced matrices' norms)."""


def _orth_krylov(A, B, tol):
    """Orthonormal basis of the Krylov space span[B, AB, A^2 B, ...] (block Arnoldi).

    Each new block is orthogonalised twice against the basis and kept where its singular
    values exceed ``tol`` times the scale of ``A`` and ``B``.
    """
    n = A.shape[0]
    scale = max(np.linalg.norm(A, 2), 1e-300)
    bnorm = np.linalg.norm(B, 2)
    if n == 0 or bnorm == 0.0:
        return np.zeros((n, 0))
    u, s, _ = np.linalg.svd(B, full_matrices=False)
    basis = u[:, s > tol * bnorm]
    block = basis
    while basis.shape[1] < n and block.shape[1]:
        w = A @ block / scale
        for _ in range(2):
            w = w - basis @ (basis.T @ w)
        u, s, _ = np.linalg.svd(w, full_matrices=False)
        block = u[:, s > tol] if s.size else np.zeros((n, 0))
        if block.shape[1]:
            basis = np.hstack([basis, block])
    return basis


def minimal_realisation(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike,
                        tol: float = MINREAL_TOL
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Remove the uncontrollable and unobservable states of ``(A, B, C, D)``.

    Parameters
    ----------
    A, B, C, D : array_like
        Realisation, shapes (n, n), (n, m), (p, n), (p, m) (any units; continuous or
        discrete).
    tol : float
        Relative singular-value threshold [-] (:data:`MINREAL_TOL`).

    Returns
    -------
    (A, B, C, D, removed) : ndarray x 4, int
        A minimal realisation with the same transfer function, and how many states were
        removed.

    Notes
    -----
    Orthogonal projections onto the controllable subspace (block Arnoldi on ``(A, B)``)
    and then onto the observable subspace (on ``(A^T, C^T)``), after a diagonal balancing
    of ``A`` (:func:`scipy.linalg.matrix_balance`): the SI-scaled controllers span decades.
    A reduction is kept only if the reduced transfer function equals the given one at test
    points (relative 1e-6); otherwise the given realisation is returned with 0 removed.
    Unlike ``control.minreal`` it needs no slycot.
    """
    import scipy.linalg
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    D = np.asarray(D, dtype=float)
    n = A.shape[0]
    if n == 0:
        return A, B, C, D, 0
    _, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    T = np.diag(sc)
    Ti = np.diag(1.0 / sc)
    Ab, Bb, Cb = Ti @ A @ T, Ti @ B, C @ T
    V = _orth_krylov(Ab, Bb, tol)
    Ab, Bb, Cb = V.T @ Ab @ V, V.T @ Bb, Cb @ V
    W = _orth_krylov(Ab.T, Cb.T, tol)
    Ab, Bb, Cb = W.T @ Ab @ W, W.T @ Bb, Cb @ W
    removed = n - Ab.shape[0]
    if removed == 0 or not _same_response((A, B, C, D), (Ab, Bb, Cb, D)):
        return A, B, C, D, 0
    return Ab, Bb, Cb, D, removed


def _same_response(full, reduced, rtol=1e-6):
    """True if two realisations give the same transfer function at test points.

    The guard against a false reduction: a nearly defective ``A`` (a repeated pole, split
    by rounding) can look rank-deficient to the Krylov test while it is minimal. Test
    points ``rho (0.3 + 1j)`` for ``rho`` each pole magnitude and 1 (off every pole).
    """
    A, B, C, D = full
    rho = np.abs(np.linalg.eigvals(A))
    pts = [r * (0.3 + 1j) for r in np.unique(np.concatenate([rho[rho > 0], [1.0]]))]

    def resp(real, z):
        a, b, c, d = real
        n = a.shape[0]
        return c @ np.linalg.solve(z * np.eye(n) - a, b) + d if n else d
    for z in pts:
        g1, g2 = resp(full, z), resp(reduced, z)
        if not np.all(np.abs(g1 - g2) <= rtol * max(np.max(np.abs(g1)), 1e-300)):
            return False
    return True


def tf_realisation(loop: str, num: ArrayLike, den: ArrayLike, source: str
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Controllable canonical realisation of ``num(s)/den(s)`` (descending powers).

    Parameters
    ----------
    loop : str
        The loop (for messages).
    num, den : array_like
        Coefficients, descending powers of s (or z); the units of the loop's command
        per unit of its input (e.g. [A/m]).
    source : str
        Origin (for messages).

    Returns
    -------
    (A, B, C, D) : ndarray x 4
        The realisation (states in the input's units [m] or [N] times seconds).
    """
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    for key, v in (("num", num), ("den", den)):
        if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)):
            raise ParameterError(f"controllers.{loop}.{key} = {shorten(v.tolist())} must be a "
                                 "non-empty list of finite coefficients (descending powers)")
    num = np.trim_zeros(num, "f")
    den = np.trim_zeros(den, "f")
    if den.size == 0:
        raise ParameterError(f"controllers.{loop}.den is all zeros; allowed: a non-zero "
                             "polynomial (descending powers)")
    if num.size == 0:
        num = np.zeros(1)
    if num.size > den.size:
        raise ParameterError(
            f"controllers.{loop}: improper transfer function (num degree {num.size - 1} > "
            f"den degree {den.size - 1}); allowed: num degree <= den degree")
    num, den = num / den[0], den / den[0]
    n = den.size - 1
    num = np.concatenate([np.zeros(den.size - num.size), num])
    d0 = num[0]
    r = num[1:] - d0 * den[1:]
    A = np.zeros((n, n))
    if n:
        A[0, :] = -den[1:]
        A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    if n:
        B[0, 0] = 1.0
    C = r.reshape(1, n)
    return A, B, C, np.array([[d0]])
