"""The PID position loops of the SHA and the EMA as python-control systems.

Each actuator has a parallel PID with a first-order filtered derivative on its
own position error (docs/model.md, section 'PID'):

    C(s) = k_p + k_i/s + k_d s/(1 + s/omega_d),   e = x_ref - x_s  (or x_m)

with ``x_ref = r_c theta_ref`` [m]. The functions here build, from the
analytic linear plant (:meth:`hasctl.plant.Plant.linear`, Eq. 4-15 corrected),

- :func:`pid_ss` - the controller as a 2-state ``StateSpace``;

Wherever ``gains`` is taken, a :class:`hasctl.controllers.lti.LoopControllers` may stand
for the :class:`GainSet`: a loop then runs a user's LTI controller (its ``ss()``, with
the same signal names; extra inputs ``F_s``/``v_s`` connect to the plant's outputs).
- :func:`closed_loop` - both loops closed (inputs: the two position
  references, additive input injections for feed-forward, the air load);
- :func:`broken_loop` - one loop broken at its plant input (``u_sv`` or
  ``u_m``), the other loop closed (``other="closed"``) or the other actuator
  detached from the surface (``other="detached"``) or attached but passive
  (``other="passive"``: EMA free-wheeling behind the SHA loop, SHA in damping
  mode behind the EMA loop, :meth:`hasctl.plant.Plant.degraded_linear`). Its
  outputs give the loop
  transfer ``L = C P`` and the effective plant ``P`` seen by that loop; it is the one
  loop assembler (:func:`hasctl.analysis.loop.broken_loop_system`) on the plant of each
  mode (``control.interconnect`` assembles it independently in the tests).

All models are SI-scaled; evaluate them with
:func:`hasctl.analysis.frequency.freqresp`, never with slycot-based
conversions (docs/model.md, pitfall 1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import control
import numpy as np

from ..controllers.gains import GainSet, PIDGains
from ..controllers.tuned import DEFAULT_GAINS
from ..errors import ParameterError, shorten
from ..plant import Plant
from .loop import broken_loop_system

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..controllers.lti import LoopControllers

__all__ = ["LOOPS", "OTHER", "PASSIVE", "loop_label", "pid_ss", "closed_loop", "broken_loop",
           "survivor_closed_loop",
           "broken_loop_direct",
           "closed_loop_poles", "is_stable"]

LOOPS = ("sha", "ema")
"""Loop names: ``"sha"`` (error [m] -> valve current [A]), ``"ema"`` (error [m] -> voltage [V])."""

OTHER = ("closed", "detached", "passive")
"""State of the other actuator when one loop is broken."""

PASSIVE = {"sha": ("active", "freewheel"), "ema": ("damping", "active")}
"""Loop -> (SHA mode, EMA mode) of :meth:`Plant.degraded_linear` with the other lane passive."""

_PASSIVE_LABELS = {"sha": "sha_ema_freewheel", "ema": "ema_sha_damping"}


def loop_label(loop: str, other: str) -> str:
    """Label of a loop case in the reports and ``results.json`` ``loops.<label>``.

    Parameters
    ----------
    loop : {"sha", "ema"}
        Broken loop (at ``u_sv`` [A] or ``u_m`` [V]).
    other : {"closed", "detached", "passive"}
        State of the other actuator.

    Returns
    -------
    str
        ``loop`` (closed), ``loop + "_alone"`` (detached), ``"sha_ema_freewheel"`` or
        ``"ema_sha_damping"`` (passive).
    """
    _check(loop, other)
    return {"closed": loop, "detached": f"{loop}_alone"}.get(other) or _PASSIVE_LABELS[loop]

_SIG = {"sha": ("x_s", "u_sv", "e_s", "c_sv", "x_ref_s", "d_sv"),
        "ema": ("x_m", "u_m", "e_m", "c_m", "x_ref_m", "d_m")}


def pid_ss(gains: PIDGains, name: str | None = None) -> control.StateSpace:
    """The PID as a 2-state ``StateSpace``: :meth:`PIDGains.ss` (kept for the analyses' API).

    An :class:`~hasctl.controllers.lti.LTIController` gives its own ``ss()`` (same names).

    Parameters
    ----------
    gains : PIDGains or LTIController
        ``kp`` [A/m or V/m], ``ki`` [A/(m s) or V/(m s)], ``kd`` [A s/m or V s/m],
        ``omega_d`` [rad/s].
    name : str, optional
        System name (default ``"pid_<actuator>"``).

    Returns
    -------
    control.StateSpace
    """
    return gains.ss(name)


def _check(loop, other="closed"):
    if loop not in LOOPS:
        raise ParameterError(f"loop = {shorten(loop)} is not allowed; allowed: 'sha', 'ema'")
    if other not in OTHER:
        raise ParameterError(f"other = {shorten(other)} is not allowed; allowed: 'closed', "
                             "'detached', 'passive'")


def _interconnect(systems, inplist, outlist, name):
    return control.interconnect(systems, inplist=inplist, outlist=outlist, name=name,
                                inputs=list(inplist), outputs=list(outlist),
                                check_unused=False)


def closed_loop(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS,
                load_pressure: float = 0.0) -> control.StateSpace:
    """Coupled plant with both PID position loops closed.

    Parameters
    ----------
    plant : Plant, optional
        Default ``Plant()`` (Table 5, linear valve law).
    gains : GainSet
        PID gains (default the stored PSO-tuned set,
        :data:`hasctl.controllers.tuned.DEFAULT_GAINS`).
    load_pressure : float
        SHA operating load pressure [Pa] (orifice valve law only).

    Returns
    -------
    control.StateSpace
        12 states. Inputs ``x_ref_s, x_ref_m`` [m] (position references of
        the two loops), ``d_sv`` [A], ``d_m`` [V] (added to the controller
        outputs: feed-forward or test injection), ``F_air`` [N]. Outputs: the
        plant outputs (states, ``theta_c`` [rad], ``F_s, F_m, F_fight`` [N]),
        ``e_s, e_m`` [m], ``u_sv`` [A], ``u_m`` [V].
    """
    plant = Plant() if plant is None else plant
    P = plant.linear(load_pressure=load_pressure)
    systems = [P, pid_ss(gains.sha), pid_ss(gains.ema)]
    for key in LOOPS:
        x, u, e, c, r, d = _SIG[key]
        systems.append(control.summing_junction([r, f"-{x}"], e, name=f"sum_{e}"))
        systems.append(control.summing_junction([c, d], u, name=f"sum_{u}"))
    outlist = list(P.output_labels) + ["e_s", "e_m", "u_sv", "u_m"]
    return _interconnect(systems, ["x_ref_s", "x_ref_m", "d_sv", "d_m", "F_air"], outlist,
                         "has_closed_loop")


def broken_loop(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS, loop: str = "sha",
                other: str = "closed", load_pressure: float = 0.0, *,
                bypass_damping: float | None = None) -> control.StateSpace:
    """One loop broken at its plant input, the other closed or detached.

    Parameters
    ----------
    plant : Plant, optional
        Default ``Plant()``.
    gains : GainSet
        PID gains.
    loop : {"sha", "ema"}
        The loop to break (at ``u_sv`` [A] or ``u_m`` [V]).
    other : {"closed", "detached", "passive"}
        ``"closed"``: the other actuator is attached and its loop closed
        (loop-at-a-time analysis of the coupled MIMO plant). ``"detached"``:
        the other actuator is removed, the surface is free
        (:meth:`Plant.sha_linear` / :meth:`Plant.ema_linear` with
        ``surface="free"``). ``"passive"``: the other actuator stays attached
        but has failed passive (:data:`PASSIVE`: EMA free-wheeling, SHA in
        damping mode; :meth:`Plant.degraded_linear`).
    load_pressure : float
        SHA operating load pressure [Pa] (orifice valve law only).
    bypass_damping : float, optional
        Damping c_b of the SHA's damping mode [N s/m] (``other="passive"``,
        loop ``"ema"``); default :data:`hasctl.plant.degraded.SHA_BYPASS_DAMPING`.

    Returns
    -------
    control.StateSpace
        Input: the broken plant input (``u_sv`` or ``u_m``). Outputs: the
        actuator position (``x_s`` or ``x_m``) [m] -> effective plant ``P``;
        ``L`` = minus the controller output for zero reference -> loop
        transfer ``L = C P`` (negative-feedback convention, ``S = 1/(1+L)``).
    """
    _check(loop, other)
    plant = Plant() if plant is None else plant
    if other == "closed":
        P = plant.linear(load_pressure=load_pressure)
    elif other == "passive":
        from ..plant.degraded import SHA_BYPASS_DAMPING
        sm, em = PASSIVE[loop]
        P = plant.degraded_linear(sm, em, load_pressure=load_pressure,
                                  bypass_damping=(SHA_BYPASS_DAMPING if bypass_damping is None
                                                  else bypass_damping))
    elif loop == "sha":
        P = plant.sha_linear("free", load_pressure=load_pressure)
    else:
        P = plant.ema_linear("free")
    return broken_loop_system(P, gains, loop, f"{loop}_broken_{other}")


def survivor_closed_loop(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS,
                         loop: str = "sha", *, bypass_damping: float | None = None
                         ) -> control.StateSpace:
    """One survivor's position loop closed, the other lane attached and passive.

    Parameters
    ----------
    plant : Plant, optional
        Default ``Plant()``.
    gains : GainSet
        PID gains; only the survivor's (``getattr(gains, loop)``) are used.
    loop : {"sha", "ema"}
        The survivor: ``"sha"`` (EMA free-wheeling) or ``"ema"`` (SHA in damping mode).
    bypass_damping : float, optional
        Damping c_b of the SHA's damping mode [N s/m] (survivor ``"ema"``); default
        :data:`hasctl.plant.degraded.SHA_BYPASS_DAMPING`.

    Returns
    -------
    control.StateSpace
        Inputs ``x_ref`` [m] (position reference of the survivor's PID) and ``F_air``
        [N]; outputs the plant outputs (states, ``theta_c`` [rad], forces [N]), the
        error ``e_s``/``e_m`` [m] and the command ``u_sv`` [A] / ``u_m`` [V].
    """
    _check(loop)
    from ..plant.degraded import SHA_BYPASS_DAMPING
    plant = Plant() if plant is None else plant
    sm, em = PASSIVE[loop]
    P = plant.degraded_linear(sm, em, bypass_damping=(SHA_BYPASS_DAMPING if bypass_damping
                                                      is None else bypass_damping))
    x, u, e, c, _, _ = _SIG[loop]
    systems = [P, pid_ss(getattr(gains, loop)),
               control.summing_junction(["x_ref", f"-{x}"], e, name=f"sum_{e}"),
               control.summing_junction([c], u, name=f"sum_{u}")]
    return _interconnect(systems, ["x_ref", "F_air"], list(P.output_labels) + [e, u],
                         f"{loop}_survivor_closed_loop")


def closed_loop_poles(sys: control.StateSpace) -> np.ndarray:
    """Eigenvalues of the closed-loop A matrix [rad/s], sorted by modulus.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time closed-loop model (e.g. :func:`closed_loop`).

    Returns
    -------
    ndarray of complex
        Poles [rad/s], in increasing ``|pole|``.
    """
    ev = np.linalg.eigvals(np.asarray(sys.A, dtype=float))
    return ev[np.argsort(np.abs(ev))]


def is_stable(poles: ArrayLike, tol: float = 1e-9) -> bool:
    """True if every pole has ``Re < -tol * max(1, |pole|)`` [rad/s] (strictly stable).

    The relative tolerance separates genuine left-half-plane poles from
    eigenvalues that are zero up to rounding (a rigid-body mode that the loop
    fails to stabilise).

    Parameters
    ----------
    poles : array_like of complex
        Poles [rad/s], e.g. from :func:`closed_loop_poles`.
    tol : float
        Relative stability margin [-] (scaled by ``max(1, |pole|)``, so it acts
        as an absolute margin [rad/s] for poles with ``|pole| < 1 rad/s``).

    Returns
    -------
    bool
        True if all poles satisfy the bound (also True for an empty array).
    """
    poles = np.asarray(poles)
    return bool(np.all(poles.real < -tol * np.maximum(1.0, np.abs(poles))))


def broken_loop_direct(lin: control.StateSpace, gains: GainSet | LoopControllers, loop: str = "sha"
                       ) -> control.StateSpace:
    """Same as ``broken_loop(..., other="closed")`` by direct matrix assembly (fast path).

    Used for sweeps (gain envelope, sensitivity, tuning), where ``control.interconnect``
    costs more than the analysis; a thin call of the one loop assembler
    :func:`hasctl.analysis.loop.frozen_loop` (the tests check it against
    :func:`broken_loop`).

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (:meth:`Plant.linear`).
    gains : GainSet or LoopControllers
        PID gains (or per loop an error-input LTI controller,
        :class:`hasctl.controllers.lti.LoopControllers`).
    loop : {"sha", "ema"}
        Loop broken at its plant input.

    Returns
    -------
    control.StateSpace
        States ``[plant (8), controller SHA (2 for a PID), controller EMA]``; input the broken plant
        input; outputs ``x`` (actuator position, m) and ``L``.

    Notes
    -----
    With plant ``x' = A x + b_s u_sv + b_m u_m``, PIDs ``z_k' = A_k z_k + B_k e_k``,
    ``c_k = C_k z_k + D_k e_k``, ``e_k = -x_k``; the other loop closes
    ``u_other = c_other``; the output ``L = -c_loop``.
    """
    _check(loop)
    for k in LOOPS:
        ctrl = pid_ss(getattr(gains, k))
        if ctrl.ninputs != 1:
            raise ParameterError(f"broken_loop_direct: the {k} controller has {ctrl.ninputs} "
                                 "inputs; allowed: error only (use broken_loop)")
    return broken_loop_system(lin, gains, loop, f"{loop}_broken_direct")
