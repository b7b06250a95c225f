"""The one loop assembler: a feedback controller with its gains frozen around the linear
plant, broken at one plant input, continuous or as the sampled-data loop runs it.

:func:`frozen_loop` builds ``L = c (xI - A)^-1 b + d`` by direct matrix assembly on the
linear plant (Eq. 4-15): the loop broken at ``u_sv`` or ``u_m`` with everything else
closed (the other actuator's position loop and, when on, both force loops: Figure 5's
``e_fs = (F_s + F_m)/2 - F_s``, ``e_fm = (F_s + F_m)/2 - F_m``), position PIDs or a
user's LTI blocks (:mod:`hasctl.controllers.lti`); with ``dt`` the plant held by a
zero-order hold (:func:`zoh`, the one ``control.c2d`` of the package's loop analyses)
and each controller as the kernel computes it
(:func:`hasctl.controllers.gains.discrete_pid_matrices`). The margins, the envelope,
the precheck, the robustness standard, the sweep's strategy predictions and the Monte
Carlo's linear margins read it; ``control.interconnect`` assemblies are kept in the
tests as its slow, independent reference (tests/_reference.py, tests/_discrete_loop.py).

Also here: the neutral controller modes and the plant-visible poles (the stability
test), the frequency function of an assembled loop and the margin grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.gains import discrete_pid_matrices, pid_matrices

if TYPE_CHECKING:
    from collections.abc import Callable

    import control
    from numpy.typing import ArrayLike

    from ..controllers.gains import GainSet
    from ..controllers.lti import LoopControllers
    from ..parameters import HASParameters

__all__ = ["FrozenGains", "frozen_loop", "command_loop", "broken_loop_system", "zoh",
           "neutral_controller_modes", "plant_visible_poles", "equivalent_poles",
           "loop_frequency_function", "margin_grid", "MARGIN_GRID_NYQUIST_FRACTION"]

_LOOPS = ("sha", "ema")


@dataclass(frozen=True)
class FrozenGains:
    """Frozen gains of a strategy's feedback controller.

    Attributes
    ----------
    gains : GainSet or LoopControllers
        Position PIDs [A/m, V/m, ...] with their derivative corners [rad/s], or a loop's
        own LTI block in place of its PID (:class:`hasctl.controllers.lti.LoopControllers`).
    force : tuple or None
        ``((kp, ki, kd) SHA [A/N, A/(N s), A s/N], (kp, ki, kd) EMA [V/N, ...],
        omega_f [rad/s])`` when the force loops are on, else ``None``.
    label : str
        Which point of the envelope this is.
    force_controllers : tuple or None
        ``(SHA, EMA)``: an actuator's own LTI force controller
        (:class:`hasctl.controllers.lti.LTIController` of loop ``"sha_force"`` or
        ``"ema_force"``) in place of its force PID, or None for the PID (whose gains
        ``force`` still gives); None (default): both force PIDs. Needs ``force``.
    """

    gains: GainSet | LoopControllers
    force: tuple | None = None
    label: str = ""
    force_controllers: tuple | None = None

    def __post_init__(self):
        fc = self.force_controllers
        if fc is None:
            return
        from ..errors import ParameterError
        if self.force is None:
            raise ParameterError("FrozenGains.force_controllers needs the force loops on "
                                 "(force = the force PID gains); allowed: None without them")
        if len(fc) != 2 or any(c is not None and getattr(c, "loop", None) != loop
                               for c, loop in zip(fc, ("sha_force", "ema_force"),
                                                  strict=False)):
            raise ParameterError("FrozenGains.force_controllers must be (SHA, EMA): an "
                                 "LTIController of loop 'sha_force', 'ema_force' or None each")


def zoh(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, dt: float
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation ``(A_d, B_d, C_d, D_d)`` at ``dt`` [s]: the engine
    holds each command over the sample (``control.c2d``, method ``"zoh"``; the one home of
    that step for the loop analyses).

    Parameters
    ----------
    A, B, C, D : array_like
        Continuous state-space matrices [SI].
    dt : float
        Sample period [s].

    Returns
    -------
    A_d, B_d, C_d, D_d : ndarray
    """
    import control
    Pd = control.c2d(control.ss(A, B, C, D), dt, method="zoh")
    return (np.asarray(Pd.A, dtype=float), np.asarray(Pd.B, dtype=float),
            np.asarray(Pd.C, dtype=float), np.asarray(Pd.D, dtype=float))


