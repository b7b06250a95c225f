"""Exact discretisation of the linear plant between controller samples (numpy only).

With the linear valve law the plant of :mod:`hasctl.plant.rhs` is linear,

    dx/dt = A x + b_sv x_sv + b_m u_m + b_F F_air(t),

with the spool position ``x_sv = sat(k_sv sat(u_sv))`` and the motor voltage
``u_m = sat(u_m)`` held over a sample (zero-order hold: the saturations act on the
held commands, so they are exact here) and ``F_air`` piecewise linear in time.
Over a sample without a load breakpoint inside, ``F(t_k + s) = F_k + dF s / dt``
with ``dF = F_{k+1} - F_k`` (first-order hold, exact). With the augmented state
``z = [x (8), x_sv, u_m, F, dF]`` and the generator (Van Loan; Franklin, Powell,
Workman, *Digital Control of Dynamic Systems*, 3rd ed., section 6.3)

         x    x_sv, u_m   F     dF
    M = [A    B_u         b_F   0   ]
        [0    0           0     0   ]
        [0    0           0     1/dt]
        [0    0           0     0   ]

``z(t_k + s) = exp(M s) z(t_k)``; the engine applies ``x_{k+1} = D^T z_k`` with ``D``
the first eight columns of ``exp(M dt)^T`` (:func:`discretise`). Two more pieces
make the hybrid parts exact:

- *load breakpoints inside a sample* (an edge of the trapezoid off the sample grid):
  the slope change ``ds`` at ``t_b`` adds ``ds (g(tau) - tau Gamma_F1)`` to
  ``x_{k+1}``, ``tau = t_{k+1} - t_b``, ``g`` the response to a unit ramp
  (:func:`breakpoint_corrections`);
- *the motor-current limiter* (``d i_m/dt = 0`` while ``|i_m| = i_max`` and the free
  derivative pushes outward): a second generator ``M_L`` (row of ``i_m`` zero) and
  ``D_L``; the engine locates engage and release instants inside a sample on the
  exact trajectory (Taylor series of ``exp(M s) z``).

The exponential is computed without scipy: an exact power-of-two balancing (no
rounding error), then scaling and squaring of a degree-18 Taylor polynomial with
``||M dt / 2^s||_1 <= 1/4`` (truncation < 1e-28 relative). The matrix entries span
1e-22 to 1e10 unbalanced; ``scipy.linalg.expm`` without balancing loses ~1e-9 on
some of them (docs/model.md, section 'Sampled-data loop').
"""

from __future__ import annotations

import dataclasses
import functools
from typing import TYPE_CHECKING

import numpy as np

from ..plant.layout import IX_IM, N_STATES
from ..plant.linear import plant_matrices

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["N_Z", "Z_XSV", "Z_UM", "Z_F", "Z_DF", "plant_matrices", "expm_balanced",
           "Discretisation", "discretise", "load_kinks", "breakpoint_samples"]

N_Z = N_STATES + 4
"""Length of the augmented state ``[x (8), x_sv, u_m, F_k, dF]``."""
Z_XSV, Z_UM, Z_F, Z_DF = range(N_STATES, N_Z)


def _balance(M, sweeps: int = 60):
    """Diagonal scaling ``d`` (powers of two, so exact) with ``diag(d)^-1 M diag(d)``
    balanced in the off-diagonal row and column 1-norms (Parlett-Reinsch)."""
    n = M.shape[0]
    d = np.ones(n)
    Mb = np.array(M, dtype=float)
    for _ in range(sweeps):
        changed = False
        for i in range(n):
            c = np.sum(np.abs(Mb[:, i])) - abs(Mb[i, i])
            r = np.sum(np.abs(Mb[i, :])) - abs(Mb[i, i])
            if c == 0.0 or r == 0.0:
                continue
            f = 2.0 ** np.round(0.5 * np.log2(r / c))
            if f != 1.0:
                changed = True
                d[i] *= f
                Mb[:, i] *= f
                Mb[i, :] /= f
        if not changed:
            break
    return Mb, d


def expm_balanced(M: ArrayLike) -> np.ndarray:
    """``exp(M)``: power-of-two balancing, scaling and squaring of a degree-18 Taylor
    polynomial (numpy only).

    Parameters
    ----------
    M : array_like, shape (n, n)
        Generator times the time step [-].

    Returns
    -------
    ndarray, shape (n, n)
    """
    Mb, d = _balance(M)
    nrm = float(np.max(np.sum(np.abs(Mb), axis=0)))
    s = max(0, int(np.ceil(np.log2(nrm / 0.25)))) if nrm > 0.0 else 0
    X = Mb / 2.0 ** s
    n = Mb.shape[0]
    E = np.eye(n)
    T = np.eye(n)
    for q in range(1, 19):
        T = T @ X / q
        E = E + T
    for _ in range(s):
        E = E @ E
    return (d[:, None] * E) / d[None, :]


def _generator(A, B, dt, clamp_current=False):
    """The augmented generator ``M`` (per second) of the module docstring."""
    M = np.zeros((N_Z, N_Z))
    M[:8, :8] = A
    M[:8, Z_XSV] = B[:, 0]
    M[:8, Z_UM] = B[:, 1]
    M[:8, Z_F] = B[:, 2]
    M[Z_F, Z_DF] = 1.0 / dt
    if clamp_current:
        M[IX_IM, :] = 0.0
    return M


