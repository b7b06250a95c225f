"""Model-mismatch cases: the simulated plant departs from Table 5, the controller does not.

Every case of :data:`MISMATCH_CASES` is a simulated plant (parameters and options)
built from the nominal Table 5 set by one named change, while every controller keeps
the nominal design model :data:`NOMINAL_DESIGN` (``DesignModel(TABLE5, PlantOptions())``:
its feed-forward inversion, anti-windup limits and load shares are those of Table 5).
The cases and their physical reasons are listed in docs/assumptions.md, section
"Model-mismatch cases":

=========================  ===================================================
``bulk-modulus-minus-30``  SHA bulk modulus x 0.7 (entrained air)
``damping-x2``             SHA viscous damping x 2 (cold oil)
``ema-inertia-plus-20``    EMA rotor inertia x 1.2 (reflected inertia +20 %)
``stiffness-minus-30``     both attachment stiffnesses x 0.7
``flow-gain-minus-15``     SHA valve flow gain x 0.85
``orifice-valve``          plant valve law ``"orifice"`` (design: linear)
``air-load-spring``        surface air-load spring 1e6 N/m (design: none)
=========================  ===================================================

:func:`evaluate_mismatch` runs strategies x scenarios on every case through
:func:`hasctl.simulation.simulate_many`, each run paired with its unloaded twin
(:func:`hasctl.analysis.load_rejection.paired_metrics`), and returns
``{case: {strategy: {scenario: row}}}``; a row is ``{"status": "ok", **metrics}``
(the run's metrics plus the load-induced ones) or, for a run that failed with a
:class:`~hasctl.errors.SimulationError`, ``{"status": "simulation-error", "error":
message}`` with no metric values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..controllers.design import DesignModel
from ..errors import ParameterError, SimulationError, shorten, suggest
from ..parameters import TABLE5, HASParameters, parameter_keyword
from ..plant.options import PlantOptions
from .perturb import perturbed

if TYPE_CHECKING:
    from collections.abc import Iterable

__all__ = ["MismatchCase", "MISMATCH_CASES", "CASE_NAMES", "NOMINAL_DESIGN", "get_case",
           "mismatch_jobs", "evaluate_mismatch", "STATUS_OK", "STATUS_SIMULATION_ERROR"]

STATUS_OK = "ok"
STATUS_SIMULATION_ERROR = "simulation-error"

NOMINAL_DESIGN = DesignModel(TABLE5, PlantOptions())
"""The controller's design model in every case: Table 5 with the default plant options."""


@dataclass(frozen=True)
class MismatchCase:
    """One simulated plant of the mismatch study.

    Attributes
    ----------
    name : str
        Fixed case name (e.g. ``"bulk-modulus-minus-30"``).
    params : HASParameters
        Simulated plant's parameters (SI units, e.g. bulk modulus [Pa]).
    options : PlantOptions
        Simulated plant's options.
    change : str
        What differs from Table 5 and the default options.
    reason : str
        The physical reason for the case.
    """

    name: str
    params: HASParameters
    options: PlantOptions
    change: str
    reason: str


def _scaled(section: str, field: str, factor: float, label: str) -> HASParameters:
    path = f"{section}.{field}"
    return TABLE5.replace(name=f"{TABLE5.name} ({label})",
                          **{parameter_keyword(path): TABLE5.value(path) * factor})


AERO_STIFFNESS = 1e6
"""Air-load spring of ``air-load-spring`` [N/m]: about 3 kN at the attachment for the
30 mrad step (x_c = 3 mm), comparable to the 3.5 kN jerk load."""

MISMATCH_CASES: tuple[MismatchCase, ...] = (
    MismatchCase("bulk-modulus-minus-30", perturbed(TABLE5, "bulk_modulus", 0.7),
                 PlantOptions(), "sha.bulk_modulus x 0.7",
                 "entrained air lowers the effective bulk modulus of the oil"),
    MismatchCase("damping-x2", _scaled("sha", "damping", 2.0, "sha damping x2"),
                 PlantOptions(), "sha.damping x 2",
                 "cold oil: higher viscosity, more viscous friction at the piston"),
    MismatchCase("ema-inertia-plus-20", _scaled("ema", "rotor_inertia", 1.2,
                                                "ema rotor inertia x1.2"),
                 PlantOptions(), "ema.rotor_inertia x 1.2",
                 "rotating parts heavier than modelled: reflected inertia +20 %"),
    MismatchCase("stiffness-minus-30", perturbed(TABLE5, "connection_stiffness", 0.7),
                 PlantOptions(), "sha.connection_stiffness and ema.connection_stiffness x 0.7",
                 "attachments and their supporting structure more compliant than modelled"),
    MismatchCase("flow-gain-minus-15", perturbed(TABLE5, "valve_flow_gain", 0.85),
                 PlantOptions(), "sha.flow_gain x 0.85",
                 "servo-valve wear and tolerance: less flow per spool stroke"),
    MismatchCase("orifice-valve", TABLE5, PlantOptions(valve_law="orifice"),
                 "plant valve_law = 'orifice' (design: 'linear')",
                 "the real valve's flow falls with the pressure drop across it"),
    MismatchCase("air-load-spring",
                 TABLE5.replace(name=f"{TABLE5.name} (air-load spring 1e6 N/m)",
                                surface__aero_stiffness=AERO_STIFFNESS),
                 PlantOptions(), "surface.aero_stiffness = 1e6 N/m (design: 0)",
                 "the aerodynamic hinge moment grows with the deflection"),
)
"""The fixed mismatch cases, in order (module docstring)."""