def _controller(fg: FrozenGains, dt: float | None = None,
                present: tuple[bool, bool] = (True, True)):
    """State-space matrices of the frozen controller: y = [x_s, x_m, F_s, F_m, v_s, v_m] ->
    [u_sv, u_m].

    Position loops act on ``e = 0 - x`` (zero reference: loop analysis; a user's LTI block
    may also read its own actuator's measured force ``F`` and rod velocity ``v``, its
    ``inputs``), force loops on
    ``e_fs = (F_m - F_s)/2`` and ``e_fm = (F_s - F_m)/2 = -e_fs`` (Figure 5). Both force
    PIDs are driven by one signal, so they share one integrator and one derivative-filter
    state (the minimal realisation of the same transfer functions): two integrators of
    ``e_fs`` and ``-e_fs`` would add a mode at s = 0 (their sum) that no input reaches
    and no gain moves, and would make every frozen loop look marginally unstable.
    An actuator's own LTI force controller (``fg.force_controllers``) is its own block
    instead, driven by ``e_fs`` or ``e_fm`` as the kernel defines them, continuous by its
    matrices or discrete by :meth:`~hasctl.controllers.lti.LTIController.discrete` (Tustin
    at ``dt``, as the compiled loop runs it); the other actuator's force PID, if any, is then
    a block of its own too.

    ``present``: which position loops exist (SHA, EMA); an absent loop (its actuator
    detached or passive) has no block at all, and its output row stays zero.

    ``dt`` [s]: the discrete controller as the kernel runs it
    (:func:`~hasctl.controllers.gains.discrete_pid_matrices`, the integral state without
    its gain, so the shared force block works the same way); None: ``C(s)``.
    """
    def block(kp, ki, kd, wd):
        if dt is None:
            return pid_matrices(kp, ki, kd, wd)
        return discrete_pid_matrices(kp, ki, kd, wd, dt)
    blocks = []   # (A, B row-combination of y, [(output index, C, D)])
    for k, act in enumerate((fg.gains.sha, fg.gains.ema)):
        if not present[k]:
            continue
        if hasattr(act, "kp"):
            A, B, C, D = block(act.kp, act.ki, act.kd, act.omega_d)
            rows = np.array([_measurement_row(k, "e")])
        else:                       # a user's LTI block (hasctl.controllers.lti)
            lti: Any = act
            A, B, C, D = _lti_block(lti, dt)
            rows = np.array([_measurement_row(k, i) for i in lti.inputs])
        blocks.append((A, B @ rows, [(k, C[0], D[0] @ rows)]))
    fc = fg.force_controllers
    if fg.force is not None and not all(present):
        from ..errors import ParameterError
        raise ParameterError("the force loops need both actuators; allowed: force = None "
                             "with one position loop")
    if fg.force is not None and fc is None:
        (s_kp, s_ki, s_kd), (m_kp, m_ki, m_kd), wf = fg.force
        f_row = np.array([[0.0, 0.0, -0.5, 0.5, 0.0, 0.0]])      # e_fs; e_fm = -e_fs
        A, B, Cs, Ds = block(s_kp, s_ki, s_kd, wf)
        _A, _B, Cm, Dm = block(m_kp, m_ki, m_kd, wf)    # same A, B (gain-free)
        blocks.append((A, B @ f_row, [(0, Cs[0], Ds[0] @ f_row),
                                      (1, -Cm[0], -(Dm[0] @ f_row))]))
    elif fg.force is not None and fc is not None:
        wf = fg.force[2]
        e_rows = (np.array([[0.0, 0.0, -0.5, 0.5, 0.0, 0.0]]),     # e_fs = (F_m - F_s)/2
                  np.array([[0.0, 0.0, 0.5, -0.5, 0.0, 0.0]]))     # e_fm = -e_fs
        for k, (own, (kp, ki, kd), e_row) in enumerate(zip(fc, fg.force[:2], e_rows,
                                                            strict=True)):
            if own is None:
                A, B, C, D = block(kp, ki, kd, wf)
            else:
                A, B, C, D = _lti_block(own, dt)
            blocks.append((A, B @ e_row, [(k, C[0], D[0] @ e_row)]))
    n = sum(b[0].shape[0] for b in blocks)
    ny = len(_MEASURED)
    Ak, Bk, Ck, Dk = np.zeros((n, n)), np.zeros((n, ny)), np.zeros((2, n)), np.zeros((2, ny))
    o = 0
    for A, B, outs in blocks:
        m = A.shape[0]
        Ak[o:o + m, o:o + m] = A
        Bk[o:o + m, :] = B
        for k, C, D in outs:
            Ck[k, o:o + m] = C
            Dk[k, :] += D
        o += m
    return Ak, Bk, Ck, Dk


