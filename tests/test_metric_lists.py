"""The named metric lists have one home (hasctl.metric_lists); the old names read it and
every name in the lists is a metric the package computes."""

from __future__ import annotations

import numpy as np

from hasctl import metric_lists as ml
from hasctl.analysis.load_rejection import INDUCED_METRICS
from hasctl.montecarlo.stats import HEADLINE
from hasctl.report.fair_text import EFFORT_METRICS, HEADLINE_METRICS
from hasctl.simulation.layout import COUNT_NAMES
from hasctl.simulation.metrics import finish_metrics, new_accumulators
from hasctl.study.paper import SIX_METRICS


def test_old_names_are_the_one_home():
    assert SIX_METRICS is ml.SIX_METRICS
    assert HEADLINE_METRICS is ml.HEADLINE_METRICS and EFFORT_METRICS is ml.EFFORT_METRICS
    assert INDUCED_METRICS is ml.LOAD_INDUCED_METRICS
    assert HEADLINE is ml.MONTECARLO_METRICS


def test_montecarlo_list_by_hand():
    assert ml.MONTECARLO_METRICS == (
        "initial_force_fight_peak_kN", "load_force_fight_peak_kN", "load_max_deviation_mrad",
        "tracking_error_rms_before_load_mrad", "force_fight_rms_kN",
        "effort_sha_max_over_limit")
    assert ml.HEADLINE_METRICS[-2:] == ("load_induced_deviation_mrad",
                                        "load_induced_force_fight_peak_kN")


def test_every_listed_run_metric_is_computed():
    m = finish_metrics(new_accumulators(), np.zeros(len(COUNT_NAMES)), 1e-4)
    run = set(ml.SIX_METRICS + ml.EFFORT_METRICS + ml.MONTECARLO_METRICS)
    assert run <= set(m), run - set(m)