CASE_NAMES = tuple(c.name for c in MISMATCH_CASES)
"""Their names."""

_BY_NAME = {c.name: c for c in MISMATCH_CASES}


def get_case(name: str) -> MismatchCase:
    """The named case, or ParameterError with the close match.

    Parameters
    ----------
    name : str
        A name of :data:`CASE_NAMES`.

    Returns
    -------
    MismatchCase
        Plant parameters in SI units (e.g. [Pa], [N/m]) and options.
    """
    if not isinstance(name, str) or name not in _BY_NAME:
        raise ParameterError(f"mismatch case {shorten(name)} is unknown"
                             f"{suggest(name, _BY_NAME)}; allowed: {', '.join(CASE_NAMES)}")
    return _BY_NAME[name]


def _named(items, what, lookup, cls):
    if isinstance(items, dict):
        out = dict(items)
    elif isinstance(items, str) or not hasattr(items, "__iter__"):
        raise ParameterError(f"{what} = {shorten(items)} is not allowed; allowed: a dict "
                             f"name -> {cls.__name__} or a list of names")
    else:
        out = {n: lookup(n) for n in items}
    for n, v in out.items():
        if not isinstance(v, cls):
            raise ParameterError(f"{what}[{shorten(n)}] is a {type(v).__name__}; allowed: "
                                 f"a {cls.__name__}")
    if not out:
        raise ParameterError(f"{what} is empty; allowed: at least one")
    return out


def mismatch_jobs(strategies: dict | Iterable[str], scenarios: dict | Iterable[str],
                  cases: Iterable[str] | None = None) -> list:
    """The runs of the study: ``[((case, strategy, scenario), job), ...]``.

    Each job is ``(scenario, strategy with design=NOMINAL_DESIGN, case.params,
    case.options)`` for :func:`hasctl.simulation.simulate_many`: the controller's design
    model travels with the strategy (``strategy.design``), so the simulated plant is the
    case's and the controller's model is the nominal one.

    Parameters
    ----------
    strategies : dict or iterable of str
        ``name -> Strategy``, or names of :data:`hasctl.controllers.STRATEGIES`.
    scenarios : dict or iterable of str
        ``name -> Scenario`` (load [N], times [s]), or names of
        :data:`hasctl.simulation.SCENARIOS`.
    cases : iterable of str, optional
        Case names (default all of :data:`CASE_NAMES`, in order).

    Returns
    -------
    list of (tuple of str, tuple)

    Raises
    ------
    ParameterError
        Unknown names, wrong types, or a strategy that carries a design model other than
        :data:`NOMINAL_DESIGN`.
    """
    from ..controllers.strategies import Strategy, get_strategy
    from ..simulation.scenarios import Scenario, get_scenario
    strat = _named(strategies, "strategies", get_strategy, Strategy)
    scen = _named(scenarios, "scenarios", get_scenario, Scenario)
    if cases is None:
        chosen = MISMATCH_CASES
    elif isinstance(cases, str) or not hasattr(cases, "__iter__"):
        raise ParameterError(f"cases = {shorten(cases)} is not allowed; allowed: a list of "
                             f"case names from {', '.join(CASE_NAMES)}")
    else:
        chosen = tuple(get_case(c) for c in cases)
    designed = {}
    for k, st in strat.items():
        if st.design is not None and st.design != NOMINAL_DESIGN:
            raise ParameterError(
                f"strategy '{k}' carries its own design model '{st.design.name}'; allowed: "
                "none or the nominal one (every controller of the mismatch study is "
                "designed for Table 5 with the default plant options)")
        designed[k] = st.replace(design=NOMINAL_DESIGN)
    return [((c.name, k, s), (scen[s], designed[k], c.params, c.options))
            for c in chosen for k in strat for s in scen]


def evaluate_mismatch(strategies: dict | Iterable[str], scenarios: dict | Iterable[str],
                      cases: Iterable[str] | None = None, executor: Any = None,
                      workers: int | None = None) -> dict:
    """Run strategies x scenarios on the mismatch cases; metrics and load-induced metrics.

    Parameters
    ----------
    strategies : dict or iterable of str
        As for :func:`mismatch_jobs`.
    scenarios : dict or iterable of str
        As for :func:`mismatch_jobs` (times [s], load [N]).
    cases : iterable of str, optional
        Case names (default all).
    executor : object with ``map``, optional
        Passed to :func:`~hasctl.simulation.simulate_many` (default a process pool).
    workers : int, optional
        Worker processes of the default pool (1: serial in this process).

    Returns
    -------
    dict
        ``{case: {strategy: {scenario: row}}}``; ``row`` is ``{"status": "ok", **metrics}``
        (the run's metrics, e.g. ``load_max_deviation_mrad`` [mrad], plus
        ``load_induced_deviation_mrad`` [mrad] and ``load_induced_force_fight_peak_kN``
        [kN]) or ``{"status": "simulation-error", "error": message}`` when the loaded run
        or its unloaded twin failed with a SimulationError.
    """
    from ..simulation.batch import simulate_many
    from .load_rejection import paired_metrics
    jobs = mismatch_jobs(strategies, scenarios, cases)
    out = simulate_many([j for _k, j in jobs], executor=executor, workers=workers,
                        log_every=1, reduce=paired_metrics, errors="return")
    table: dict = {}
    for (c, k, s), value in zip((key for key, _j in jobs), out, strict=True):
        if isinstance(value, SimulationError):
            row = {"status": STATUS_SIMULATION_ERROR, "error": str(value)}
        else:
            row = {"status": STATUS_OK, **value}
        table.setdefault(c, {}).setdefault(k, {})[s] = row
    return table
