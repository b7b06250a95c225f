"""The compiled discrete state-space block of a user's LTI position controller.

One sample of ``x[k+1] = A x[k] + B w[k]``, ``u[k] = C x[k] + D w[k]`` with
``w = [e, F, v][:m]`` (error [m], optional own measured force [N] and velocity [m/s]),
its matrices packed in ``cp`` and its state in ``cs`` (header layout
:data:`hasctl.controllers.kernels.layout.C_LTI_S`; packing
:func:`hasctl.controllers.kernels.layout.pack_controller`).

Anti-windup is conditional state hold, the state-space form of the PID's conditional
integration (:func:`hasctl.controllers.kernels.pid.pid_integrate`): when the design model's
limits are on, the total command of the sample is at or beyond its limit and the state
update would move the controller's output further out (``C (x[k+1] - x[k])`` of the same
sign as the command), the state is held, ``x[k+1] = x[k]``, and the anti-windup flag is
set. docs/controllers.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._jit import njit

if TYPE_CHECKING:
    import numpy as np

__all__ = ["lti_output", "lti_update"]


@njit(inline="always")
def _input(j, sel2, sel3, e, f, v):
    if j == 0:
        return e
    s = sel2 if j == 1 else sel3
    return f if s == 1.0 else v


@njit
def lti_output(cp: np.ndarray, h: int, cs: np.ndarray, e: float, f: float, v: float
               ) -> float:
    """Output ``u = C x + D w`` of the block whose header starts at ``cp[h]``.

    Parameters
    ----------
    cp : ndarray
        Packed controller parameters.
    h : int
        Header index (``C_LTI_S`` or ``C_LTI_M``).
    cs : ndarray
        Controller state.
    e, f, v : float
        Position error [m], own measured force [N], own measured velocity [m/s].

    Returns
    -------
    float
        Command [A or V].
    """
    m = int(cp[h])
    n = int(cp[h + 1])
    oc = int(cp[h + 2]) + n * n + n * m
    od = oc + n
    so = int(cp[h + 3])
    sel2, sel3 = cp[h + 4], cp[h + 5]
    u = 0.0
    for i in range(n):
        u += cp[oc + i] * cs[so + i]
    for j in range(m):
        u += cp[od + j] * _input(j, sel2, sel3, e, f, v)
    return u


@njit
def lti_update(cp: np.ndarray, h: int, cs: np.ndarray, e: float, f: float, v: float,
               u_total: float, u_max: float, limits_on: bool) -> bool:
    """Advance the block's state by one sample, with conditional state hold.

    Parameters
    ----------
    cp, h, cs, e, f, v
        As for :func:`lti_output`.
    u_total : float
        Total actuator command of this sample [A or V].
    u_max : float
        Actuator command limit of the design model [A or V].
    limits_on : bool
        Whether the design model's limits are enabled (no anti-windup otherwise).

    Returns
    -------
    bool
        True when the state was held (anti-windup active).
    """
    m = int(cp[h])
    n = int(cp[h + 1])
    oa = int(cp[h + 2])
    ob = oa + n * n
    oc = ob + n * m
    so = int(cp[h + 3])
    sc = so + n
    sel2, sel3 = cp[h + 4], cp[h + 5]
    du = 0.0
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += cp[oa + i * n + j] * cs[so + j]
        for j in range(m):
            acc += cp[ob + i * m + j] * _input(j, sel2, sel3, e, f, v)
        cs[sc + i] = acc
        du += cp[oc + i] * (acc - cs[so + i])
    if limits_on and abs(u_total) >= u_max and du * u_total > 0.0:
        return True
    for i in range(n):
        cs[so + i] = cs[sc + i]
    return False