_MEASURED = ("x_s", "x_m", "F_s", "F_m", "v_s", "v_m")
"""The plant outputs the frozen controller reads, in the order of :func:`_plant`'s rows:
positions [m], actuator forces ``k (x_a - x_c)`` [N], rod velocities [m/s]."""


def _measurement_row(k: int, signal: str) -> list[float]:
    """Row combination of the measurements ``_MEASURED`` giving input ``signal`` of position
    loop ``k`` (0 SHA, 1 EMA): ``"e"`` the error ``0 - x`` (zero reference), ``"F"`` the
    loop's own actuator force [N], ``"v"`` its own rod velocity [m/s]
    (:data:`hasctl.controllers.lti.INPUTS`)."""
    row = [0.0] * len(_MEASURED)
    act = ("s", "m")[k]
    if signal == "e":
        row[_MEASURED.index(f"x_{act}")] = -1.0
    else:
        row[_MEASURED.index(f"{signal}_{act}")] = 1.0
    return row


def _lti_block(c, dt):
    """``(A, B, C, D)`` of a user's LTI controller (inputs ``c.inputs``, one output):
    continuous, or as the compiled loop runs it at ``dt``
    (:meth:`hasctl.controllers.lti.LTIController.discrete`)."""
    from ..errors import ParameterError
    if dt is not None:
        return c.discrete(dt)
    if c.dt is not None:
        raise ParameterError(f"controllers.{c.loop} is discrete (dt = {c.dt:g} s); the "
                             "continuous-time loop needs a continuous controller; allowed: "
                             "the discrete standard (Requirements.sample_time_s)")
    return c.matrices()


def _plant(lin, params, dt: float | None = None):
    """Plant matrices with outputs y = [x_s, x_m, F_s, F_m, v_s, v_m] (:data:`_MEASURED`)
    and inputs [u_sv, u_m];
    with ``dt`` [s] discretised with a zero-order hold (:func:`zoh`: the engine holds
    each command over the sample).

    A plant without one actuator (:meth:`hasctl.plant.Plant.sha_linear`, a lane of
    :meth:`~hasctl.plant.Plant.degraded_linear` that takes no command) gives a zero
    column for the input it lacks and zero rows for the states it lacks."""
    A = np.asarray(lin.A, dtype=float)
    B = np.asarray(lin.B, dtype=float)
    labels = list(lin.state_labels)
    ins = list(lin.input_labels)
    n = A.shape[0]
    Cy = np.zeros((len(_MEASURED), n))
    for row, name in ((0, "x_s"), (1, "x_m"), (4, "v_s"), (5, "v_m")):
        if name in labels:
            Cy[row, labels.index(name)] = 1.0
    if params is None:      # the plant's own force outputs k (x_a - x_c)
        outs = list(lin.output_labels)
        C = np.asarray(lin.C, dtype=float)
        for row, name in ((2, "F_s"), (3, "F_m")):
            if name in outs:
                Cy[row] = C[outs.index(name)]
    else:
        ixc = labels.index("x_c")
        for row, name, k in ((2, "x_s", params.sha.connection_stiffness),
                             (3, "x_m", params.ema.connection_stiffness)):
            if name in labels:
                Cy[row, labels.index(name)], Cy[row, ixc] = k, -k
    Bu = np.zeros((n, 2))
    for col, name in enumerate(("u_sv", "u_m")):
        if name in ins:
            Bu[:, col] = B[:, ins.index(name)]
    if dt is not None:
        A, Bu, _c, _d = zoh(A, Bu, Cy, np.zeros((len(_MEASURED), 2)), dt)
    return A, Bu, Cy


