"""Compiled plant propagation over one controller sample: exact, hybrid and RK4.

- :func:`exact_step` - ``x_{k+1} = D^T z_k`` with ``z = [x, x_sv, u_m, F_k, dF]``
  (:mod:`hasctl.simulation.discrete`), the default for the linear valve law;
- :func:`hybrid_step` - the same through the engage and release instants of the
  motor-current limiter inside a sample, located on the exact trajectory
  ``exp(M s) z`` (Taylor series, 16-point scan, bisection);
- :func:`rk4_step` - ``substeps`` classical RK4 steps of
  :func:`hasctl.plant.rhs.plant_rhs` (the previous integrator: the orifice valve law,
  ``integrator="rk4"``, and samples where a load edge and a limiter event meet);
- :func:`fault_rk4_step` - the same for the faulted plant after a fault's onset
  (:func:`hasctl.plant.faults.faulted_rhs`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._jit import njit
from ..plant.faults import faulted_rhs
from ..plant.layout import IU_AIR, IX_IM, IX_VM, N_STATES
from ..plant.rhs import plant_rhs
from .discrete import N_Z, Z_DF, Z_F, Z_UM, Z_XSV  # noqa: F401
from .load import load_force

if TYPE_CHECKING:
    import numpy as np

__all__ = ["exact_step", "hybrid_step", "rk4_step", "fault_rk4_step", "Q_TAYLOR"]

Q_TAYLOR = 24
"""Taylor terms of ``exp(M s) z`` inside a sample: ``||M dt||`` of the balanced generator
is ~0.9 at 10 kHz, so the remainder is ~0.9^25/25! ~ 1e-26 relative."""


@njit
def exact_step(x: np.ndarray, xsv: float, um: float, fa: float, dfa: float, D: np.ndarray,
               out: np.ndarray) -> None:
    """``out = D^T [x, x_sv, u_m, F_k, dF]`` (one sample of the linear plant, exact).

    Parameters
    ----------
    x : ndarray, shape (8,)
        State at the sample [SI].
    xsv, um : float
        Held spool position [m] and motor voltage [V] (after their saturations).
    fa, dfa : float
        Load at the sample [N] and its change over the sample [N].
    D : ndarray, shape (12, 8)
        :attr:`~hasctl.simulation.discrete.Discretisation.D` (or ``DL``).
    out : ndarray, shape (8,)
        State at the next sample [SI].
    """
    for i in range(N_STATES):
        acc = D[Z_XSV, i] * xsv + D[Z_UM, i] * um + D[Z_F, i] * fa + D[Z_DF, i] * dfa
        for j in range(N_STATES):
            acc += D[j, i] * x[j]
        out[i] = acc


@njit
def _taylor(M, z, V):
    """``V[q] = M^q z / q!``, q = 0..Q_TAYLOR: the Taylor coefficients of ``exp(M s) z``."""
    for j in range(N_Z):
        V[0, j] = z[j]
    for q in range(1, Q_TAYLOR + 1):
        for i in range(N_Z):
            acc = 0.0
            for j in range(N_Z):
                acc += M[i, j] * V[q - 1, j]
            V[q, i] = acc / q


@njit
def _poly(V, c, s):
    acc = V[Q_TAYLOR, c]
    for q in range(Q_TAYLOR - 1, -1, -1):
        acc = acc * s + V[q, c]
    return acc


@njit
def _event(V, s, clamp, im_max, um, ke_n, r_m):
    """>= 0 at and after the next event: ``|i_m|`` reaches its limit (``clamp == 0``), or the
    free current derivative stops pushing into the limit ``clamp = +-1`` (release)."""
    if clamp == 0:
        i = _poly(V, IX_IM, s)
        return max(i - im_max, -im_max - i)
    v = _poly(V, IX_VM, s)
    return -clamp * (um - ke_n * v - r_m * clamp * im_max)


@njit
def _first_event(V, tau, clamp, im_max, um, ke_n, r_m):
    """First ``s`` in (0, tau] where :func:`_event` >= 0 (16-point scan, bisection), or -1."""
    lo = 0.0
    for m in range(1, 17):
        hi = tau * m / 16.0
        if _event(V, hi, clamp, im_max, um, ke_n, r_m) >= 0.0:
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                if mid <= lo or mid >= hi:
                    break
                if _event(V, mid, clamp, im_max, um, ke_n, r_m) >= 0.0:
                    hi = mid
                else:
                    lo = mid
            return hi
        lo = hi
    return -1.0


@njit
def hybrid_step(z: np.ndarray, clamp: int, dt: float, M: np.ndarray, ML: np.ndarray, V: np.ndarray,
                im_max: float, um: float, ke_n: float, r_m: float) -> tuple[int, int]:
    """Propagate the augmented state ``z`` over one sample through limiter events, in place.

    Parameters
    ----------
    z : ndarray, shape (12,)
        ``[x, x_sv, u_m, F_k, dF]`` at the sample; the state part is overwritten with
        the state at the next sample [SI].
    clamp : int
        Limiter state at the sample: 0 free, +1/-1 current held at +-``im_max``.
    dt : float
        Sample period [s].
    M, ML : ndarray, shape (12, 12)
        Generators, free and current held [1/s].
    V : ndarray, shape (Q_TAYLOR + 1, 12)
        Work space.
    im_max, um : float
        Current limit [A]; held motor voltage [V].
    ke_n, r_m : float
        ``k_e N_kin`` [V s/m] and ``R_m`` [ohm].

    Returns
    -------
    (int, int)
        The limiter state at the next sample and the number of events in the sample.
    """
    rem = dt
    c = clamp
    n_ev = 0
    for _it in range(6):
        if c == 0:
            _taylor(M, z, V)
        else:
            _taylor(ML, z, V)
        s = _first_event(V, rem, c, im_max, um, ke_n, r_m)
        if s < 0.0 or s >= rem:
            for i in range(N_STATES):
                z[i] = _poly(V, i, rem)
            break
        # every component at the event, the load too (F' = dF/dt is in M, dF constant)
        for i in range(N_Z):
            z[i] = _poly(V, i, s)
        rem -= s
        n_ev += 1
        if c == 0:
            c = 1 if z[IX_IM] > 0.0 else -1
            z[IX_IM] = c * im_max
        else:
            c = 0
    return c, n_ev


@njit
def rk4_step(x: np.ndarray, u: np.ndarray, p: np.ndarray, t0: float, dt: float, nsub: int,
             lp: np.ndarray, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray, k4: np.ndarray,
             xt: np.ndarray) -> None:
    """``nsub`` classical RK4 steps of the plant over one sample, in place.

    Parameters
    ----------
    x : ndarray, shape (8,)
        State, advanced in place [SI].
    u : ndarray, shape (3,)
        ``[u_sv [A], u_m [V], F_air]``; the load entry is overwritten at the stage times.
    p : ndarray
        Packed plant parameters.
    t0, dt : float
        Sample time and period [s].
    nsub : int
        RK4 steps per sample.
    lp : ndarray
        Load parameters.
    k1, k2, k3, k4, xt : ndarray, shape (8,)
        Work space.
    """
    h = dt / nsub
    for s in range(nsub):
        t = t0 + s * h
        u[IU_AIR] = load_force(t, lp)
        plant_rhs(x, u, p, k1)
        for i in range(N_STATES):
            xt[i] = x[i] + 0.5 * h * k1[i]
        u[IU_AIR] = load_force(t + 0.5 * h, lp)
        plant_rhs(xt, u, p, k2)
        for i in range(N_STATES):
            xt[i] = x[i] + 0.5 * h * k2[i]
        plant_rhs(xt, u, p, k3)
        for i in range(N_STATES):
            xt[i] = x[i] + h * k3[i]
        u[IU_AIR] = load_force(t + h, lp)
        plant_rhs(xt, u, p, k4)
        for i in range(N_STATES):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def fault_rk4_step(x: np.ndarray, u: np.ndarray, p: np.ndarray, fp: np.ndarray, t0: float,
                   dt: float, nsub: int, lp: np.ndarray, k1: np.ndarray, k2: np.ndarray,
                   k3: np.ndarray, k4: np.ndarray, xt: np.ndarray) -> None:
    """``nsub`` classical RK4 steps of :func:`faulted_rhs` over one sample, in place.

    Parameters
    ----------
    x : ndarray, shape (8,)
        State, advanced in place [SI].
    u : ndarray, shape (3,)
        ``[u_sv [A], u_m [V], F_air [N]]``; the load entry is overwritten at the stage times.
    p : ndarray
        Packed plant parameters.
    fp : ndarray, shape (N_FAULT,)
        Packed fault.
    t0, dt : float
        Sample time and period [s].
    nsub : int
        RK4 steps per sample [-].
    lp : ndarray
        Load parameters ([s], [N]).
    k1, k2, k3, k4, xt : ndarray, shape (8,)
        Work space.
    """
    h = dt / nsub
    for s in range(nsub):
        t = t0 + s * h
        u[IU_AIR] = load_force(t, lp)
        faulted_rhs(x, u, p, fp, k1)
        for i in range(N_STATES):
            xt[i] = x[i] + 0.5 * h * k1[i]
        u[IU_AIR] = load_force(t + 0.5 * h, lp)
        faulted_rhs(xt, u, p, fp, k2)
        for i in range(N_STATES):
            xt[i] = x[i] + 0.5 * h * k2[i]
        faulted_rhs(xt, u, p, fp, k3)
        for i in range(N_STATES):
            xt[i] = x[i] + h * k3[i]
        u[IU_AIR] = load_force(t + h, lp)
        faulted_rhs(xt, u, p, fp, k4)
        for i in range(N_STATES):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
