"""The report: model summary, linear analyses and the paper's Section 5 comparison.

Public API
----------
write_report
    ``hasctl report``: every file of ``reports/`` written atomically.
run_comparison, evaluate_claims, comparison_strategies, comparison_scenarios
    The PID-vs-intelligent runs, ablation and sensitivity; claim verdicts.
write_paper_figures, comparison_figure
    Figures equivalent to the paper's Figures 6-11.
"""

from .comparison import (
                         ABLATION,
                         CLAIMS,
                         LOAD_FACTORS,
                         SIX_METRICS,
                         ablation_strategies,
                         comparison_scenarios,
                         comparison_strategies,
                         evaluate_claims,
                         run_comparison,
)
from .figures import PAPER_FIGURES, comparison_figure, write_paper_figures
from .writer import StageProgress, clean_json, manifest, write_report

__all__ = ["write_report", "run_comparison", "evaluate_claims", "comparison_strategies",
           "comparison_scenarios", "ablation_strategies", "write_paper_figures",
           "comparison_figure", "PAPER_FIGURES", "CLAIMS", "SIX_METRICS", "LOAD_FACTORS",
           "ABLATION", "StageProgress", "clean_json", "manifest"]
