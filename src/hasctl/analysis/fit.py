"""A rational model fitted to frequency-response data: vector fitting, in continuous time
or, for a sampled loop, in discrete time through the bilinear map.

Method (docs/frequency_response.md, 'Fitted model'):

- **Vector fitting** (Gustavsen & Semlyen 1999, with the relaxed non-triviality condition
  of Gustavsen 2006): the model ``f(s) = sum_n r_n / (s - a_n) + d`` (poles real or in
  conjugate pairs, a constant ``d``: proper, not strictly). Each iteration solves one
  linear least-squares problem for a scaling function
  ``sigma(s) = sum_n c_n / (s - a_n) + c_0`` with ``sigma f`` rational on the same poles,
  and relocates the poles to the zeros of ``sigma`` (the eigenvalues of
  ``A - b c^T / c_0``) - the linearised Sanathanan-Koerner (1963) iteration in a
  partial-fraction basis, which keeps the problem well conditioned at any order. Unstable
  poles are reflected into the left half plane (``a -> -conj(a)``) every iteration, so
  the model is **stable by construction**; ``reflected`` counts the reflections of the
  last iteration (non-zero when the data asked for an unstable pole: then the fit error
  says what that costs). A last least-squares step finds ``r_n`` and ``d`` with the poles
  fixed. Weights: ``"relative"`` (``1/|f_i|``: the residual is the relative error, i.e.
  the error in dB and degrees to first order) or, for a loop transfer ``L``, ``"loop"``
  (``1/(|L_i| |1 + L_i|)``: the relative error of the closed loop, since
  ``dT/T = S dL/L``; it spends the model's order near the crossovers, where the margins
  are read, rather than where ``|L|`` is far from 1). Frequencies are scaled by their
  geometric mean.
- **Discrete time** (``dt`` given: the loop as sampled): the data at ``omega`` are data of
  ``F(w)`` at ``w = j nu``, ``nu = (2/dt) tan(omega dt / 2)``, under the bilinear map
  ``w = (2/dt)(z - 1)/(z + 1)`` (``z = e^{j omega dt}`` maps to the imaginary axis of
  ``w``, exactly). The continuous fit ``F(w)`` is mapped back with
  ``control.c2d(..., "tustin")``: the discrete model ``H(z) = F((2/dt)(z - 1)/(z + 1))``
  has the same order, matches the data exactly as ``F`` does at ``nu``, and is stable
  (``|z| < 1``) exactly when ``F``'s poles are in the left half plane. Fitting in ``z``
  directly would put every pole and datum within ``omega dt <= 0.63`` of ``z = 1``, where
  polynomial and partial-fraction bases in ``z`` are badly conditioned.
- **Model-order report** (:func:`order_report`): the fit error against the order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError

if TYPE_CHECKING:
    from collections.abc import Iterable

    from numpy.typing import ArrayLike

    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from .margins import LoopMargins

__all__ = ["FrdFit", "fit_frd", "order_report", "vector_fit", "fitted_margins",
           "MAX_ORDER", "WEIGHTS"]

MAX_ORDER = 40
"""Highest order :func:`fit_frd` accepts [-]."""


def _basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Real partial-fraction basis at ``s`` (columns): ``1/(s - a)`` for a real pole;
    ``1/(s - a) + 1/(s - a*)`` and ``j/(s - a) - j/(s - a*)`` for a pair (``Im a > 0``)."""
    cols = []
    for a in poles:
        if a.imag == 0.0:
            cols.append(1.0 / (s - a.real))
        else:
            p, q = 1.0 / (s - a), 1.0 / (s - np.conj(a))
            cols.append(p + q)
            cols.append(1j * p - 1j * q)
    return np.column_stack(cols)


