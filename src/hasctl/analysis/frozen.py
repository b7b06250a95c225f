"""A strategy's controller with its gains frozen, as an LTI system, and its robustness.

The robustness standard of the comparison (docs/assumptions.md, "Evaluation
protocol") asks every strategy to meet the same loop-at-a-time requirement (gain and
phase margin) at **every frozen gain set it can reach**. This module provides

- :class:`FrozenGains`: the position PID gains of both loops and, when the force
  loops are on, the force PID gains of both actuators, all fixed;
- :func:`frozen_loop` / :func:`frozen_margins`: the loop broken at ``u_sv`` or ``u_m``
  with everything else closed (the other actuator's position loop **and both force
  loops**: Figure 5's ``e_fs = (F_s + F_m)/2 - F_s``, ``e_fm = (F_s + F_m)/2 - F_m``,
  each through ``C_f(s) = k_p + k_i/s + k_d s/(1 + s/omega_f)`` added to its
  actuator's input), built by direct matrix assembly on the linear plant (Eq. 4-15);
- :func:`reachable_gain_sets`: the gain sets a strategy can reach: its gains if it
  does not schedule; otherwise every corner of the ranges mapped through the
  scheduler's whole output universe ``K' in [0.1, 1.15]`` (Eq. 21, ``K = K_min +
  K' (K_max - K_min)``: 64 corners of the six position gains, each combined with the
  force gains all at their lowest and all at their highest reachable values), the
  centre, and Latin-hypercube interior points;
- :func:`robustness`: the worst gain margin, phase margin and sensitivity peak of each
  loop over those sets, and whether the requirement holds at all of them.

The universe ``[0.1, 1.15]`` is that of Tables 2 and 4's consequent sets; the
centroid of the five sets cannot actually reach its ends (the centroid of the outer
sets alone is 0.18 and 0.95), so the reachable set used here is a superset: the
standard errs on the safe side.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.gains import GainSet, discrete_pid_matrices, pid_matrices
from ..controllers.ranges import KPRIME_UNIVERSE
from .interconnect import is_stable
from .margins import margins_from_response

if TYPE_CHECKING:
    from collections.abc import Callable

    import control
    from numpy.typing import ArrayLike

    from ..controllers.lti import LoopControllers
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from .margins import LoopMargins
    from .requirements import Requirements

__all__ = ["FrozenGains", "frozen_gains", "frozen_loop", "frozen_margins",
           "neutral_controller_modes", "plant_visible_poles",
           "reachable_gain_sets", "robustness", "Robustness", "is_robust",
           "loop_frequency_function", "margin_grid", "equivalent_poles"]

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


def frozen_gains(strategy: Strategy) -> FrozenGains:
    """The gains a non-scheduling strategy runs with (force loops at ``K' = 0.5``).

    Parameters
    ----------
    strategy : Strategy
        Any strategy; for a scheduling one this is its mid-range point.

    Returns
    -------
    FrozenGains
        Position gains in SI units (Kp [A/m] or [V/m], Ki [A/(m s)] or
        [V/(m s)], Kd [A s/m] or [V s/m]) and the force loops' gains.
    """
    force = None
    if strategy.force_loop:
        force = _force_at(strategy.force, 0.5, 0.5)
    return FrozenGains(_own_controllers(strategy, strategy.gains), force, "fixed gains",
                       _own_force(strategy))


def _own_force(strategy):
    """``(SHA, EMA)`` own LTI force controllers of a strategy, or None when it has none."""
    fc = (getattr(strategy, "sha_force_controller", None),
          getattr(strategy, "ema_force_controller", None))
    return None if fc == (None, None) else fc


def _own_controllers(strategy, gains):
    """``gains`` with the loops that run the strategy's own LTI blocks replaced."""
    if not getattr(strategy, "has_lti", False):
        return gains
    from ..controllers.lti import LoopControllers
    return LoopControllers.of(gains, strategy.sha_controller, strategy.ema_controller,
                              strategy.name)


def _force_at(fp, k_sha: float, k_ema: float):
    def at(name, k):
        lo, hi = getattr(fp, name)
        return lo + k * (hi - lo)
    return (tuple(at(f"sha_{z}", k_sha) for z in ("kp", "ki", "kd")),
            tuple(at(f"ema_{z}", k_ema) for z in ("kp", "ki", "kd")), fp.omega_d)


def reachable_gain_sets(strategy: Strategy, n_interior: int = 16, seed: int = 20231576
                        ) -> list[FrozenGains]:
    """Every frozen gain set the standard checks for a strategy (module docstring).

    Parameters
    ----------
    strategy : Strategy
        The strategy (its gains [A/m, ...], ranges and force ranges).
    n_interior : int
        Latin-hypercube interior points of a scheduled strategy (all twelve ``K'``
        drawn independently in the universe).
    seed : int
        Seed of the interior points.

    Returns
    -------
    list of FrozenGains
        One set for a fixed-gain strategy; ``64 x (2 or 1) + 1 + n_interior`` for a
        scheduled one.
    """
    if not strategy.fuzzy:
        return [frozen_gains(strategy)]
    lo_k, hi_k = KPRIME_UNIVERSE
    r = strategy.ranges
    out = []

    def position(ks):     # ks: six K' values (sha kp, ki, kd, ema kp, ki, kd)
        return r.gains_at(ks[:3], ks[3:])

    force_corners = [(lo_k, lo_k), (hi_k, hi_k)] if strategy.force_loop else [None]
    for ks in itertools.product((lo_k, hi_k), repeat=6):
        for fc in force_corners:
            force = None if fc is None else _force_at(strategy.force, *fc)
            tag = "".join("+" if k == hi_k else "-" for k in ks)
            ftag = "" if fc is None else (" force " + ("max" if fc[0] == hi_k else "min"))
            out.append(FrozenGains(_own_controllers(
                strategy, _with_corners(position(ks), strategy.gains)), force,
                f"K' corner {tag}{ftag}", _own_force(strategy)))
    mid = 0.5 * (lo_k + hi_k)
    out.append(FrozenGains(_own_controllers(strategy,
                                            _with_corners(position((mid,) * 6),
                                                          strategy.gains)),
                           _force_at(strategy.force, mid, mid) if strategy.force_loop
                           else None, "centre", _own_force(strategy)))
    rng = np.random.default_rng(seed)
    n = int(n_interior)
    if n > 0:
        # Latin hypercube in 12 dimensions: one stratum per point and dimension
        u = (np.argsort(rng.random((12, n)), axis=1).T + rng.random((n, 12))) / n
        ks_all = lo_k + u * (hi_k - lo_k)
        for j, ks in enumerate(ks_all):
            force = None
            if strategy.force_loop:
                fp = strategy.force
                force = (tuple(_lerp(getattr(fp, f"sha_{z}"), ks[6 + i])
                               for i, z in enumerate(("kp", "ki", "kd"))),
                         tuple(_lerp(getattr(fp, f"ema_{z}"), ks[9 + i])
                               for i, z in enumerate(("kp", "ki", "kd"))), fp.omega_d)
            out.append(FrozenGains(_own_controllers(
                strategy, _with_corners(position(ks[:6]), strategy.gains)), force,
                f"interior {j}", _own_force(strategy)))
    return out


def _lerp(pair, k):
    lo, hi = pair
    return lo + k * (hi - lo)


def _with_corners(g: GainSet, base: GainSet) -> GainSet:
    """``g`` with the derivative corners of ``base`` (the ranges carry kp, ki, kd only)."""
    return dataclasses.replace(
        g, sha=dataclasses.replace(g.sha, omega_d=base.sha.omega_d),
        ema=dataclasses.replace(g.ema, omega_d=base.ema.omega_d))


def _controller(fg: FrozenGains, dt: float | None = None):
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
        if hasattr(act, "kp"):
            A, B, C, D = block(act.kp, act.ki, act.kd, act.omega_d)
            rows = np.array([_measurement_row(k, "e")])
        else:                       # a user's LTI block (hasctl.controllers.lti)
            lti: Any = act
            A, B, C, D = _lti_block(lti, dt)
            rows = np.array([_measurement_row(k, i) for i in lti.inputs])
        blocks.append((A, B @ rows, [(k, C[0], D[0] @ rows)]))
    fc = fg.force_controllers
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
    with ``dt`` [s] discretised with a zero-order hold (``control.c2d``, ``"zoh"``: the
    engine holds each command over the sample)."""
    A = np.asarray(lin.A, dtype=float)
    B = np.asarray(lin.B, dtype=float)
    labels = list(lin.state_labels)
    ins = list(lin.input_labels)
    n = A.shape[0]
    ixs, ixm, ixc = labels.index("x_s"), labels.index("x_m"), labels.index("x_c")
    Cy = np.zeros((len(_MEASURED), n))
    Cy[4, labels.index("v_s")] = 1.0
    Cy[5, labels.index("v_m")] = 1.0
    Cy[0, ixs] = 1.0
    Cy[1, ixm] = 1.0
    Cy[2, ixs], Cy[2, ixc] = params.sha.connection_stiffness, -params.sha.connection_stiffness
    Cy[3, ixm], Cy[3, ixc] = params.ema.connection_stiffness, -params.ema.connection_stiffness
    Bu = B[:, [ins.index("u_sv"), ins.index("u_m")]]
    if dt is not None:
        import control
        Pd = control.c2d(control.ss(A, Bu, Cy, np.zeros((len(_MEASURED), 2))), dt,
                         method="zoh")
        A, Bu = np.asarray(Pd.A, dtype=float), np.asarray(Pd.B, dtype=float)
    return A, Bu, Cy


def frozen_loop(lin: control.StateSpace, params: HASParameters, fg: FrozenGains,
                loop: str = "sha", dt: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """The loop broken at one plant input with everything else closed.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (:meth:`hasctl.plant.Plant.linear`; SI units).
    params : HASParameters
        Its parameters (the connection stiffnesses give the measured forces [N]).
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
    Ak, Bk, Ck, Dk = _controller(fg, dt)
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


def frozen_margins(lin: control.StateSpace, params: HASParameters, fg: FrozenGains,
                   loop: str = "sha", w: np.ndarray | None = None, quick: bool = True,
                   dt: float | None = None) -> LoopMargins:
    """Loop-at-a-time margins of one frozen gain set.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (SI).
    params : HASParameters
        Its parameters.
    fg : FrozenGains
        The frozen controller.
    loop : {"sha", "ema"}
        Broken loop.
    w : ndarray, optional
        Frequency grid [rad/s].
    quick : bool
        Coarser default grid.
    dt : float, optional
        Sample period [s]: margins of the discrete-time loop as implemented (default
        grid up to the Nyquist frequency, :func:`margin_grid`); None: continuous.

    Returns
    -------
    LoopMargins
        With ``stable`` from the closed-loop poles.
    """
    A, b, c, d, A_cl = frozen_loop(lin, params, fg, loop, dt)
    w = margin_grid(dt, quick) if w is None else w
    return margins_from_response(loop_frequency_function(A, b, c, d, dt), w,
                                 name=f"{loop} ({fg.label})", quick=quick,
                                 poles=plant_visible_poles(A_cl, fg, dt))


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
    from .frequency import log_grid
    from .margins import N_FULL, N_QUICK, W_MAX, W_MIN
    top = W_MAX if dt is None else MARGIN_GRID_NYQUIST_FRACTION * math.pi / dt
    return log_grid(W_MIN, top, N_QUICK if quick else N_FULL)


MARGIN_GRID_NYQUIST_FRACTION = 0.999
"""Top of a discrete loop's margin grid as a fraction of the Nyquist frequency [-]: at
``pi/dt`` itself ``L`` is real, where the sign test of a phase crossover has no side to
change to; a crossing there would show as ``|L(-1)|`` (checked in tests/test_frozen.py)."""


@dataclass(frozen=True)
class Robustness:
    """Worst-case margins of a strategy over its reachable frozen gain sets.

    Attributes
    ----------
    worst : dict
        ``{"sha"|"ema": {"gain_margin_db", "phase_margin_deg", "sensitivity_peak",
        "worst_gain_margin_at", "worst_phase_margin_at"}}``: gain margin [dB],
        phase margin [deg], sensitivity peak Ms [-] and the gain sets where the
        worst margins occur.
    n_sets : int
        Gain sets checked.
    all_stable : bool
        Every closed loop strictly stable.
    meets : bool
        Every loop of every set meets the requirement (and is stable).
    sample_time_s : float or None
        The loop the margins are of: discrete-time at this period [s], or None for
        continuous-time.
    """

    worst: dict
    n_sets: int
    all_stable: bool
    meets: bool
    sample_time_s: float | None = None

    def to_dict(self) -> dict:
        """JSON-ready (infinite margins as None)."""
        def clean(v):
            return None if isinstance(v, float) and not math.isfinite(v) else v
        return {"n_gain_sets": self.n_sets, "all_stable": self.all_stable,
                "meets_requirement": self.meets, "sample_time_s": self.sample_time_s,
                **{k: {q: clean(v) for q, v in d.items()} for k, d in self.worst.items()}}


def robustness(strategy: Strategy, params: HASParameters, options: PlantOptions | None = None,
               requirements: Requirements | None = None, n_interior: int = 16,
               w: np.ndarray | None = None) -> Robustness:
    """Worst-case loop-at-a-time margins over every frozen gain set a strategy can reach.

    Parameters
    ----------
    strategy : Strategy
        The strategy.
    params : HASParameters
        Plant parameters (SI).
    options : PlantOptions, optional
        Plant options.
    requirements : Requirements, optional
        Default GM >= 6 dB, PM >= 45 deg
        (:data:`hasctl.analysis.requirements.DEFAULT_REQUIREMENTS`).
    n_interior : int
        Interior points of a scheduled strategy.
    w : ndarray, optional
        Frequency grid [rad/s] (default the quick margin grid, :func:`margin_grid`).

    Returns
    -------
    Robustness
        Of the loop the requirements name (``requirements.sample_time_s``: the
        discrete-time loop as implemented at that period, by default the 10 kHz loop;
        None: the continuous-time loop).
    """
    from ..plant import Plant
    from .requirements import DEFAULT_REQUIREMENTS
    req = DEFAULT_REQUIREMENTS if requirements is None else requirements
    dt = req.sample_time_s
    lin = (Plant(params) if options is None else Plant(params, options)).linear()
    sets = reachable_gain_sets(strategy, n_interior)
    worst: dict[str, dict[str, Any]] = {
        k: {"gain_margin_db": math.inf, "phase_margin_deg": math.inf, "sensitivity_peak": 0.0,
            "worst_gain_margin_at": "", "worst_phase_margin_at": ""} for k in _LOOPS}
    all_stable = True
    meets = True
    for fg in sets:
        for loop in _LOOPS:
            m = frozen_margins(lin, params, fg, loop, w=w, dt=dt)
            wk = worst[loop]
            gm = m.gain_margin_db if math.isfinite(m.gain_margin_db) else math.inf
            if gm < wk["gain_margin_db"]:
                wk["gain_margin_db"], wk["worst_gain_margin_at"] = gm, fg.label
            if m.phase_margin_deg < wk["phase_margin_deg"]:
                wk["phase_margin_deg"], wk["worst_phase_margin_at"] = m.phase_margin_deg, \
                    fg.label
            wk["sensitivity_peak"] = max(wk["sensitivity_peak"], m.sensitivity_peak)
            stable = bool(m.stable)
            all_stable &= stable
            meets &= stable and gm >= req.gain_margin_db and \
                m.phase_margin_deg >= req.phase_margin_deg
    return Robustness(worst, len(sets), all_stable, meets, dt)


def is_robust(strategy: Strategy, lin: control.StateSpace, params: HASParameters,
              requirements: Requirements, n_interior: int = 0, w: np.ndarray | None = None) -> bool:
    """True if every reachable frozen gain set meets the requirement (stops at the first
    failure: the tuning constraint).

    Parameters
    ----------
    strategy : Strategy
        Candidate.
    lin : control.StateSpace
        Coupled linear plant (SI).
    params : HASParameters
        Its parameters.
    requirements : Requirements
        GM [dB] and PM [deg] limits, and the loop they are read on
        (``sample_time_s``: discrete at that period [s], or None: continuous).
    n_interior : int
        Interior points (corners and centre always).
    w : ndarray, optional
        Frequency grid [rad/s] (default :func:`margin_grid`, quick).

    Returns
    -------
    bool
    """
    dt = requirements.sample_time_s
    w = margin_grid(dt, True) if w is None else w
    for fg in reachable_gain_sets(strategy, n_interior):
        for loop in _LOOPS:
            A, b, c, d, A_cl = frozen_loop(lin, params, fg, loop, dt)
            if not is_stable(plant_visible_poles(A_cl, fg, dt)):
                return False
            m = margins_from_response(loop_frequency_function(A, b, c, d, dt), w, quick=True)
            if not (m.gain_margin_db >= requirements.gain_margin_db
                    and m.phase_margin_deg >= requirements.phase_margin_deg):
                return False
    return True
