"""Your own position controller as a Python callable: the slow escape hatch.

:class:`PythonController` puts a Python function in a position loop (SHA or EMA) instead
of the loop's PID, for laws no LTI block expresses (nonlinear, switched, a lookup table,
a prototype). It is called once per controller sample, from Python: **slow** (tens of
microseconds per sample against tens of nanoseconds for the compiled step; the measured
cost is in docs/controllers.md and ``benchmarks/bench_lti.py``). Use it to try a law, and
an :class:`~hasctl.controllers.lti.LTIController` (or a compiled kernel) to run studies.

The call, at every sample ``k`` (``t = k dt``)::

    u = fn(t, e, y)

- ``t`` [s]: the sample time;
- ``e`` [m]: the loop's position error ``x_ref - x_s`` (SHA) or ``x_ref - x_m`` (EMA),
  the error the loop's PID would see (``x_ref`` the trajectory generator's output when the
  strategy has one, else the command; measured positions after noise and sensor faults);
- ``y``: a dict of this sample's measurements :data:`~hasctl.plant.layout.MEAS_NAMES`
  (``x_s``, ``x_m`` [m], ``F_s``, ``F_m`` [N], ``v_s``, ``v_m`` [m/s]) and of the
  *previous* sample's controller commands and plant limit flags, :data:`PREVIOUS`
  (``u_sv_prev`` [A], ``u_m_prev`` [V]: the total commands, feed-forward and force loop
  included; ``lim_isv_prev``, ``lim_xsv_prev``, ``lim_um_prev``, ``lim_im_prev``: 1.0
  where that limit acted, else 0.0; all 0.0 at ``t = 0``);
- ``u``: the loop's command ``u_1`` [A] (SHA valve current) or ``u_2`` [V] (EMA motor
  voltage), a finite real number; the strategy's feed-forward and force-loop terms are
  added to it, as to the PID's output.

Anti-windup is the callable's own responsibility: hasctl cannot hold a state it does not
see. ``y`` gives what a conditional integration needs (the previous commands and limit
flags; the design model's limits are the user's to know). The limit itself is applied by
the plant, never by the controller.

The callable keeps its own state (a closure, an object with ``__call__``). It is called
exactly once per sample, in order from ``t = 0``; ``reset`` (optional, no arguments) is
called before every run's first sample, so that one strategy gives the same run each time.

Not covered (refused with a one-line error): monitoring and active/standby operation (as
for an LTI controller), the linear analyses (no transfer function; the linear pre-check,
:func:`hasctl.analysis.precheck.linear_precheck`, warns that it cannot check the loop),
strategy TOML files,
and process pools or Dask workers when ``fn`` (or ``reset``) cannot be pickled (a lambda,
a closure: run such a strategy with ``workers=1`` or a thread executor).
"""

from __future__ import annotations

import math
import numbers
import pickle
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, shorten
from ..plant.layout import LIMIT_NAMES, MEAS_NAMES
from .loop_signals import LOOP_SIGNALS

__all__ = ["PythonController", "PREVIOUS", "CALL_KEYS", "checked_command"]

PREVIOUS = ("u_sv_prev", "u_m_prev") + tuple(f"{n}_prev" for n in LIMIT_NAMES)
"""Keys of ``y`` about the previous sample: total commands [A], [V], limit flags [-]."""
CALL_KEYS = MEAS_NAMES + PREVIOUS
"""Every key of the ``y`` dict passed to the callable, in this order."""