def load_kinks(lp: ArrayLike) -> list[tuple[float, float]]:
    """``[(t_b [s], slope change [N/s])]`` of the trapezoidal load (empty without load).

    Parameters
    ----------
    lp : array_like
        ``[start [s], rise [s], hold [s], fall [s], amplitude [N]]``
        (:meth:`~hasctl.simulation.scenarios.JerkLoad.as_array`).
    """
    t0, rise, hold, fall, amp = (float(v) for v in np.asarray(lp, dtype=float))
    if amp == 0.0:
        return []
    return [(t0, amp / rise), (t0 + rise, -amp / rise), (t0 + rise + hold, -amp / fall),
            (t0 + rise + hold + fall, amp / fall)]


def breakpoint_samples(lp: ArrayLike, dt: float, n: int, rel_tol: float = 1e-9) -> np.ndarray:
    """Sample indices ``k`` whose open interval ``(k dt, (k+1) dt)`` holds a load breakpoint.

    A breakpoint within ``rel_tol * dt`` of a sample instant counts as on it (the
    first-order hold is then exact to that distance times the slope change).

    Parameters
    ----------
    lp : array_like
        Load parameters (:func:`load_kinks`).
    dt : float
        Sample period [s].
    n : int
        Number of samples.
    rel_tol : float
        Tolerance relative to ``dt`` [-].

    Returns
    -------
    ndarray of int64
        Sorted indices, terminated by the sentinel ``n``.
    """
    ks = set()
    for tb, _ds in load_kinks(lp):
        k = int(np.floor(tb / dt))
        for kk in (k - 1, k, k + 1):
            if 0 <= kk < n and kk * dt + rel_tol * dt < tb < (kk + 1) * dt - rel_tol * dt:
                ks.add(kk)
    return np.array(sorted(ks) + [n], dtype=np.int64)


def _ramp_response(A, b, tau):
    """``g(tau) = int_0^tau exp(A (tau - u)) b u du``: the state's response to a unit ramp."""
    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n] = A
    M[:n, n] = b
    M[n, n + 1] = 1.0
    return expm_balanced(M * tau)[:n, n + 1]


@dataclasses.dataclass(frozen=True, eq=False)
class Discretisation:
    """Everything the exact plant step of one run needs (:func:`discretise`).

    Attributes
    ----------
    D : ndarray, shape (12, 8)
        ``x_{k+1}[i] = sum_j D[j, i] z_k[j]`` (free motor current).
    DL : ndarray, shape (12, 8)
        The same with the motor current held at its limit.
    M, ML : ndarray, shape (12, 12)
        The generators [1/s] (free, current held): the exact trajectory inside a
        sample is ``exp(M s) z``.
    kbad : ndarray of int64
        Samples with a load breakpoint inside, terminated by ``n``.
    corr : ndarray, shape (len(kbad) - 1 or 1, 8)
        The kink correction added to ``x_{k+1}`` in those samples [SI].
    """

    D: np.ndarray
    DL: np.ndarray
    M: np.ndarray
    ML: np.ndarray
    kbad: np.ndarray
    corr: np.ndarray


@functools.lru_cache(maxsize=128)
def _cached(pbytes: bytes, dt: float, lpbytes: bytes, n: int) -> Discretisation:
    p = np.frombuffer(pbytes)
    lp = np.frombuffer(lpbytes)
    A, B = plant_matrices(p)
    M = _generator(A, B, dt)
    ML = _generator(A, B, dt, clamp_current=True)
    E = expm_balanced(M * dt)
    EL = expm_balanced(ML * dt)
    D = np.ascontiguousarray(E[:8, :].T)
    DL = np.ascontiguousarray(EL[:8, :].T)
    kbad = breakpoint_samples(lp, dt, n)
    corr = np.zeros((max(len(kbad) - 1, 1), 8))
    for t_b, ds in load_kinks(lp):
        for i, k in enumerate(kbad[:-1]):
            if k * dt < t_b < (k + 1) * dt:
                tau = (k + 1) * dt - t_b
                corr[i] += ds * (_ramp_response(A, B[:, 2], tau) - tau * D[Z_DF])
    out = Discretisation(D, DL, np.ascontiguousarray(M), np.ascontiguousarray(ML), kbad, corr)
    for a in (out.D, out.DL, out.M, out.ML, out.kbad, out.corr):
        a.setflags(write=False)
    return out


def discretise(p: np.ndarray, dt: float, lp: np.ndarray, n: int) -> Discretisation:
    """The exact discretisation of the linear-valve plant for one run (cached).

    Parameters
    ----------
    p : ndarray
        Packed plant parameters.
    dt : float
        Controller sample period [s].
    lp : ndarray
        Load parameters (``[start, rise, hold, fall [s], amplitude [N]]``).
    n : int
        Number of samples.

    Returns
    -------
    Discretisation
    """
    return _cached(np.ascontiguousarray(p, dtype=float).tobytes(), float(dt),
                   np.ascontiguousarray(lp, dtype=float).tobytes(), int(n))
