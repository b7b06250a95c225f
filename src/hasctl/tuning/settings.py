"""The settings of a tuning run: budget, seed, the tuning scenario (a light module: no solver,
no compiler, so that the command line can show its defaults)."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from ..errors import check_int, check_real
from ..requirement_limits import GAIN_MARGIN_DB, PHASE_MARGIN_DEG
from ..simulation.scenarios import get_scenario

if TYPE_CHECKING:
    from ..analysis.requirements import Requirements

__all__ = ["TUNE_SCENARIO", "TUNE_DYNAMIC", "TUNE_SCENARIOS", "QUICK_SCENARIOS",
           "SCENARIO_WEIGHTS",
           "STRATEGY_NAMES", "TuneSettings", "DEFAULT_SETTINGS", "QUICK_PARTICLES",
           "QUICK_ITERATIONS", "quick_settings"]

TUNE_SCENARIO = get_scenario("step").replace(name="tune-step", duration=4.0)
"""Step scenario of the tuning cost: 30 mrad step, jerk load at 2.5-3.52 s, 4 s long."""

TUNE_DYNAMIC = get_scenario("dynamic").replace(name="tune-dynamic", duration=4.0)
"""Dynamic scenario of the tuning cost: the 30 mrad, 1 Hz sine with its jerk load at
2.5-3.52 s (``SCENARIOS["dynamic"]``), cut at 4 s like :data:`TUNE_SCENARIO`."""

TUNE_SCENARIOS = (TUNE_SCENARIO, TUNE_DYNAMIC)
"""The scenarios of the fair-comparison cost ``J = sum_s c_s (ITAE_s + w IAF_s)``."""

QUICK_SCENARIOS = tuple(sc.replace(duration=1.0, load=dataclasses.replace(
    sc.load, start_time=0.5, hold_time=0.2)) for sc in TUNE_SCENARIOS)
"""The scenarios of ``hasctl tune --quick`` (and ``analyses/pso_vs_de.py --quick``):
:data:`TUNE_SCENARIOS` cut at 1 s, their jerk load at 0.5 s held 0.2 s (same names)."""

SCENARIO_WEIGHTS = (1.0, 1.0)
"""The weights ``c_s`` [-] of :data:`TUNE_SCENARIOS` in the cost (step 1, dynamic 1)."""

MAX_PARTICLES = 10_000
"""Largest swarm accepted (a 5-s run costs ~10 ms: 10,000 particles are ~2 min per iteration)."""

MAX_ITER = 100_000
"""Most swarm updates accepted."""

STRATEGY_NAMES = ("pid", "classical", "intelligent")
"""What ``hasctl tune`` can tune (``--all`` in this order: the PID first, since the
intelligent ranges are centred on the tuned PID gains)."""


@dataclasses.dataclass(frozen=True)
class TuneSettings:
    """Budget and seed of one tuning run.

    Attributes
    ----------
    n_particles : int
        Swarm size.
    max_iter : int
        Swarm updates after the initial swarm.
    seed : int
        PSO seed.
    patience : int
        Early stopping after this many stalled iterations.
    tol : float
        Relative improvement that counts as progress [-].
    gain_margin_db : float
        Robustness constraint: least gain margin of each loop at every reachable frozen
        gain set [dB] (default 6).
    phase_margin_deg : float
        Robustness constraint: least phase margin [deg] (default 45).
    """

    n_particles: int = 16
    max_iter: int = 24
    seed: int = 1576
    patience: int = 8
    tol: float = 1e-4
    gain_margin_db: float = GAIN_MARGIN_DB
    phase_margin_deg: float = PHASE_MARGIN_DEG

    def __post_init__(self):
        object.__setattr__(self, "n_particles",
                           check_int("n_particles (--particles)", self.n_particles,
                                     low=2, high=MAX_PARTICLES))
        object.__setattr__(self, "max_iter",
                           check_int("max_iter (--iterations)", self.max_iter, low=1,
                                     high=MAX_ITER))
        object.__setattr__(self, "seed", check_int("seed (--seed)", self.seed, low=0,
                                                   high=2**63 - 1))
        object.__setattr__(self, "patience", check_int("patience", self.patience, low=1,
                                                       high=MAX_ITER + 1))
        object.__setattr__(self, "tol", check_real("tol", self.tol, "-", low=0.0, high=1.0,
                                                   low_open=False, high_open=True))
        object.__setattr__(self, "gain_margin_db", check_real(
            "gain_margin_db (robustness constraint)", self.gain_margin_db, "dB", low=0.0,
            low_open=False, high=60.0))
        object.__setattr__(self, "phase_margin_deg", check_real(
            "phase_margin_deg (robustness constraint)", self.phase_margin_deg, "deg", low=0.0,
            low_open=False, high=180.0))

    @property
    def requirements(self) -> Requirements:
        """The robustness constraint as :class:`hasctl.analysis.requirements.Requirements`."""
        from ..analysis.requirements import Requirements
        return Requirements(gain_margin_db=self.gain_margin_db,
                            phase_margin_deg=self.phase_margin_deg,
                            source="hasctl tune robustness constraint")


DEFAULT_SETTINGS = TuneSettings()
"""The settings ``hasctl tune`` uses without options (they made the stored files)."""

QUICK_PARTICLES = DEFAULT_SETTINGS.n_particles
"""Swarm size of the quick mode (``hasctl tune --quick``, ``hasctl report --quick
--retune``): the full swarm, 16 (a 4-particle swarm finds no point meeting the robustness
standard for the intelligent strategy)."""

QUICK_ITERATIONS = 1
"""Swarm updates of the quick mode (one, after the initial swarm)."""


def quick_settings(settings: TuneSettings = DEFAULT_SETTINGS) -> TuneSettings:
    """``settings`` with the quick budget (:data:`QUICK_PARTICLES` x
    :data:`QUICK_ITERATIONS`); seed and robustness requirement kept.

    Parameters
    ----------
    settings : TuneSettings
        The run's settings.

    Returns
    -------
    TuneSettings
    """
    return dataclasses.replace(settings, n_particles=QUICK_PARTICLES,
                               max_iter=QUICK_ITERATIONS)
