"""Rendering: the frequency-response report, the time-domain report and ``hasctl report``.

The computations live in :mod:`hasctl.analysis` and :mod:`hasctl.study`; this package
only writes them.

Public API
----------
write_report
    ``hasctl report``: every file of the report folder written atomically.
render_frequency_report, write_frequency_report
    The frequency-response report (into a folder / published atomically on its own).
render_time_domain_report
    The time-domain report (paper's Figures 6-11, ablation, convergence, text).
write_paper_figures, comparison_figure
    Figures equivalent to the paper's Figures 6-11.
"""

from .figures import PAPER_FIGURES, comparison_figure, write_paper_figures
from .frequency import render_frequency_report, write_frequency_report
from .time_domain import render_time_domain_report
from .writer import StageProgress, clean_json, manifest, write_report

__all__ = ["write_report", "render_frequency_report", "write_frequency_report",
           "render_time_domain_report", "write_paper_figures", "comparison_figure",
           "PAPER_FIGURES", "StageProgress", "clean_json", "manifest"]
