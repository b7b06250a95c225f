"""Tuning: a seeded particle-swarm optimiser, tuned-gain storage and progress display.

Public API
----------
pso_minimize, PSOResult, PSOHistory, constriction_factor
    Generic global-best PSO over a box, whole swarm per call, checkpoint/resume.
TerminalProgress
    stderr progress bar (plain lines when not a terminal).
GainSpace, GAIN_NAMES
    Box over selected PID gains (log10 scale by default) <-> GainSet.
tracking_cost, COST_DEFINITION
    Engine-agnostic cost: ITAE of surface tracking + weighted force-fight integral.
write_tuned_gains, read_tuned_gains
    Tuned gain sets as TOML with the metadata that regenerates them.
tune, tuned_pid_gains, tuned_intelligent, WEIGHTS, DEFAULT_WEIGHT, TUNE_SCENARIO
    ``hasctl tune``: PSO of the PID baseline and the intelligent ranges; stored results.
"""

from .cost import COST_DEFINITION, tracking_cost
from .progress import TerminalProgress
from .pso import VARIANTS, PSOHistory, PSOResult, constriction_factor, pso_minimize
from .space import GAIN_NAMES, GainSpace
from .store import read_tuned_gains, write_tuned_gains
from .tuner import (
                   DEFAULT_SETTINGS,
                   DEFAULT_WEIGHT,
                   TUNE_SCENARIO,
                   WEIGHTS,
                   TuneSettings,
                   tune,
                   tuned_intelligent,
                   tuned_pid_gains,
)

__all__ = ["pso_minimize", "PSOResult", "PSOHistory", "constriction_factor", "VARIANTS",
           "TerminalProgress", "write_tuned_gains", "read_tuned_gains",
           "tracking_cost", "COST_DEFINITION", "GainSpace", "GAIN_NAMES", "tune",
           "tuned_pid_gains", "tuned_intelligent", "WEIGHTS", "DEFAULT_WEIGHT", "TUNE_SCENARIO",
           "TuneSettings", "DEFAULT_SETTINGS"]
