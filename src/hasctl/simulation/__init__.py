"""Sampled-data simulation: scenarios, the compiled engine, results, metrics, batches."""

from .batch import SerialExecutor, simulate_many
from .engine import simulate
from .metrics import PAPER_METRICS, compute_metrics
from .results import SimulationResult
from .scenarios import SCENARIOS, Command, JerkLoad, Scenario, get_scenario, load_scenario

__all__ = ["simulate", "simulate_many", "SerialExecutor", "SimulationResult", "Scenario",
           "Command", "JerkLoad", "SCENARIOS", "get_scenario", "load_scenario",
           "compute_metrics", "PAPER_METRICS"]
