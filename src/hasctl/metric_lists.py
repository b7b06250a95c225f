"""The named lists of metric keys: the one home of which metrics each table shows.

The metrics themselves are defined where they are computed: the run metrics in
:mod:`hasctl.simulation.metrics`, the load-induced ones in
:mod:`hasctl.analysis.load_rejection`. This module only names the selections that
several places read (a light module: no compiler, no solver), each for one use:

:data:`SIX_METRICS`           the paper's six (Section 5): every ``time_domain`` entry of
                              ``results.json``, the claims table, the ablation tables
:data:`LOAD_INDUCED_METRICS`  a loaded run against its unloaded twin
:data:`HEADLINE_METRICS`      the fair comparison's headline: the six and the two induced
:data:`EFFORT_METRICS`        effort and limits (peak against the limit, RMS, time at limit)
:data:`MONTECARLO_METRICS`    the Monte Carlo's tables, figures, paired differences and worst
                              runs: the six without the after-load RMS, with the valve's
                              peak over its limit
"""

from __future__ import annotations

__all__ = ["SIX_METRICS", "LOAD_INDUCED_METRICS", "HEADLINE_METRICS", "EFFORT_METRICS",
           "MONTECARLO_METRICS"]

SIX_METRICS = ("initial_force_fight_peak_kN", "load_force_fight_peak_kN",
               "load_max_deviation_mrad", "tracking_error_rms_before_load_mrad",
               "tracking_error_rms_after_load_mrad", "force_fight_rms_kN")
"""The metric keys every ``time_domain.<scenario>.<strategy>`` entry of results.json carries."""

LOAD_INDUCED_METRICS = ("load_induced_deviation_mrad", "load_induced_force_fight_peak_kN")
"""The load-induced metrics [mrad], [kN]
(:func:`hasctl.analysis.load_rejection.induced_metrics`)."""

HEADLINE_METRICS = SIX_METRICS + LOAD_INDUCED_METRICS
"""Metrics of the fair comparison's headline table (the paper's six and the two load-induced
ones)."""

EFFORT_METRICS = ("effort_sha_max_A", "effort_sha_rms_A", "effort_sha_max_over_limit",
                  "effort_ema_max_V", "effort_ema_rms_V", "effort_ema_max_over_limit",
                  "motor_current_max_A", "motor_current_rms_A",
                  "motor_current_max_over_limit", "time_at_limit_isv_s",
                  "time_at_limit_xsv_s", "time_at_limit_um_s", "time_at_limit_im_s")
"""Effort and limit metrics (peak against the limit, RMS against heating, time at limits)."""

MONTECARLO_METRICS = (*(m for m in SIX_METRICS if m != "tracking_error_rms_after_load_mrad"),
                      "effort_sha_max_over_limit")
"""Metrics of the Monte Carlo's tables, figures, paired differences and worst runs
(:data:`hasctl.montecarlo.stats.HEADLINE`)."""
