"""Faults as scenario data: the :class:`Fault` dataclass, its kinds and the ``[fault]`` table.

A scenario's ``fault`` (default None: a healthy run) names one fault, its onset time and,
where the kind has one, its size in SI units. The physics are in docs/model.md, section
'Faults', and in the compiled :mod:`hasctl.plant.faults`:

=========================  ===========  ==================================================
kind                       size [unit]  what happens from the onset
=========================  ===========  ==================================================
``sha-supply-loss``        none         supply lost; the mode valve joins the chambers
                                        through the bypass restrictor (a damper,
                                        ``FAULT_PARAMETERS.bypass_damping``)
``ema-power-loss``         none         drive unpowered, windings open: ``i_m = 0``
``ema-power-loss-shorted`` none         drive unpowered, windings shorted: ``u_m = 0``,
                                        back-EMF damping
``ema-jam``                none         screw seized: ``x_m`` frozen, ``v_m = 0``
``sha-sensor-bias``        [m]          measured ``x_s`` offset by the size
``ema-sensor-bias``        [m]          measured ``x_m`` offset by the size
``sha-sensor-drift``       [m/s]        measured ``x_s`` plus ``size (t - t_f)``
``ema-sensor-drift``       [m/s]        measured ``x_m`` plus ``size (t - t_f)``
``sha-sensor-stuck``       none         measured ``x_s`` holds its onset-sample value
``ema-sensor-stuck``       none         measured ``x_m`` holds its onset-sample value
``sha-valve-bias``         [A]          valve null offset: the size is added to ``u_sv``
=========================  ===========  ==================================================

**Onset rule**: a fault acts from the first controller sample ``t_k = k dt >= t_f``
(:func:`onset_sample`); a ``t_f`` between two samples acts at the next one. Delays in
the fault metrics (:mod:`hasctl.analysis.fault_metrics`) are measured from ``t_f``.

TOML (``[fault]`` in a scenario file)::

    [fault]
    kind = "ema-jam"
    time = 1.0          # onset t_f [s], in [0, duration)
    size = 1e-4         # only for the kinds with a size (then required)
    monitor = true      # the fault monitors run (default; docs/model.md, 'Monitoring')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, check_real, check_table, shorten, suggest

if TYPE_CHECKING:
    from ..parameters import FaultParameters, HASParameters

__all__ = ["Fault", "FAULT_KINDS", "PRESSURE_FAULTS", "onset_sample", "pack_fault",
           "fault_from_table", "NO_FAULT"]

FAULT_KINDS = {
    "sha-supply-loss": (None, None),
    "ema-power-loss": (None, None),
    "ema-power-loss-shorted": (None, None),
    "ema-jam": (None, None),
    "sha-sensor-bias": ("m", 0.025),
    "ema-sensor-bias": ("m", 0.025),
    "sha-sensor-drift": ("m/s", 0.1),
    "ema-sensor-drift": ("m/s", 0.1),
    "sha-sensor-stuck": (None, None),
    "ema-sensor-stuck": (None, None),
    "sha-valve-bias": ("A", 1.0),
}
"""Kind -> (unit of its size or None: no size, bound ``|size| <= bound``). The bounds: a
position offset within the LVDTs' +-25 mm full scale (docs/model.md, 'Sensors'), a drift
that crosses it in no less than 0.25 s, a valve offset within five times the 0.2 A
current limit."""

PRESSURE_FAULTS = ("ema-jam", "sha-sensor-stuck", "ema-sensor-stuck", "sha-sensor-drift",
                   "ema-sensor-drift")
"""Kinds that drive the SHA against a fixed or ever-growing mismatch: its load pressure
is bounded by the supply only with the orifice valve law (a warning otherwise)."""

_KEYS = ("kind", "time", "size", "monitor")


@dataclass(frozen=True)
class Fault:
    """One fault of a scenario (module docstring).

    Attributes
    ----------
    kind : str
        A key of :data:`FAULT_KINDS`.
    time : float
        Onset ``t_f`` [s] (>= 0; the scenario checks ``t_f < duration``).
    size : float or None
        Size in the kind's unit ([m] bias, [m/s] drift, [A] valve offset); None for the
        kinds without one (required for the others).
    monitor : bool
        Whether the fault monitors run (default true; :attr:`Scenario.monitoring`,
        :mod:`hasctl.controllers.monitoring`).
    """

    kind: str
    time: float = 0.0
    size: float | None = None
    monitor: bool = True

    def __post_init__(self):
        if not isinstance(self.kind, str) or self.kind not in FAULT_KINDS:
            raise ParameterError(f"fault.kind = {shorten(self.kind)}"
                                 f"{suggest(str(self.kind), FAULT_KINDS)} is not allowed; "
                                 f"allowed: {', '.join(FAULT_KINDS)}")
        object.__setattr__(self, "time", check_real("fault.time", self.time, "s", low=0.0,
                                                    low_open=False, high=3600.0))
        unit, bound = FAULT_KINDS[self.kind]
        if unit is None and self.size is not None:
            raise ParameterError(f"fault.size = {shorten(self.size)} is not allowed for "
                                 f"fault.kind = '{self.kind}' (it has no size); leave it out")
        if unit is not None:
            if self.size is None:
                raise ParameterError(f"fault.kind = '{self.kind}' needs fault.size [{unit}], "
                                     f"allowed |size| <= {bound:g} {unit}")
            object.__setattr__(self, "size", check_real(
                "fault.size", self.size, unit, low=-bound, high=bound, low_open=False))
        if not isinstance(self.monitor, bool):
            raise ParameterError(f"fault.monitor = {shorten(self.monitor)} must be true or "
                                 "false")

    @property
    def unit(self) -> str | None:
        """Unit of :attr:`size` (None: the kind has no size)."""
        return FAULT_KINDS[self.kind][0]

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict (``size`` left out when the kind has none)."""
        d = {"kind": self.kind, "time": self.time}
        if self.size is not None:
            d["size"] = self.size
        d["monitor"] = self.monitor
        return d

    def label(self) -> str:
        """Short text, e.g. ``"ema-jam at 1 s"`` or ``"sha-sensor-bias 0.0001 m at 1 s"``."""
        size = "" if self.size is None else f" {self.size:g} {self.unit}"
        return f"{self.kind}{size} at {self.time:g} s"


