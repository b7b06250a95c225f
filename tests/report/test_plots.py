"""Figures carry the analysed data; a failing report run leaves nothing behind."""

import json

import matplotlib
import numpy as np
import pytest

from hasctl.analysis import gang_of_four, loop_margins
from hasctl.report.frequency import write_frequency_report

matplotlib.use("Agg")


def test_loop_plot_shows_the_loop_response():
    import matplotlib.pyplot as plt
    m = loop_margins(loop="ema", quick=True)
    fig = m.plot().figure
    mag_line = fig.axes[0].get_lines()[0]
    np.testing.assert_allclose(mag_line.get_ydata(), 20 * np.log10(np.abs(m.L)))
    # the PM marker sits at the reported gain crossover
    xs = [ln.get_xdata()[0] for ln in fig.axes[0].get_lines()[1:]]
    assert any(np.isclose(x, m.gain_crossover_rad_s) for x in xs)
    plt.close(fig)


def test_gang_of_four_plot_data():
    import matplotlib.pyplot as plt
    g = gang_of_four(loop="sha", w=np.logspace(-2, 3, 50))
    fig = g.plot().figure
    for ax, k in zip(fig.axes, ("S", "T", "PS", "CS"), strict=True):
        np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), np.abs(getattr(g, k)))
    plt.close(fig)
    json.dumps(g.to_dict(), allow_nan=False)


@pytest.mark.slow  # a report run up to the failure: ~55 s loaded
def test_failed_report_leaves_previous_directory(tmp_path, monkeypatch):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "old.md").write_text("previous report")
    import hasctl.report.frequency as rep

    def boom(*a, **k):
        raise RuntimeError("simulated failure while writing figures")
    monkeypatch.setattr(rep, "_loops_section", boom)
    with pytest.raises(RuntimeError, match="simulated"):
        write_frequency_report(out, quick=True)
    assert [p.name for p in out.iterdir()] == ["old.md"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no temp dir left
