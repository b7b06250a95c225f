"""The margin requirement has one home (hasctl.requirement_limits): the check, the tuning
constraint and the report text read it, and its numbers are the guidance's."""

from __future__ import annotations

from hasctl import requirement_limits as lim
from hasctl.analysis.requirements import DEFAULT_REQUIREMENTS
from hasctl.report.fair_text import protocol_lines, robustness_lines
from hasctl.tuning.settings import DEFAULT_SETTINGS


def test_the_numbers_are_the_guidance():
    # MIL-F-9490D 3.1.3.6: 6 dB gain margin, 45 deg phase margin
    assert (lim.GAIN_MARGIN_DB, lim.PHASE_MARGIN_DEG) == (6.0, 45.0)
    assert lim.limits_text() == "6 dB / 45 deg"


def test_check_and_tuning_constraint_read_the_one_home():
    assert DEFAULT_REQUIREMENTS.gain_margin_db == lim.GAIN_MARGIN_DB
    assert DEFAULT_REQUIREMENTS.phase_margin_deg == lim.PHASE_MARGIN_DEG
    assert DEFAULT_REQUIREMENTS.sample_time_s == lim.SAMPLE_TIME_S
    assert DEFAULT_SETTINGS.requirements.gain_margin_db == lim.GAIN_MARGIN_DB
    assert DEFAULT_SETTINGS.requirements.phase_margin_deg == lim.PHASE_MARGIN_DEG


def test_report_text_renders_the_limits(monkeypatch):
    import hasctl.report.fair_text as ft
    assert any("GM >= 6 dB and PM >= 45 deg" in line for line in protocol_lines())
    assert "meets 6 dB / 45 deg everywhere" in robustness_lines({}, [])[2]
    monkeypatch.setattr(ft, "GAIN_MARGIN_DB", 8.0)
    assert any("GM >= 8 dB" in line for line in ft.protocol_lines())