def _realisation(poles: np.ndarray, coef: np.ndarray):
    """Real block-diagonal ``(A, b, c)`` of ``sum coef . basis``: a pair ``a = a' + j a''``
    with coefficients ``(c', c'')`` is ``[[a', -a''], [a'', a']]``, ``b = (1, 0)``,
    ``c = (2 c', -2 c'')``."""
    n = len(coef)
    A, b, c = np.zeros((n, n)), np.zeros(n), np.zeros(n)
    i = 0
    for a in poles:
        if a.imag == 0.0:
            A[i, i], b[i], c[i] = a.real, 1.0, coef[i]
            i += 1
        else:
            A[i:i + 2, i:i + 2] = [[a.real, -a.imag], [a.imag, a.real]]
            b[i] = 1.0
            c[i], c[i + 1] = 2.0 * coef[i], -2.0 * coef[i + 1]
            i += 2
    return A, b, c


def _pack(z: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Poles as the basis wants them: reals, and one of each conjugate pair (Im > 0)."""
    out = []
    for x in z:
        if abs(x.imag) <= tol * max(abs(x), 1e-300):
            out.append(complex(x.real, 0.0))
        elif x.imag > 0:
            out.append(complex(x))
    return np.array(out, dtype=complex)


def _initial_poles(order: int, w_lo: float, w_hi: float) -> np.ndarray:
    """Gustavsen & Semlyen's start: pairs ``-beta/100 + j beta``, ``beta`` log-spaced over
    the band; a real pole at ``-w_lo`` for an odd order."""
    n_pairs = order // 2
    beta = np.geomspace(w_lo, w_hi, n_pairs) if n_pairs else np.array([])
    p = [complex(-b / 100.0, b) for b in beta]
    if order % 2:
        p.append(complex(-w_lo, 0.0))
    return np.array(p, dtype=complex)


def vector_fit(s: np.ndarray, f: np.ndarray, order: int, weight: np.ndarray | None = None,
               iterations: int = 30, tol: float = 1e-12) -> dict:
    """Vector fitting of ``f(s)`` with ``order`` poles and a constant (module docstring).

    Parameters
    ----------
    s : ndarray of complex
        Points on the imaginary axis ``j nu`` [rad/s] (any scale; scaled internally).
    f : ndarray of complex
        Data at ``s``.
    order : int
        Number of poles [-].
    weight : ndarray, optional
        Least-squares weights (default relative, ``1/|f|``).
    iterations : int
        Pole relocations at most [-].
    tol : float
        Stop when the poles move by less than this, relative [-].

    Returns
    -------
    dict
        ``poles`` (all, conjugates included) [rad/s], ``A``, ``b``, ``c``, ``d`` (the
        real realisation ``c (sI - A)^-1 b + d``), ``iterations``, ``reflected``.
    """
    s = np.asarray(s, dtype=complex)
    f = np.asarray(f, dtype=complex)
    wt = 1.0 / np.abs(f) if weight is None else np.asarray(weight, dtype=float)
    scale = float(np.exp(np.mean(np.log(np.abs(s.imag)))))
    sn = s / scale
    nu = np.abs(sn.imag)
    poles = _initial_poles(order, float(nu.min()), float(nu.max()))
    m = len(sn)
    reflected, done = 0, 0
    for it in range(1, iterations + 1):
        done = it
        phi = _basis(sn, poles)
        n = phi.shape[1]
        # sum r phi + d - f (sum c phi + c0) = 0, weighted; relaxation:
        # Re sum_i (sum c phi_i + c0) = m (Gustavsen 2006, Eq. 8)
        left = np.hstack([phi, np.ones((m, 1))]) * wt[:, None]
        right = -(phi * f[:, None]) * wt[:, None]
        right0 = -(f * wt)[:, None]
        Mc = np.hstack([left, right, right0])
        rows = np.vstack([Mc.real, Mc.imag])
        relax = np.zeros((1, Mc.shape[1]))
        relax[0, n + 1:] = np.concatenate([np.sum(phi, axis=0).real, [m]])
        big = np.vstack([rows, relax * np.sqrt(np.sum(np.abs(f * wt) ** 2)) / m])
        rhs = np.zeros(big.shape[0])
        rhs[-1] = np.sqrt(np.sum(np.abs(f * wt) ** 2))
        colnorm = np.linalg.norm(big, axis=0)
        colnorm[colnorm == 0] = 1.0
        x = np.linalg.lstsq(big / colnorm, rhs, rcond=None)[0] / colnorm
        c, c0 = x[n + 1:2 * n + 1], x[2 * n + 1]
        if abs(c0) < 1e-8:
            c0 = 1e-8 if c0 >= 0 else -1e-8
        A, b, cv = _realisation(poles, c)
        z = np.linalg.eigvals(A - np.outer(b, cv) / c0)
        reflected = int(np.sum(z.real > 0))
        z = np.where(z.real > 0, -z.real + 1j * z.imag, z)
        new = _pack(z)
        moved = (len(new) == len(poles) and np.max(
            np.abs(np.sort_complex(new) - np.sort_complex(poles)) / np.abs(np.sort_complex(new)))
            < tol)
        poles = new
        if moved:
            break
    phi = _basis(sn, poles)
    Mc = np.hstack([phi, np.ones((m, 1))]) * wt[:, None]
    rows = np.vstack([Mc.real, Mc.imag])
    rhs = np.concatenate([(f * wt).real, (f * wt).imag])
    x = np.linalg.lstsq(rows, rhs, rcond=None)[0]
    A, b, cv = _realisation(poles, x[:-1])
    # back to unscaled s: A -> scale A, b -> scale b (c (sn - An)^-1 b = c (s - A)^-1 scale b)
    full = np.concatenate([[p, np.conj(p)] if p.imag else [p] for p in poles]) * scale
    return {"poles": full, "A": A * scale, "b": b * scale, "c": cv, "d": float(x[-1]),
            "iterations": done, "reflected": reflected}


@dataclass
class FrdFit:
    """A rational fit of frequency-response data (:func:`fit_frd`).

    Attributes
    ----------
    order : int
        Number of poles [-].
    dt : float or None
        Sample period [s] of the discrete model (None: continuous).
    ss : control.StateSpace
        The model (discrete with ``dt`` when given), a real block-diagonal realisation.
    tf : control.TransferFunction
        The same model as a transfer function (coefficients are ill-conditioned for poles
        clustered near ``z = 1``: evaluate :attr:`ss` or :meth:`response` instead).
    poles : ndarray of complex
        Poles: ``s`` [rad/s] (continuous), ``z`` [-] (discrete).
    poles_rad_s : ndarray of complex
        Equivalent continuous poles [rad/s] (``log(z)/dt`` when discrete).
    omega : ndarray
        Fitted frequencies [rad/s].
    data : ndarray of complex
        Fitted data.
    error_db, error_deg : ndarray
        ``20 log10 |H_fit / H|`` [dB] and ``angle(H_fit / H)`` [deg] per frequency.
    stable : bool
        All poles in the open left half plane / inside the unit circle.
    reflected : int
        Unstable poles reflected in the last iteration [-].
    iterations : int
        Pole relocations run [-].
    """

    order: int
    dt: float | None
    ss: Any
    tf: Any
    poles: np.ndarray
    poles_rad_s: np.ndarray
    omega: np.ndarray
    data: np.ndarray
    error_db: np.ndarray
    error_deg: np.ndarray
    stable: bool
    reflected: int
    iterations: int
    _w_model: dict | None = None

    def response(self, omega: ArrayLike) -> np.ndarray:
        """The model at ``omega`` [rad/s] (``z = e^{j omega dt}`` when discrete) [-]."""
        w = np.asarray(omega, dtype=float)
        m = self._w_model
        if m is None:
            raise ParameterError("this fit holds no model; allowed a fit from fit_frd")
        nu = w if self.dt is None else 2.0 / self.dt * np.tan(w * self.dt / 2.0)
        eye = np.eye(m["A"].shape[0])
        return np.array([m["c"] @ np.linalg.solve(1j * x * eye - m["A"], m["b"]) + m["d"]
                         for x in nu])

    @property
    def rms_error_db(self) -> float:
        """RMS of :attr:`error_db` [dB]."""
        return float(np.sqrt(np.mean(self.error_db ** 2)))

    def to_dict(self) -> dict:
        """JSON-ready: ``order``, ``dt``, ``num``, ``den`` (highest power first, in ``z``
        when discrete), ``poles_rad_s`` (``[re, im]``), ``fit_error_db``,
        ``fit_error_deg`` (per frequency), ``rms_error_db``, ``max_error_db``,
        ``max_error_deg``, ``stable``, ``reflected``, ``response`` (the model at the
        data's frequencies: ``magnitude_db``, ``phase_deg``)."""
        r = self.response(self.omega)
        num = np.asarray(self.tf.num[0][0], dtype=float)
        den = np.asarray(self.tf.den[0][0], dtype=float)
        return {"order": self.order, "dt": self.dt, "num": num.tolist(), "den": den.tolist(),
                "poles_rad_s": [[float(p.real), float(p.imag)] for p in self.poles_rad_s],
                "frequency_rad_s": self.omega.tolist(),
                "fit_error_db": self.error_db.tolist(), "fit_error_deg": self.error_deg.tolist(),
                "rms_error_db": self.rms_error_db,
                "max_error_db": float(np.max(np.abs(self.error_db))),
                "max_error_deg": float(np.max(np.abs(self.error_deg))),
                "stable": self.stable, "reflected": self.reflected,
                "response": {"magnitude_db": (20 * np.log10(np.abs(r))).tolist(),
                             "phase_deg": np.degrees(np.unwrap(np.angle(r))).tolist()}}


def _frd_data(data) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(data, tuple) and len(data) == 2:
        w, h = (np.asarray(x) for x in data)
    else:
        w = np.asarray(data.omega, dtype=float)
        h = np.asarray(data.frdata if hasattr(data, "frdata") else data.fresp)
        if h.ndim == 3:
            if h.shape[:2] != (1, 1):
                raise ParameterError(f"frequency response data of shape {h.shape[:2]} "
                                     "(outputs, inputs); allowed a SISO response (1, 1)")
            h = h[0, 0]
    w = np.asarray(w, dtype=float)
    h = np.asarray(h, dtype=complex)
    if w.shape != h.shape or w.ndim != 1:
        raise ParameterError(f"{w.size} frequencies and {h.size} responses; allowed as many "
                             "of each")
    if not np.all(np.isfinite(w)) or np.any(w <= 0) or not np.all(np.isfinite(h)):
        raise ParameterError("frequency response data: frequencies must be finite and > 0 "
                             "rad/s, responses finite; allowed finite data")
    return w, h


WEIGHTS = ("relative", "loop")
"""Named least-squares weightings of :func:`fit_frd` (module docstring)."""


def fit_frd(data: Any, order: int, dt: float | None = None, weight: str | np.ndarray = "relative",
            iterations: int = 30) -> FrdFit:
    """Fit a stable rational model of ``order`` poles to frequency-response data.

    Parameters
    ----------
    data : control.FrequencyResponseData or (omega, response)
        SISO data; ``omega`` [rad/s], ascending, > 0.
    order : int
        Number of poles, 1..:data:`MAX_ORDER` [-].
    dt : float, optional
        Sample period [s]: a discrete-time model (module docstring); every frequency must
        be below the Nyquist frequency ``pi/dt``. None: continuous.
    weight : {"relative", "loop"} or ndarray
        Least-squares weights: relative ``1/|H|`` (default), ``"loop"``
        ``1/(|H| |1 + H|)`` (module docstring), or one per frequency.
    iterations : int
        Vector-fitting iterations at most [-].

    Returns
    -------
    FrdFit
    """
    import control

    from ..errors import check_real
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or \
            not 1 <= order <= MAX_ORDER:
        raise ParameterError(f"fit order = {order!r} is not allowed; allowed an integer in "
                             f"[1, {MAX_ORDER}]")
    order = int(order)
    w, h = _frd_data(data)
    if 2 * len(w) < 2 * order + 1:
        raise ParameterError(f"fit order = {order} needs at least {order + 1} frequencies; "
                             f"the data have {len(w)}; allowed order <= {max(len(w) - 1, 0)}")
    if dt is not None:
        check_real("dt", dt, "s", low=0.0)
        if np.max(w) >= math.pi / dt:
            raise ParameterError(f"frequency {np.max(w):g} rad/s is at or above the Nyquist "
                                 f"frequency pi/dt = {math.pi / dt:g} rad/s; allowed below")
        nu = 2.0 / dt * np.tan(w * dt / 2.0)
    else:
        nu = w
    if isinstance(weight, str):
        from ..errors import check_choice
        check_choice("fit weight", weight, WEIGHTS)
        wt = 1.0 / np.abs(h) if weight == "relative" else 1.0 / (np.abs(h) * np.abs(1.0 + h))
    else:
        wt = np.asarray(weight, dtype=float)
        if wt.shape != w.shape or not np.all(np.isfinite(wt)) or np.any(wt <= 0):
            raise ParameterError(f"fit weight: {wt.size} values; allowed one finite positive "
                                 f"weight per frequency ({w.size})")
    vf = vector_fit(1j * nu, h, order, wt, iterations)
    A, b, c, d = vf["A"], vf["b"][:, None], vf["c"][None, :], np.array([[vf["d"]]])
    sys_w = control.ss(A, b, c, d)
    if dt is None:
        model = sys_w
        poles = vf["poles"]
        poles_s = poles
    else:
        model = control.c2d(sys_w, dt, method="tustin")
        ws = vf["poles"]
        poles = (1.0 + ws * dt / 2.0) / (1.0 - ws * dt / 2.0)
        poles_s = np.log(poles.astype(complex)) / dt
    Am, Bm, Cm, Dm = (np.asarray(x, dtype=float) for x in (model.A, model.B, model.C,
                                                          model.D))
    den = np.real(np.poly(poles))
    # C (xI - A)^-1 B + D = (det(xI - A + BC) - det(xI - A)) / det(xI - A) + D
    num = np.real(np.poly(np.linalg.eigvals(Am - Bm @ Cm))) - den + Dm[0, 0] * den
    num = np.trim_zeros(np.where(np.abs(num) < 1e-14 * np.max(np.abs(num)), 0.0, num), "f")
    tf = control.tf(num, den) if dt is None else control.tf(num, den, dt)
    fit = FrdFit(order=order, dt=dt, ss=model, tf=tf, poles=poles, poles_rad_s=poles_s,
                 omega=w, data=h, error_db=np.zeros(0), error_deg=np.zeros(0),
                 stable=bool(np.all(vf["poles"].real < 0)), reflected=vf["reflected"],
                 iterations=vf["iterations"],
                 _w_model={"A": A, "b": vf["b"], "c": vf["c"], "d": vf["d"]})
    ratio = fit.response(w) / h
    fit.error_db = 20 * np.log10(np.abs(ratio))
    fit.error_deg = np.degrees(np.angle(ratio))
    return fit


def order_report(data: Any, orders: Iterable[int] = range(1, 13), dt: float | None = None,
                 weight: str | np.ndarray = "relative") -> list:
    """The fit error against the model order.

    Parameters
    ----------
    data : control.FrequencyResponseData or (omega, response)
        SISO data.
    orders : iterable of int
        Orders tried [-].
    dt : float, optional
        Sample period [s] (discrete fits).
    weight : {"relative", "loop"} or ndarray
        As :func:`fit_frd`.

    Returns
    -------
    list of dict
        Per order: ``order``, ``rms_error_db``, ``max_error_db``, ``max_error_deg``,
        ``stable``, ``reflected``.
    """
    w, _ = _frd_data(data)
    rows = []
    for n in orders:
        if n + 1 > len(w):
            break
        f = fit_frd(data, n, dt, weight)
        rows.append({"order": n, "rms_error_db": f.rms_error_db,
                     "max_error_db": float(np.max(np.abs(f.error_db))),
                     "max_error_deg": float(np.max(np.abs(f.error_deg))),
                     "stable": f.stable, "reflected": f.reflected})
    return rows


def fitted_margins(fit: FrdFit, name: str = "fitted loop") -> LoopMargins:
    """Margins [dB, deg], crossovers [rad/s] and sensitivity peak [-] of a fitted loop
    ``L`` (negative feedback), by :func:`hasctl.analysis.margins.margins_from_response` on
    a grid to just below the Nyquist frequency (discrete) or over the data's band widened
    10 times at each end (continuous).

    Parameters
    ----------
    fit : FrdFit
        A fitted loop transfer.
    name : str
        Label.

    Returns
    -------
    LoopMargins
        Closed-loop stability from the poles of ``L/(1 + L)`` (``log(z)/dt`` when
        discrete).
    """
    from .frozen import MARGIN_GRID_NYQUIST_FRACTION
    from .margins import N_FULL, margins_from_response
    if fit.dt is not None:
        w = np.geomspace(1e-2, MARGIN_GRID_NYQUIST_FRACTION * np.pi / fit.dt, N_FULL)
    else:
        w = np.geomspace(fit.omega.min() / 10.0, fit.omega.max() * 10.0, N_FULL)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (fit.ss.A, fit.ss.B, fit.ss.C,
                                                      fit.ss.D))
    Acl = A - B @ C / (1.0 + D[0, 0])
    z = np.linalg.eigvals(Acl)
    poles = z if fit.dt is None else np.log(z.astype(complex)) / fit.dt
    return margins_from_response(fit.response, w, name=name, poles=poles)


def loop_fit_record(loop: str, omega: ArrayLike, response: ArrayLike, order: int,
                    strategy: Strategy, params: HASParameters, dt: float = 1e-4,
                    orders: Iterable[int] = range(1, 13)) -> dict:
    """The ``fit`` entry of ``hasctl sweep --fit``: a fitted loop against the discrete-time
    analysis of the same loop.

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point.
    omega : array_like
        Frequencies of the estimate [rad/s].
    response : array_like of complex
        The estimate ``L`` [-].
    order : int
        Fit order [-].
    strategy : Strategy
        The simulated strategy (a fixed-gain one has a discrete-time prediction).
    params : HASParameters
        Plant (SI).
    dt : float
        Loop sample period [s]: the fit is discrete-time with it.
    orders : iterable of int
        Orders of the model-order report [-].

    Returns
    -------
    dict
        :meth:`FrdFit.to_dict` plus ``weight``, ``margins`` (``fit``, ``discrete``: the
        :class:`~hasctl.analysis.margins.LoopMargins` dicts; ``discrete`` None for a
        scheduled strategy), ``margin_difference`` (fit - discrete: ``gain_margin_db``,
        ``phase_margin_deg``, ``sensitivity_peak``), ``order_report``.
    """
    data = (np.asarray(omega, dtype=float), np.asarray(response, dtype=complex))
    f = fit_frd(data, order, dt, weight="loop")
    rec = f.to_dict()
    mf = fitted_margins(f, name=f"{loop} (fitted, order {order})").to_dict()
    md = None
    if not strategy.fuzzy:
        from ..plant import Plant
        from ..plant.options import PlantOptions
        from .frozen import frozen_gains, frozen_loop, loop_frequency_function
        from .margins import N_FULL, margins_from_response
        from .sweep import discrete_closed_loop_poles, nyquist_grid
        # strategy_loop_response's loop, assembled once (the same numbers; it rebuilt the
        # sampled plant at every refinement step of the margin search)
        lin = Plant(params, PlantOptions()).linear()
        A, b, c, d, _ = frozen_loop(lin, params, frozen_gains(strategy), loop, dt)
        loop_fn = loop_frequency_function(A, b, c, d, dt)
        pure = not (strategy.force_loop or strategy.trajectory or strategy.feedforward)
        poles = None
        if pure:
            z = discrete_closed_loop_poles(strategy.gains, params, None, dt)
            poles = np.log(z.astype(complex)) / dt
        md = margins_from_response(
            lambda x: loop_fn(np.asarray(x, dtype=float)),
            nyquist_grid(dt, N_FULL), name=f"{loop} (discrete, dt = {dt:g} s)",
            poles=poles).to_dict()
    diff = None
    if md is not None:
        diff = {k: (None if mf[k] is None or md[k] is None else mf[k] - md[k])
                for k in ("gain_margin_db", "phase_margin_deg", "sensitivity_peak",
                          "gain_crossover_rad_s", "phase_crossover_rad_s")}
    orders = tuple(orders)
    rec.update(weight="loop", margins={"fit": mf, "discrete": md}, margin_difference=diff,
               order_report=order_report(data, orders, dt, weight="loop") if orders else [])
    return rec