def frozen_loop(lin: control.StateSpace, params: HASParameters | None, fg: FrozenGains,
                loop: str = "sha", dt: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """The loop broken at one plant input with everything else closed.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (:meth:`hasctl.plant.Plant.linear`; SI units), or a plant
        that takes one command only (the other actuator detached,
        :meth:`~hasctl.plant.Plant.sha_linear`, or passive,
        :meth:`~hasctl.plant.Plant.degraded_linear`): the other loop is then absent.
    params : HASParameters or None
        Its parameters (the connection stiffnesses give the measured forces [N]); None:
        the plant's own outputs ``F_s``, ``F_m`` give them.
    fg : FrozenGains
        The frozen controller.
    loop : {"sha", "ema"}
        Where the loop is broken (``u_sv`` [A] or ``u_m`` [V]).
    dt : float, optional
        Sample period [s]: the discrete-time loop as implemented (the plant with a
        zero-order hold, the controller as the kernel computes it, the command of sample
        k from the measurement of sample k); None: the continuous-time loop.

    Returns
    -------
    A, b, c, d : ndarray
        ``L(s) = c (sI - A)^-1 b + d`` (``L(z)`` with ``z`` for ``s`` when ``dt`` is
        given): from the broken input to minus the controller's output in that channel
        (negative-feedback convention, ``S = 1/(1 + L)``).
    A_cl : ndarray
        Closed-loop state matrix (loop closed again) [1/s] (the transition matrix [-]
        when ``dt`` is given).
    """
    j = _LOOPS.index(loop)
    o = 1 - j
    Ap, Bu, Cy = _plant(lin, params, dt)
    ins = list(lin.input_labels)
    present = tuple(u in ins for u in ("u_sv", "u_m"))
    Ak, Bk, Ck, Dk = _controller(fg, dt, present)   # type: ignore[arg-type]
    n, m = Ap.shape[0], Ak.shape[0]
    # u_o = Ck[o] z + Dk[o] Cy x (closed), u_j = w (broken); z' = Ak z + Bk Cy x
    A = np.zeros((n + m, n + m))
    A[:n, :n] = Ap + np.outer(Bu[:, o], Dk[o] @ Cy)
    A[:n, n:] = np.outer(Bu[:, o], Ck[o])
    A[n:, :n] = Bk @ Cy
    A[n:, n:] = Ak
    b = np.zeros(n + m)
    b[:n] = Bu[:, j]
    c = -np.concatenate([Dk[j] @ Cy, Ck[j]])
    d = 0.0
    A_cl = A - np.outer(b, c) / (1.0 + d)
    return A, b, c, d, A_cl


def command_loop(lin: control.StateSpace, params: HASParameters | None, fg: FrozenGains,
                 output: str = "x_c", dt: float | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Every loop closed, from one position reference fed to both position loops.

    The closed-loop state matrix of :func:`frozen_loop` (``A_cl``, the same states), with
    the input ``r`` [m] entering both position errors ``e = r - x`` (a user's block's
    other inputs, forces and velocities, do not see it) and one plant state as output.

    Parameters
    ----------
    lin, params, fg, dt
        As :func:`frozen_loop` (coupled plant).
    output : str
        A plant state label (default ``"x_c"``, the surface's position [m]: ``x_c/r`` is
        ``theta_c/theta_ref``).

    Returns
    -------
    A_cl, b_r, c, d : ndarray
        ``output/r = c (xI - A_cl)^-1 b_r + d`` (read with :func:`loop_frequency_function`).
    """
    *_, A_cl = frozen_loop(lin, params, fg, "sha", dt)
    _Ap, Bu, _Cy = _plant(lin, params, dt)
    _Ak, Bk, _Ck, Dk = _controller(fg, dt)
    m = np.zeros(len(_MEASURED))
    m[[_MEASURED.index("x_s"), _MEASURED.index("x_m")]] = -1.0   # x - r in the errors
    b_r = np.concatenate([Bu @ (Dk @ m), Bk @ m])
    c_out = np.zeros(A_cl.shape[0])
    c_out[list(lin.state_labels).index(output)] = 1.0
    return A_cl, b_r, c_out, 0.0


def broken_loop_system(lin: control.StateSpace, gains: GainSet | LoopControllers,
                       loop: str = "sha", name: str | None = None) -> control.StateSpace:
    """:func:`frozen_loop` (position loops only, continuous) as a ``control.StateSpace``.

    Parameters
    ----------
    lin : control.StateSpace
        Linear plant (:func:`frozen_loop`: coupled, or taking the broken loop's command
        only, the other loop then absent).
    gains : GainSet or LoopControllers
        Position controllers.
    loop : {"sha", "ema"}
        Where the loop is broken (``u_sv`` [A] or ``u_m`` [V]).
    name : str, optional
        System name (default ``"<loop>_broken"``).

    Returns
    -------
    control.StateSpace
        States ``[plant, controller SHA, controller EMA]`` (an absent loop has none);
        input the broken plant input (``u_sv`` or ``u_m``); outputs the actuator position
        (``x_s`` or ``x_m``) [m] and ``L`` (minus the controller output: the loop
        transfer, negative-feedback convention).
    """
    import control
    A, b, c, d, _A_cl = frozen_loop(lin, None, FrozenGains(gains, None, "broken"), loop)
    x, u = {"sha": ("x_s", "u_sv"), "ema": ("x_m", "u_m")}[loop]
    cx = np.zeros(A.shape[0])
    cx[list(lin.state_labels).index(x)] = 1.0
    return control.ss(A, b[:, None], np.vstack([cx, c]), np.array([[0.0], [d]]), inputs=[u],
                      outputs=[x, "L"], name=name or f"{loop}_broken")


def neutral_controller_modes(fg: FrozenGains, dt: float | None = None) -> np.ndarray:
    """Controller state directions that neither move nor act: ``Ak z = 0``, ``Ck z = 0``.

    With the force loops on, the controller has three integrators (SHA and EMA position,
    the shared force integrator) for two plant inputs: one combination of them changes
    neither input, so every closed loop has an exact eigenvalue at s = 0 with
    eigenvector ``(0 plant, z)`` whatever the gains. The plant never sees it (no input
    moves) and it cannot grow (it is a drift of internal states left by a transient), so
    the stability test of the robustness standard leaves it out; every other mode counts.

    In discrete time (``dt``) the same directions hold still, ``(A_k - I) z = 0``, and
    give an exact eigenvalue ``z = 1``.

    Parameters
    ----------
    fg : FrozenGains
        The frozen controller.
    dt : float, optional
        Sample period [s] of the discrete controller (None: continuous).

    Returns
    -------
    ndarray, shape (n_controller_states, r)
        Orthonormal basis of those directions in the controller's state space (states
        in [m s] for the position integrators, [N s] for the force integrator, before
        normalisation; r = 0 without force loops).
    """
    from scipy.linalg import null_space
    Ak, _Bk, Ck, _Dk = _controller(fg, dt)
    if dt is not None:
        Ak = Ak - np.eye(Ak.shape[0])
    M = np.vstack([Ak, Ck])
    scale = np.maximum(np.abs(M).max(axis=1, keepdims=True), 1e-300)
    # rows scaled to one: the gains span 15 decades; 1e-10 of the largest singular value
    # separates an exact null direction (rounding only) from a small but real gain
    return null_space(M / scale, rcond=1e-10)


def plant_visible_poles(A_cl: np.ndarray, fg: FrozenGains, dt: float | None = None
                        ) -> np.ndarray:
    """Closed-loop poles without the controller's neutral modes [rad/s].

    Parameters
    ----------
    A_cl : ndarray
        Closed-loop state matrix of :func:`frozen_loop` (plant states first) [1/s], or
        its transition matrix [-] with ``dt``.
    fg : FrozenGains
        The frozen controller.
    dt : float, optional
        Sample period [s] of a discrete loop: its poles ``z`` are returned as the
        equivalent continuous poles ``log(z)/dt`` [rad/s] (:func:`equivalent_poles`), so
        that one stability test serves both.

    Returns
    -------
    ndarray of complex
        Eigenvalues of ``A_cl`` deflated by :func:`neutral_controller_modes` (exactly the
        eigenvalues of ``A_cl`` when there are none, or when ``A_cl`` does not map them to
        zero to rounding, entry by entry: then nothing is dropped).
    """
    if dt is not None:      # z = 1 + (eigenvalue of A_cl - I): the same deflation at 0
        m = _visible(A_cl - np.eye(A_cl.shape[0]), neutral_controller_modes(fg, dt))
        return equivalent_poles(m + 1.0, dt)
    return _visible(A_cl, neutral_controller_modes(fg))


def equivalent_poles(z: ArrayLike, dt: float) -> np.ndarray:
    """Continuous poles ``log(z)/dt`` of discrete poles ``z`` [rad/s].

    Stable ``|z| < 1`` maps to ``Re < 0``. A pole at ``z = 0`` exactly (a state that one
    sample forgets, e.g. a previous error that no gain reads) has no logarithm: it is
    returned with ``Re = log(1e-300)/dt``, an arbitrarily fast stable pole.

    Parameters
    ----------
    z : array_like of complex
        Discrete poles [-].
    dt : float
        Sample period [s].

    Returns
    -------
    ndarray of complex
    """
    z = np.asarray(z, dtype=complex)
    r = np.abs(z)
    return (np.log(np.where(r > 0.0, r, 1e-300)) + 1j * np.angle(z)) / dt


def _visible(A_cl, N) -> np.ndarray:
    """Eigenvalues of ``A_cl`` without the exactly invariant null directions ``N``."""
    if N.shape[1] == 0:
        return np.linalg.eigvals(A_cl)
    n = A_cl.shape[0]
    V = np.zeros((n, N.shape[1]))
    V[n - N.shape[0]:, :] = N
    # only an exactly invariant zero-eigenvalue subspace may be dropped: each entry of
    # A_cl V must vanish against the size of the terms it sums (|A_cl| |V|; the entries
    # span 15 decades, so a norm-relative test would mean nothing). The SVD basis is
    # accurate to ~1e-9 relative (measured 7e-10) and carries ~1e-26 contamination in
    # unrelated states, whose rows are ignored below 1e-12 of the largest term;
    # otherwise keep the full spectrum (conservative)
    terms = np.abs(A_cl) @ np.abs(V)
    rows = terms > 1e-12 * terms.max()
    if np.any(np.abs(A_cl @ V)[rows] > 1e-6 * terms[rows]):
        return np.linalg.eigvals(A_cl)
    # orthonormal basis with the invariant directions first: Q^T A_cl Q has zero leading
    # columns (A_cl V = 0), so the rest of the spectrum is that of the trailing block
    Q, _ = np.linalg.qr(np.hstack([V, np.eye(n)]))
    r = N.shape[1]
    Bm = Q.T @ A_cl @ Q
    return np.linalg.eigvals(Bm[r:, r:])


def loop_frequency_function(A: np.ndarray, b: np.ndarray, c: np.ndarray, d: float,
                            dt: float | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """``w -> L(jw)`` (``L(e^{j w dt})`` with ``dt`` [s]) of ``L = c (xI - A)^-1 b + d``.

    Balanced (diagonal similarity, SI entries span 15 decades), then through an
    eigen-decomposition (one O(n^3) step, then O(n) per frequency); a near-defective A
    (eigenvector condition > 1e8) falls back to one LU solve per frequency.

    Parameters
    ----------
    A, b, c, d : ndarray
        The loop of :func:`frozen_loop` (continuous [1/s], or discrete [-] with ``dt``).
    dt : float, optional
        Sample period [s] of a discrete loop.

    Returns
    -------
    callable
        ``f(w)`` for an array of frequencies [rad/s] -> ``L`` [-].
    """
    from scipy.linalg import matrix_balance
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    Ab = A * (1.0 / scale)[:, None] * scale[None, :]
    bb, cb = (b / scale).astype(complex), c * scale
    ev, V = np.linalg.eig(Ab)
    if np.linalg.cond(V) > 1e8:
        eye = np.eye(A.shape[0])

        def f(w):
            x = _variable(w, dt)
            M = x[:, None, None] * eye[None] - Ab[None]
            rhs = np.broadcast_to(bb[None, :, None], (w.size, A.shape[0], 1))
            return np.linalg.solve(M, rhs)[:, :, 0] @ cb + d
        return f
    r = (cb @ V) * np.linalg.solve(V, bb)

    def g(w):
        return (r[None, :] / (_variable(w, dt)[:, None] - ev[None, :])).sum(axis=1) + d
    return g


def _variable(w, dt):
    """``s = j w`` or ``z = e^{j w dt}`` on a grid ``w`` [rad/s]."""
    w = np.atleast_1d(np.asarray(w, float))
    return 1j * w if dt is None else np.exp(1j * w * dt)


def margin_grid(dt: float | None, quick: bool = True) -> np.ndarray:
    """The margin search grid [rad/s]: the margins' log grid, ending just below the
    Nyquist frequency ``pi/dt`` for a discrete loop (its response repeats beyond).

    Parameters
    ----------
    dt : float or None
        Sample period [s] (None: continuous, the full grid to ``W_MAX``).
    quick : bool
        ``N_QUICK`` instead of ``N_FULL`` points.

    Returns
    -------
    ndarray
    """
    from .frequency import N_FULL, N_QUICK, W_MAX, W_MIN, log_grid
    top = W_MAX if dt is None else MARGIN_GRID_NYQUIST_FRACTION * math.pi / dt
    return log_grid(W_MIN, top, N_QUICK if quick else N_FULL)


MARGIN_GRID_NYQUIST_FRACTION = 0.999
"""Top of a discrete loop's margin grid as a fraction of the Nyquist frequency [-]: at
``pi/dt`` itself ``L`` is real, where the sign test of a phase crossover has no side to
change to; a crossing there would show as ``|L(-1)|`` (checked in tests/test_frozen.py)."""
