"""Your own position or force controller as a linear time-invariant (LTI) block.

:class:`LTIController` holds one loop's controller as a state-space realisation
``(A, B, C, D)``, continuous (``dt = None``) or discrete (``dt`` [s]), from the loop's
error and optional extra measurements to the loop's command:

- loop ``"sha"``: inputs ``e_s = x_ref - x_s`` [m] (then optionally ``F_s`` [N], ``v_s``
  [m/s]), output the valve current command [A];
- loop ``"ema"``: inputs ``e_m`` [m] (then optionally ``F_m`` [N], ``v_m`` [m/s]), output
  the motor voltage command [V];
- loop ``"sha_force"``: input the SHA's force error ``e_fs = (F_s + F_m)/2 - F_s`` [N]
  only (SISO), output the force-loop command ``u_11`` [A] (replacing the SHA's force PID);
- loop ``"ema_force"``: input ``e_fm = (F_s + F_m)/2 - F_m = -e_fs`` [N] only, output
  ``u_21`` [V] (replacing the EMA's force PID).

Build one with :func:`lti_controller` from a ``control.StateSpace`` or
``control.TransferFunction`` (or with :func:`controller_from_table` from a strategy
TOML ``[controllers.<loop>]`` table). Every controller is reduced to a minimal
realisation on construction (:func:`minimal_realisation`: uncontrollable or
unobservable states, e.g. a pole-zero cancellation, are removed and a
:class:`~hasctl.errors.HasctlWarning` says so; ``removed_states`` records how many).

In the compiled loop a continuous controller is discretised at the loop's sample
period by Tustin's method (:meth:`LTIController.discrete`); a discrete controller must
have ``dt`` equal to the loop period. docs/controllers.md explains the choices.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import HasctlWarning, ParameterError, check_file, shorten
from .loop_signals import CONTROLLER_LOOPS, FORCE_LOOP_SIGNALS, INPUTS, LOOP_SIGNALS
from .state_space import MINREAL_TOL, minimal_realisation  # noqa: F401  (old path)
from .state_space import tf_realisation as _tf_realisation

if TYPE_CHECKING:
    from collections.abc import Sequence

    import control
    from numpy.typing import ArrayLike

    from .gains import GainSet
    from .strategies import Strategy

__all__ = ["LTIController", "LoopControllers", "lti_controller", "controller_from_table",
           "minimal_realisation", "INPUTS", "LOOP_SIGNALS", "FORCE_LOOP_SIGNALS",
           "CONTROLLER_KEYS", "CONTROLLER_LOOPS"]

CONTROLLER_KEYS = ("num", "den", "dt", "ss", "A", "B", "C", "D", "inputs")
"""Keys of a ``[controllers.<loop>]`` table of a strategy TOML."""
DT_RTOL = 1e-9
"""Relative tolerance [-] on a discrete controller's ``dt`` against the loop period."""


def _tuple2(a):
    return tuple(tuple(float(v) for v in row) for row in np.asarray(a, dtype=float))


