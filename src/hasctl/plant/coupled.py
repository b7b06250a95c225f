"""The coupled plant: SHA + EMA + control surface, linear and nonlinear.

:class:`Plant` turns a validated parameter set and a few modelling options
into python-control objects:

- :meth:`Plant.nonlinear` - a ``control.NonlinearIOSystem`` whose update
  function is the compiled :func:`hasctl.plant.rhs.plant_rhs`;
- :meth:`Plant.linear` - the analytic small-signal ``control.StateSpace``
  (checked against ``control.linearize`` in the tests);
- :meth:`Plant.sha_linear`, :meth:`Plant.ema_linear` - one actuator with the
  surface blocked or free (the other actuator detached);
- :meth:`Plant.degraded_linear` - the surface driven by one lane with the other
  passive (SHA in damping mode, EMA free-wheeling; :mod:`hasctl.plant.degraded`);
- :meth:`Plant.sha_tf`, :meth:`Plant.ema_tf` - transfer functions that do not
  depend on whether slycot is installed (:func:`hasctl.plant.tf.ss_to_tf`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import control
import numpy as np

from ..errors import ParameterError
from ..parameters import TABLE5, HASParameters
from .degraded import SHA_BYPASS_DAMPING, degraded_model
from .layout import INPUT_NAMES, N_INPUTS, N_STATES, STATE_NAMES, pack_parameters
from .linear import linear_model
from .modes import Mode, modes
from .options import PlantOptions
from .tf import ss_to_tf

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Plant", "Mode", "modes"]

class Plant:
    """The coupled hybrid actuation system: SHA + EMA + control surface.

    Parameters
    ----------
    params : HASParameters, optional
        Parameter set (SI units); default :data:`hasctl.TABLE5`.
    options : PlantOptions, optional
        Modelling options (valve law, efficiency placement, limits).

    Notes
    -----
    Signals: inputs ``u_sv`` [A], ``u_m`` [V], ``F_air`` [N]; states
    ``x_s, v_s, p_f, x_m, v_m, i_m, x_c, v_c`` [m, m/s, Pa, m, m/s, A, m, m/s];
    outputs the states plus ``theta_c`` [rad], ``F_s``, ``F_m``, ``F_fight`` [N].
    Equations: paper Eq. 4-10 and 12-15 as corrected in docs/model.md.
    """

    def __init__(self, params: HASParameters = TABLE5, options: PlantOptions | None = None) -> None:
        if not isinstance(params, HASParameters):
            raise ParameterError(
                f"Plant(params=...) must be a HASParameters, got {type(params).__name__}")
        options = PlantOptions() if options is None else options
        if not isinstance(options, PlantOptions):
            raise ParameterError(
                f"Plant(options=...) must be a PlantOptions, got {type(options).__name__}")
        self.params = params
        self.options = options
        self.p = pack_parameters(params, options)
        self.p.setflags(write=False)

    def __repr__(self):
        return f"Plant({self.params.name!r}, {self.options})"

    def _repr_html_(self) -> str:
        """Notebook display: parameter set, options and the linear plant's modes."""
        from ..display import plant_html
        return plant_html(self)

    # ------------------------------------------------------------------ linear
    def _ss(self, *, sha=True, ema=True, surface="free", name="has", load_pressure=0.0):
        A, B, C, D, states, inputs, outputs = linear_model(
            self.params, self.options, sha=sha, ema=ema, surface=surface,
            load_pressure=load_pressure)
        return control.ss(A, B, C, D, states=states, inputs=inputs, outputs=outputs,
                          name=name)

    def linear(self, load_pressure: float = 0.0) -> control.StateSpace:
        """Small-signal model of the coupled plant about the centred trim point.

        Parameters
        ----------
        load_pressure : float, optional
            SHA operating load pressure [Pa] (``orifice`` valve law only); the
            valve coefficients are then evaluated there
            (:func:`~hasctl.plant.linear.orifice_coefficients`).

        Returns
        -------
        control.StateSpace
            Inputs ``u_sv`` [A], ``u_m`` [V], ``F_air`` [N]; 8 states; outputs
            states + ``theta_c`` [rad] + ``F_s, F_m, F_fight`` [N].
        """
        return self._ss(name="has_linear", load_pressure=load_pressure)

    def sha_linear(self, surface: str = "blocked", load_pressure: float = 0.0
                  ) -> control.StateSpace:
        """SHA alone: surface ``"blocked"`` (x_c = 0) or ``"free"`` (EMA detached).

        Parameters
        ----------
        surface : {"blocked", "free"}
            Boundary condition at the attachment.
        load_pressure : float, optional
            Operating load pressure [Pa] (``orifice`` valve law only).

        Returns
        -------
        control.StateSpace
            Input ``u_sv`` [A] (and ``F_air`` [N] when free); outputs include
            ``x_s`` [m] and ``F_s`` [N].
        """
        return self._ss(ema=False, surface=surface, name=f"sha_{surface}",
                        load_pressure=load_pressure)

    def ema_linear(self, surface: str = "blocked") -> control.StateSpace:
        """EMA alone: surface ``"blocked"`` (x_c = 0) or ``"free"`` (SHA detached).

        Parameters
        ----------
        surface : {"blocked", "free"}
            Boundary condition at the attachment.

        Returns
        -------
        control.StateSpace
            Input ``u_m`` [V] (and ``F_air`` [N] when free); outputs include
            ``x_m`` [m] and ``F_m`` [N].
        """
        return self._ss(sha=False, surface=surface, name=f"ema_{surface}")

    def degraded_linear(self, sha: str = "active", ema: str = "active", *,
                        bypass_damping: float = SHA_BYPASS_DAMPING,
                        load_pressure: float = 0.0) -> control.StateSpace:
        """Coupled plant with a passive lane (docs/model.md, 'Degraded modes (linear)').

        Parameters
        ----------
        sha : {"active", "damping"}
            SHA lane: working, or in damping mode (supply lost, chambers bypassed).
        ema : {"active", "freewheel"}
            EMA lane: working, or free-wheeling (unpowered, windings open).
        bypass_damping : float, optional
            Steady-state damping c_b = A_j^2 R_b of the damping mode [N s/m].
        load_pressure : float, optional
            Operating load pressure of an active SHA [Pa] (``orifice`` law only).

        Returns
        -------
        control.StateSpace
            Surface free; inputs of the active lanes (``u_sv`` [A], ``u_m`` [V]) and
            ``F_air`` [N]; outputs the states, ``theta_c`` [rad], ``F_s``, ``F_m``,
            ``F_fight`` [N].
        """
        A, B, C, D, states, inputs, outputs = degraded_model(
            self.params, self.options, sha=sha, ema=ema, bypass_damping=bypass_damping,
            load_pressure=load_pressure)
        return control.ss(A, B, C, D, states=states, inputs=inputs, outputs=outputs,
                          name=f"has_sha_{sha}_ema_{ema}")

    def sha_tf(self, surface: str = "blocked", output: str = "x_s") -> control.TransferFunction:
        """Transfer function u_sv [A] -> ``output`` of the SHA alone.

        Parameters
        ----------
        surface : {"blocked", "free"}
            Boundary condition at the attachment.
        output : str
            Output signal name, e.g. ``"x_s"`` [m] or ``"F_s"`` [N].

        Returns
        -------
        control.TransferFunction
            Computed without slycot (:func:`hasctl.plant.tf.ss_to_tf`).
        """
        return ss_to_tf(self.sha_linear(surface), "u_sv", output)

    def ema_tf(self, surface: str = "blocked", output: str = "x_m") -> control.TransferFunction:
        """Transfer function u_m [V] -> ``output`` of the EMA alone.

        Parameters
        ----------
        surface : {"blocked", "free"}
            Boundary condition at the attachment.
        output : str
            Output signal name, e.g. ``"x_m"`` [m] or ``"F_m"`` [N].

        Returns
        -------
        control.TransferFunction
        """
        return ss_to_tf(self.ema_linear(surface), "u_m", output)

    def tf(self, input: str, output: str) -> control.TransferFunction:
        """Transfer function of the coupled linear plant from ``input`` to ``output``.

        Parameters
        ----------
        input : {"u_sv", "u_m", "F_air"}
            Input name [A, V, N].
        output : str
            Output name (a state, ``theta_c``, ``F_s``, ``F_m`` or ``F_fight``).

        Returns
        -------
        control.TransferFunction
        """
        return ss_to_tf(self.linear(), input, output)

    # --------------------------------------------------------------- nonlinear
    def nonlinear(self) -> control.NonlinearIOSystem:
        """The nonlinear plant as a python-control ``NonlinearIOSystem``.

        Returns
        -------
        control.NonlinearIOSystem
            Same signal names as :meth:`linear`; the update function is the
            compiled :func:`hasctl.plant.rhs.plant_rhs` (one source of truth).
        """
        from . import rhs  # the compiled right-hand side (loads numba)
        p = self.p
        r_c = self.params.surface.radius

        def updfcn(t, x, u, params):
            return rhs.plant_derivative(np.ascontiguousarray(x, dtype=float),
                                        np.ascontiguousarray(u, dtype=float), p)

        def outfcn(t, x, u, params):
            x = np.ascontiguousarray(x, dtype=float)
            f_s, f_m = rhs.actuator_forces(x, p)
            return np.concatenate([x, [x[6] / r_c, f_s, f_m, f_s - f_m]])

        outputs = list(STATE_NAMES) + ["theta_c", "F_s", "F_m", "F_fight"]
        return control.nlsys(updfcn, outfcn, states=list(STATE_NAMES),
                             inputs=list(INPUT_NAMES), outputs=outputs,
                             name="has_nonlinear")

    def derivative(self, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """d(state)/dt [SI/s] of the nonlinear plant at state ``x`` and input ``u``.

        Parameters
        ----------
        x : array_like, shape (8,)
            State [SI].
        u : array_like, shape (3,)
            ``[u_sv [A], u_m [V], F_air [N]]``.

        Returns
        -------
        ndarray, shape (8,)
        """
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.shape != (N_STATES,) or u.shape != (N_INPUTS,):
            raise ParameterError(
                f"derivative(x, u): x must have shape (8,) and u shape (3,), got "
                f"{x.shape} and {u.shape}")
        from . import rhs
        return rhs.plant_derivative(x, u, self.p)

    def modes(self) -> list[Mode]:
        """Eigen-modes of the coupled linear plant (see :func:`modes`)."""
        return modes(self.linear())