@dataclass(frozen=True, eq=False)
class PythonController:
    """One position loop's controller as a Python callable (module docstring).

    Attributes
    ----------
    fn : callable
        ``fn(t [s], e [m], y: dict) -> u`` [A for "sha", V for "ema"].
    loop : {"sha", "ema"}
        The loop it commands.
    reset : callable or None
        Called with no arguments before each run's first sample (clear the state of
        ``fn``); None: nothing is called.
    name : str
        Label for messages and provenance (default ``fn``'s qualified name).
    """

    fn: object
    loop: str
    reset: object = None
    name: str = ""

    def __post_init__(self):
        if self.loop not in LOOP_SIGNALS:
            raise ParameterError(f"PythonController loop = {shorten(self.loop)} is not "
                                 "allowed; allowed: 'sha', 'ema'")
        if not callable(self.fn):
            raise ParameterError(f"controllers.{self.loop}: PythonController fn = "
                                 f"{shorten(self.fn)} is not callable; allowed: a callable "
                                 "fn(t [s], e [m], y: dict) -> u")
        if self.reset is not None and not callable(self.reset):
            raise ParameterError(f"controllers.{self.loop}: PythonController reset = "
                                 f"{shorten(self.reset)} is not callable; allowed: a callable "
                                 "of no arguments, or None")
        if not isinstance(self.name, str):
            raise ParameterError(f"controllers.{self.loop}: PythonController name = "
                                 f"{shorten(self.name)} must be a string")
        if not self.name:
            object.__setattr__(self, "name", _qualified(self.fn))

    @property
    def inputs(self) -> tuple:
        """The hold block's input (the loop's error; its weight is zero)."""
        return ("e",)

    def discrete(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The hold block through which the callable's command enters the compiled loop.

        One state ``h``, ``h[k+1] = h[k]``, output ``u[k] = h[k]`` (``A = C = 1``,
        ``B = D = 0``): the engine writes each sample's ``fn`` value into ``h`` before the
        sample. Its state never moves, so the conditional state hold never acts (no
        anti-windup flag from the block).

        Parameters
        ----------
        dt : float
            Loop sample period [s] (unused: the block is the same at every rate).

        Returns
        -------
        (A, B, C, D) : ndarray x 4
            Shapes (1, 1).
        """
        one, zero = np.ones((1, 1)), np.zeros((1, 1))
        return one, zero, one.copy(), zero.copy()

    def to_dict(self) -> dict:
        """Provenance only: ``{"python": name}`` (a TOML file cannot hold a callable)."""
        return {"python": self.name}

    def __reduce__(self):
        for key in ("fn", "reset"):
            obj = getattr(self, key)
            if obj is None:
                continue
            try:
                pickle.dumps(obj)
            except Exception as exc:
                raise ParameterError(
                    f"controllers.{self.loop}: the Python controller's {key} "
                    f"({_qualified(obj)}) cannot be pickled ({type(exc).__name__}), so it "
                    "cannot run in a process pool or on Dask workers; allowed there: a "
                    "module-level function or a functools.partial of one (or run with "
                    "workers=1 / a thread executor)") from None
        return (PythonController, (self.fn, self.loop, self.reset, self.name))


def _qualified(obj) -> str:
    mod = getattr(obj, "__module__", None) or ""
    name = getattr(obj, "__qualname__", None) or type(obj).__qualname__
    return f"{mod}.{name}" if mod else name


def checked_command(u: object, loop: str, name: str, t: float) -> float:
    """The callable's return value as a float, or a one-line error (never clipped).

    Parameters
    ----------
    u : object
        What ``fn`` returned.
    loop : {"sha", "ema"}
        The loop (for the unit in the message).
    name : str
        The controller's label.
    t : float
        Sample time [s].

    Returns
    -------
    float
        The command [A or V].

    Raises
    ------
    ParameterError
        ``u`` is not a real scalar (a bool, an array, None, a complex) or is not finite.
    """
    unit = LOOP_SIGNALS[loop]["unit"]
    if isinstance(u, (bool, np.bool_)) or not isinstance(u, numbers.Real):
        raise ParameterError(
            f"controllers.{loop}: the Python controller {name} returned {shorten(u)} "
            f"({type(u).__name__}) at t = {t:.6g} s; allowed: one finite real number [{unit}]")
    v = float(u)
    if not math.isfinite(v):
        raise ParameterError(
            f"controllers.{loop}: the Python controller {name} returned u = {v} {unit} at "
            f"t = {t:.6g} s; allowed: a finite real number [{unit}] (nothing is clipped)")
    return v