@dataclass(frozen=True)
class LTIController:
    """One loop's controller as a minimal state-space block (module docstring).

    Attributes
    ----------
    loop : {"sha", "ema", "sha_force", "ema_force"}
        The loop it commands (output [A] for the SHA valve current, [V] for the EMA
        motor voltage): a position loop (error [m]) or a force loop (force error [N],
        error-only).
    A, B, C, D : tuple of tuple of float
        Minimal realisation ``x' = A x + B w`` (or ``x[k+1] = A x[k] + B w[k]``),
        ``u = C x + D w``, ``w = [e, F, v][:m]`` in the order of ``inputs`` (SI units;
        ``w = [e_f]`` [N] for a force loop).
    dt : float or None
        None: continuous (discretised by Tustin at the loop period); otherwise the sample
        period [s] of a discrete controller (must equal the loop's).
    inputs : tuple of str
        ``("e",)`` (SISO) or ``("e", "F")``, ``("e", "v")``, ``("e", "F", "v")``
        (:data:`INPUTS`); a force loop's is ``("e",)``, its force error.
    removed_states : int
        States removed by :func:`minimal_realisation` when the controller was built.
    source : str
        Where it came from (for messages and provenance).
    """

    loop: str
    A: tuple
    B: tuple
    C: tuple
    D: tuple
    dt: float | None = None
    inputs: tuple = ("e",)
    removed_states: int = field(default=0, compare=False)
    source: str = field(default="", compare=False)

    def __post_init__(self):
        if self.loop not in CONTROLLER_LOOPS:
            raise ParameterError(f"controller loop = {shorten(self.loop)} is not allowed; "
                                 "allowed: 'sha', 'ema' (position), 'sha_force', "
                                 "'ema_force' (force)")
        inputs = tuple(self.inputs)
        if self.is_force and inputs != ("e",):
            raise ParameterError(
                f"controllers.{self.loop}.inputs = {shorten(list(inputs))} is not allowed; "
                "allowed: ['e'] (a force controller is error-only: its force error [N])")
        if not inputs or inputs[0] != "e" or any(i not in INPUTS for i in inputs) or \
                list(inputs) != sorted(inputs, key=INPUTS.index) or len(set(inputs)) != len(
                    inputs):
            raise ParameterError(
                f"controllers.{self.loop}.inputs = {shorten(list(inputs))} is not allowed; "
                "allowed: ['e'], ['e', 'F'], ['e', 'v'], ['e', 'F', 'v'] (error [m], own "
                "measured force [N], own measured velocity [m/s])")
        object.__setattr__(self, "inputs", inputs)
        a, b, c, d = (np.asarray(getattr(self, k), dtype=float) for k in "ABCD")
        n, m = a.shape[0] if a.ndim == 2 else -1, len(inputs)
        shapes = {"A": (n, n), "B": (n, m), "C": (1, n), "D": (1, m)}
        for key, arr in zip("ABCD", (a, b, c, d), strict=True):
            if arr.shape != shapes[key] or n < 0:
                raise ParameterError(
                    f"controllers.{self.loop}.{key} has shape {arr.shape}; allowed "
                    f"{shapes[key] if n >= 0 else '(n, n)'} for {n if n >= 0 else 'n'} states "
                    f"and {m} input(s) ({', '.join(inputs)}) -> 1 output")
            if not np.all(np.isfinite(arr)):
                raise ParameterError(f"controllers.{self.loop}.{key} has a non-finite entry; "
                                     "allowed: finite numbers")
            object.__setattr__(self, key, _tuple2(arr))
        if self.dt is not None:
            if isinstance(self.dt, bool) or not isinstance(self.dt, (int, float)) or \
                    not math.isfinite(self.dt) or self.dt <= 0:
                raise ParameterError(f"controllers.{self.loop}.dt = {shorten(self.dt)} s is "
                                     "not allowed; allowed: a finite period > 0 s (or none: "
                                     "continuous)")
            object.__setattr__(self, "dt", float(self.dt))

    @property
    def is_force(self) -> bool:
        """True for a force-loop controller (``"sha_force"``, ``"ema_force"``)."""
        return self.loop in FORCE_LOOP_SIGNALS

    @property
    def n_states(self) -> int:
        """Number of states of the (minimal) realisation."""
        return len(self.A)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` as float arrays (shapes (n, n), (n, m), (1, n), (1, m))."""
        n, m = self.n_states, len(self.inputs)
        return (np.array(self.A, dtype=float).reshape(n, n),
                np.array(self.B, dtype=float).reshape(n, m),
                np.array(self.C, dtype=float).reshape(1, n),
                np.array(self.D, dtype=float).reshape(1, m))

    def discrete(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The block run by the compiled loop at sample period ``dt``.

        Parameters
        ----------
        dt : float
            Loop sample period [s].

        Returns
        -------
        (Ad, Bd, Cd, Dd) : ndarray x 4
            ``x[k+1] = Ad x[k] + Bd w[k]``, ``u[k] = Cd x[k] + Dd w[k]``.

        Raises
        ------
        ParameterError
            A discrete controller whose ``dt`` differs from the loop period.

        Notes
        -----
        A continuous controller is discretised by Tustin's (bilinear) method,
        ``s = (2/dt)(z - 1)/(z + 1)`` (:func:`scipy.signal.cont2discrete`, ``"bilinear"``,
        as ``control.c2d(sys, dt, "tustin")``): stable poles stay stable, the DC gain is
        exact, and the phase error at the crossover (~ (omega dt)^2 / 12) is far below a
        zero-order hold's (~ omega dt / 2). docs/controllers.md.
        """
        A, B, C, D = self.matrices()
        if self.dt is not None:
            if abs(self.dt - dt) > DT_RTOL * dt:
                raise ParameterError(
                    f"controllers.{self.loop}.dt = {self.dt:g} s differs from the loop's "
                    f"sample period {dt:g} s; allowed: dt = {dt:g} s (or a continuous "
                    "controller, discretised by Tustin)")
            return A, B, C, D
        if self.n_states == 0:
            return A, B, C, D
        from scipy.signal import cont2discrete
        Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), dt, method="bilinear")
        return Ad, Bd, Cd, Dd

    def ss(self, name: str | None = None) -> control.StateSpace:
        """The controller as a named ``control.StateSpace`` for the linear analyses.

        Inputs ``e_s`` (``F_s``, ``v_s``) or ``e_m`` (...), output ``c_sv`` [A] or ``c_m`` [V]
        (the names :mod:`hasctl.analysis.interconnect` connects); a force controller: input
        ``e_fs`` or ``e_fm`` [N], output ``u_11`` [A] or ``u_21`` [V]
        (:data:`FORCE_LOOP_SIGNALS`).

        Parameters
        ----------
        name : str, optional
            System name (default ``"lti_<loop>"``).

        Returns
        -------
        control.StateSpace
            Continuous (the analyses are continuous-time).

        Raises
        ------
        ParameterError
            For a discrete controller.
        """
        import control
        if self.dt is not None:
            raise ParameterError(
                f"controllers.{self.loop} is discrete (dt = {self.dt:g} s); the continuous "
                "linear analyses take continuous controllers (use hasctl.analysis.sweep for "
                "the discrete loop)")
        sig = {**LOOP_SIGNALS, **FORCE_LOOP_SIGNALS}[self.loop]
        A, B, C, D = self.matrices()
        return control.ss(A, B, C, D, inputs=[sig[i] for i in self.inputs],
                          outputs=[sig["u"]], name=name or f"lti_{self.loop}")

    def freqresp(self, w: ArrayLike) -> np.ndarray:
        """``C(j w)`` from the error [A/m or V/m; A/N or V/N for a force loop] at ``w`` [rad/s].

        Parameters
        ----------
        w : array_like
            Frequencies [rad/s].

        Returns
        -------
        ndarray of complex
            The error channel's response (a discrete controller at ``z = exp(j w dt)``).
        """
        A, B, C, D = self.matrices()
        w = np.asarray(w, dtype=float)
        z = np.exp(1j * w * self.dt) if self.dt is not None else 1j * w
        n = self.n_states
        out = np.empty(w.shape, dtype=complex)
        for k, zk in np.ndenumerate(z):
            x = np.linalg.solve(zk * np.eye(n) - A, B[:, 0]) if n else np.zeros(0)
            out[k] = (C @ x)[0] + D[0, 0] if n else D[0, 0]
        return out

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict: ``A, B, C, D`` (lists), ``inputs``, ``dt`` when discrete."""
        out: dict[str, Any] = {"A": [list(r) for r in self.A], "B": [list(r) for r in self.B],
               "C": [list(r) for r in self.C], "D": [list(r) for r in self.D],
               "inputs": list(self.inputs)}
        if self.dt is not None:
            out["dt"] = self.dt
        return out


def _warn_minimal(loop, removed, n, source):
    warnings.warn(f"controllers.{loop} ({source}): non-minimal realisation, {removed} of {n} "
                  "states uncontrollable or unobservable (e.g. a pole-zero cancellation) were "
                  "removed; the minimal realisation is used", HasctlWarning, stacklevel=3)


def _warn_unstable(loop, A, dt, source):
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
    tol = 1e-9
    bad = (ev.real > tol * np.maximum(1.0, np.abs(ev)) if dt is None
           else np.abs(ev) > 1.0 + tol)
    if np.any(bad):
        z = ev[bad][0]
        warnings.warn(f"controllers.{loop} ({source}): the controller is unstable (pole "
                      f"{z.real:.4g}{z.imag:+.4g}j {'rad/s' if dt is None else 'in z'}); "
                      "allowed, but the loop must stabilise it", HasctlWarning, stacklevel=3)


def _from_matrices(loop, A, B, C, D, dt, inputs, source):
    m = len(inputs)
    A = np.asarray(A, dtype=float)
    A = A.reshape(1, 1) if A.ndim == 0 else A
    A = np.zeros((0, 0)) if A.size == 0 else A
    n = A.shape[0] if A.ndim == 2 else -1
    B, C, D = (np.asarray(v, dtype=float) for v in (B, C, D))
    if B.ndim <= 1 and B.size == n * m:
        B = B.reshape(n, m)
    if C.ndim <= 1 and C.size == n:
        C = C.reshape(1, n)
    if D.ndim <= 1 and D.size == m:
        D = D.reshape(1, m)
    # shapes and finiteness are checked by LTIController before any arithmetic
    probe = LTIController(loop, A, B, C, D, dt=dt, inputs=inputs, source=source)
    A, B, C, D = probe.matrices()
    Am, Bm, Cm, Dm, removed = minimal_realisation(A, B, C, D)
    if removed:
        _warn_minimal(loop, removed, n, source)
    _warn_unstable(loop, Am, dt, source)
    return LTIController(loop, Am, Bm, Cm, Dm, dt=dt, inputs=inputs, removed_states=removed,
                         source=source)


def lti_controller(sys: control.StateSpace | control.TransferFunction | LTIController,
                   loop: str, inputs: Sequence[str] = ("e",), *, source: str = "controller"
                   ) -> LTIController:
    """An :class:`LTIController` from a python-control LTI object.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction or LTIController
        The controller: from ``inputs`` (error [m] first) to the loop's command ([A] for
        ``"sha"``, [V] for ``"ema"``); for a force loop from the force error [N] to
        ``u_11`` [A] (``"sha_force"``) or ``u_21`` [V] (``"ema_force"``); continuous
        (``dt = 0``) or discrete (``dt`` [s]).
    loop : {"sha", "ema", "sha_force", "ema_force"}
        The loop whose PID it replaces: a position loop, or an actuator's force loop
        (:data:`FORCE_LOOP_SIGNALS`; ``Strategy.sha_force_controller`` /
        ``ema_force_controller``, which need ``force_loop = True``).
    inputs : sequence of str
        :data:`INPUTS` used, error first (default SISO ``("e",)``; a force loop takes
        ``("e",)`` only).
    source : str
        Label for messages.

    Returns
    -------
    LTIController
        Minimal (a :class:`~hasctl.errors.HasctlWarning` when states were removed, or
        when the controller is unstable - allowed).

    Raises
    ------
    ParameterError
        Not an LTI object, wrong input/output count, non-finite values, an improper
        transfer function, an unspecified discrete period (``dt = True``), an unknown
        loop, extra inputs of a force controller.
    """
    import control
    if loop not in CONTROLLER_LOOPS:
        raise ParameterError(f"controller loop = {shorten(loop)} is not allowed; allowed: "
                             "'sha', 'ema' (position), 'sha_force', 'ema_force' (force)")
    if isinstance(sys, LTIController):
        if sys.loop != loop:
            raise ParameterError(f"controller for loop '{sys.loop}' given for loop "
                                 f"{shorten(loop)}; allowed: the same loop")
        return sys
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise ParameterError(f"controllers.{loop} must be a control.StateSpace or "
                             f"control.TransferFunction, got {type(sys).__name__}")
    inputs = tuple(inputs)
    if sys.noutputs != 1 or sys.ninputs != len(inputs):
        raise ParameterError(
            f"controllers.{loop} has {sys.ninputs} input(s) and {sys.noutputs} output(s); "
            f"allowed: {len(inputs)} input(s) ({', '.join(inputs)}) and 1 output")
    dt = sys.dt
    if dt is True:
        raise ParameterError(f"controllers.{loop} is discrete with an unspecified period "
                             "(dt = True); allowed: dt = the loop's sample period [s]")
    dt = None if dt in (0, None) else float(dt)
    if isinstance(sys, control.TransferFunction):
        blocks = [_tf_realisation(loop, sys.num[0][j], sys.den[0][j], source)
                  for j in range(sys.ninputs)]
        A = _blkdiag([b[0] for b in blocks])
        B = _blkdiag([b[1] for b in blocks])
        C = np.hstack([b[2] for b in blocks])
        D = np.hstack([b[3] for b in blocks])
    else:
        A, B, C, D = (np.asarray(getattr(sys, k), dtype=float) for k in "ABCD")
    return _from_matrices(loop, A, B, C, D, dt, inputs, source)


def _blkdiag(mats):
    import scipy.linalg
    return scipy.linalg.block_diag(*mats) if mats else np.zeros((0, 0))


def _check_keys(table, loop, source):
    for k in table:
        if k not in CONTROLLER_KEYS:
            from ..errors import suggest
            raise ParameterError(f"{source}: unknown key controllers.{loop}.{k}"
                                 f"{suggest(k, CONTROLLER_KEYS)}; allowed: "
                                 f"{', '.join(CONTROLLER_KEYS)}")


def _real_list(loop, key, v, source):
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        v = [v]
    if not isinstance(v, list) or not v or not all(
            isinstance(c, (int, float)) and not isinstance(c, bool) for c in v):
        raise ParameterError(f"{source}: controllers.{loop}.{key} = {shorten(v)} must be a "
                             "non-empty list of numbers (descending powers of s or z)")
    arr = np.array(v, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{source}: controllers.{loop}.{key} = {shorten(v)} has a "
                             "non-finite coefficient; allowed: finite numbers")
    return arr


def controller_from_table(table: dict, loop: str, source: str = "strategy",
                          base_dir: Path | None = None) -> LTIController:
    """An :class:`LTIController` from a strategy TOML ``[controllers.<loop>]`` table.

    Parameters
    ----------
    table : dict
        Either ``num``, ``den`` (lists, descending powers of s, or of z with ``dt``) or
        ``ss = "file.npz"`` (arrays ``A, B, C, D``; ``dt`` optional), and optionally
        ``inputs`` (default ``["e"]``). SI units: error [m] -> [A] (SHA) or [V] (EMA); force
        error [N] -> [A] or [V] for a force loop (inputs ``["e"]`` only).
    loop : {"sha", "ema", "sha_force", "ema_force"}
        The loop.
    source : str
        Origin for messages (the TOML file).
    base_dir : pathlib.Path, optional
        Folder that ``ss`` is relative to (the TOML file's folder; default the working
        directory).

    Returns
    -------
    LTIController

    Raises
    ------
    ParameterError
        One line: unknown key, missing or non-finite coefficients, improper transfer
        function, bad ``dt``, missing file or arrays, shape mismatch.
    """
    if not isinstance(table, dict):
        raise ParameterError(f"{source}: [controllers.{loop}] must be a table, got "
                             f"{type(table).__name__}")
    _check_keys(table, loop, source)
    inputs = table.get("inputs", ["e"])
    if not isinstance(inputs, list) or not all(isinstance(i, str) for i in inputs):
        raise ParameterError(f"{source}: controllers.{loop}.inputs = {shorten(inputs)} must "
                             "be a list of names from 'e', 'F', 'v'")
    inputs = tuple(inputs)
    if loop in FORCE_LOOP_SIGNALS and inputs != ("e",):
        raise ParameterError(f"{source}: controllers.{loop}.inputs = {shorten(list(inputs))} "
                             "is not allowed; allowed: ['e'] (a force controller is "
                             "error-only: its force error [N])")
    dt = table.get("dt")
    if dt is not None and (isinstance(dt, bool) or not isinstance(dt, (int, float))
                           or not math.isfinite(dt) or dt <= 0):
        raise ParameterError(f"{source}: controllers.{loop}.dt = {shorten(dt)} s is not "
                             "allowed; allowed: a finite period > 0 s (omit it: continuous)")
    has_tf = "num" in table or "den" in table
    has_mat = any(k in table for k in "ABCD")
    if int(has_tf) + int("ss" in table) + int(has_mat) != 1:
        raise ParameterError(f"{source}: [controllers.{loop}] needs exactly one of: num and "
                             "den; ss = \"file.npz\"; inline A, B, C, D")
    label = f"{source} [controllers.{loop}]"
    try:
        if has_tf:
            if "num" not in table or "den" not in table:
                missing = "num" if "num" not in table else "den"
                raise ParameterError(f"controllers.{loop}.{missing} is missing; a transfer "
                                     "function needs both num and den")
            if inputs != ("e",):
                raise ParameterError(f"controllers.{loop}: num/den is a SISO controller; "
                                     "inputs other than ['e'] need ss = \"file.npz\"")
            num = _real_list(loop, "num", table["num"], source)
            den = _real_list(loop, "den", table["den"], source)
            A, B, C, D = _tf_realisation(loop, num, den, source)
        elif has_mat:
            A, B, C, D = _inline(table, loop)
        else:
            A, B, C, D = _read_npz(table["ss"], loop, source, base_dir)
        return _from_matrices(loop, A, B, C, D, dt, inputs, label)
    except ParameterError as exc:
        msg = str(exc)
        raise ParameterError(msg if msg.startswith(source) else f"{source}: {msg}") from None


def _inline(table, loop):
    """Inline ``A, B, C, D`` (lists of rows of numbers) of a ``[controllers.<loop>]`` table."""
    out = []
    for k in "ABCD":
        if k not in table:
            raise ParameterError(f"controllers.{loop}.{k} is missing; inline matrices need "
                                 "all of A, B, C, D")
        v = table[k]
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"controllers.{loop}.{k} = {shorten(v)} must be a list of "
                                 "rows of numbers (equal lengths)") from None
        if a.ndim > 2 or isinstance(v, bool) or a.dtype.kind != "f" or any(
                isinstance(x, bool) for x in np.asarray(v, dtype=object).ravel()):
            raise ParameterError(f"controllers.{loop}.{k} = {shorten(v)} must be a list of "
                                 "rows of numbers (equal lengths)")
        out.append(a)
    return out


def _read_npz(name, loop, source, base_dir):
    path = check_file(name, base_dir, f"controllers.{loop}.ss",
                      'a file name ("file.npz", relative to the TOML file)',
                      "an .npz file with arrays A, B, C, D")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in "ABCD" if k not in data.files]
            if missing:
                raise ParameterError(f"controllers.{loop}.ss: {path.name} lacks array(s) "
                                     f"{', '.join(missing)}; allowed: an .npz with A, B, C, D")
            arrays = []
            for k in "ABCD":
                a = data[k]
                if a.dtype.kind not in "iuf" or a.ndim > 2:
                    raise ParameterError(f"controllers.{loop}.ss: {path.name} array {k} has "
                                         f"dtype {a.dtype} and {a.ndim} dimension(s); allowed: "
                                         "real numbers, at most 2 dimensions")
                arrays.append(np.array(a, dtype=float))
    except ParameterError:
        raise
    except Exception as exc:        # a corrupt or non-npz file
        raise ParameterError(f"controllers.{loop}.ss: {path.name} is not a readable .npz "
                             f"file ({type(exc).__name__}); allowed: numpy.savez output with "
                             "A, B, C, D") from None
    return arrays


@dataclass(frozen=True)
class LoopControllers:
    """The two position controllers for the linear analyses: a PID or an LTI controller each.

    Accepted wherever the analyses take a :class:`~hasctl.controllers.gains.GainSet`
    (:func:`hasctl.analysis.interconnect.closed_loop`, ``broken_loop``,
    :func:`hasctl.analysis.margins.loop_margins`, :func:`hasctl.analysis.closedloop.gang_of_four`,
    :func:`hasctl.analysis.envelope.gain_envelope` ``controllers=``).

    Attributes
    ----------
    sha, ema : PIDGains or LTIController
        Per loop; a ``control.StateSpace``/``TransferFunction`` is converted by
        :func:`lti_controller` (SISO, error [m] -> [A] or [V]).
    name : str
        Label.
    """

    sha: Any
    ema: Any
    name: str = "custom"

    def __post_init__(self):
        from .gains import PIDGains
        from .python_controller import PythonController
        for loop in ("sha", "ema"):
            c = getattr(self, loop)
            if isinstance(c, PythonController):
                raise ParameterError(
                    f"LoopControllers.{loop} is a Python controller ({c.name}), which has no "
                    "transfer function for the linear analyses; allowed: a PID or an LTI "
                    "controller")
            if not isinstance(c, (PIDGains, LTIController)):
                c = lti_controller(c, loop, source=f"LoopControllers.{loop}")
                object.__setattr__(self, loop, c)
            if isinstance(c, PIDGains) and c.actuator != loop or \
                    isinstance(c, LTIController) and c.loop != loop:
                raise ParameterError(f"LoopControllers.{loop} is a controller of the other "
                                     "loop; allowed: one for this loop")

    @classmethod
    def of(cls, gains: GainSet | LoopControllers, sha: Any = None, ema: Any = None,
           name: str | None = None) -> LoopControllers:
        """``gains``' PIDs with the loops given replaced (a strategy's: :meth:`from_strategy`).

        Parameters
        ----------
        gains : GainSet or LoopControllers
            The loops not replaced.
        sha, ema : LTIController or control LTI, optional
            Replacements.
        name : str, optional
            Label (default ``gains.name``).
        """
        return cls(sha if sha is not None else gains.sha, ema if ema is not None else gains.ema,
                   str(name or getattr(gains, "name", "custom")))

    @classmethod
    def from_strategy(cls, strategy: Strategy) -> LoopControllers:
        """The position controllers a (fixed-gain) strategy runs: its LTI blocks or PIDs."""
        return cls.of(strategy.gains, strategy.sha_controller, strategy.ema_controller,
                      strategy.name)

    def to_dict(self) -> dict:
        """``{"sha": ..., "ema": ..., "name": ...}`` (each controller's own ``to_dict``)."""
        return {"sha": self.sha.to_dict(), "ema": self.ema.to_dict(), "name": self.name}