def fault_from_table(data: object, source: str) -> Fault:
    """The ``[fault]`` table of a scenario file as a :class:`Fault`.

    Parameters
    ----------
    data : object
        The TOML table: ``kind``, ``time`` [s], ``size`` [kind unit], ``monitor``.
    source : str
        Origin for messages (file path).

    Returns
    -------
    Fault
    """
    data = check_table(data, source, "[fault]", _KEYS, "fault.{}")
    if "kind" not in data:
        raise ParameterError(f"{source}: [fault] needs kind; allowed: {', '.join(FAULT_KINDS)}")
    return Fault(**data)


def onset_sample(time: float, sample_rate: float) -> int:
    """Index of the first controller sample at or after the onset, ``min k: k dt >= t_f``.

    Parameters
    ----------
    time : float
        Onset ``t_f`` [s].
    sample_rate : float
        Controller rate [Hz].

    Returns
    -------
    int
        ``ceil(t_f f_s)``, with ``t_f f_s`` within 1e-9 of an integer taken as that
        integer (an onset on a sample acts at that sample despite rounding).
    """
    n = time * sample_rate
    r = round(n)
    return int(r) if abs(n - r) <= 1e-9 * max(1.0, abs(n)) else int(math.ceil(n))


def pack_fault(fault: Fault | None, sample_rate: float, params: HASParameters,
               fault_params: FaultParameters | None = None, bypass: bool = False) -> np.ndarray:
    """The packed fault vector of the compiled loop (:mod:`hasctl.plant.faults`).

    Parameters
    ----------
    fault : Fault or None
        The scenario's fault (None: kind code 0).
    sample_rate : float
        Controller rate [Hz].
    params : HASParameters
        Simulated plant (its piston area [m^2]).
    fault_params : FaultParameters, optional
        The fault models' data (default :data:`hasctl.parameters.FAULT_PARAMETERS`:
        ``bypass_damping`` [N*s/m] gives ``R_b`` of a supply loss).
    bypass : bool
        The run may command the SHA's damping mode (monitors on, or a standby SHA): pack
        ``1/R_b`` also without a supply loss.

    Returns
    -------
    ndarray, shape (N_FAULT,)
        Kind code [-], onset sample [-], size [kind unit], ``1/R_b`` [m^3/(s*Pa)], held
        measurement (0) [m], onset time [s]. Writable: the loop stores a stuck value.
    """
    from ..plant.faults import F_GB, F_K0, F_KIND, F_SIZE, F_T0, FAULT_CODES, N_FAULT
    fp = np.zeros(N_FAULT)
    if fault_params is None:
        from ..parameters import FAULT_PARAMETERS
        fault_params = FAULT_PARAMETERS
    if bypass or (fault is not None and fault.kind == "sha-supply-loss"):
        # also the commanded damping mode (a passivated or standby SHA)
        fp[F_GB] = fault_params.bypass_conductance(params.sha)
    if fault is None:
        return fp
    fp[F_KIND] = FAULT_CODES[fault.kind]
    fp[F_K0] = onset_sample(fault.time, sample_rate)
    fp[F_SIZE] = 0.0 if fault.size is None else fault.size
    fp[F_T0] = fault.time
    return fp


NO_FAULT = None
"""The healthy scenario's fault."""
