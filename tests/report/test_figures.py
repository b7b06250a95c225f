"""What a reader needs from the figures (issue 16): legends off the curves, a unit per
panel, labelled axes and reference lines, a readable phase."""

import control
import matplotlib
import numpy as np
import pytest

from hasctl._plotting import wrapped_phase_deg

matplotlib.use("Agg")


def _overlap(a, b):
    """Whether two display-space boxes overlap (more than touching)."""
    return a.x0 < b.x1 - 1 and b.x0 < a.x1 - 1 and a.y0 < b.y1 - 1 and b.y0 < a.y1 - 1


def _legends_clear(fig):
    """Every legend of ``fig`` lies outside every axes' drawing area."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    legends = [lg for ax in fig.axes for lg in ([ax.get_legend()] if ax.get_legend() else [])]
    legends += list(fig.legends)
    assert legends, "no legend drawn"
    for lg in legends:
        box = lg.get_window_extent(r)
        for ax in fig.axes:
            assert not _overlap(box, ax.get_window_extent(r)), (lg, ax.get_title())


def test_wrapped_phase_against_hand_values():
    # e^{-j phi} with phi growing past 360 deg in steps below 180 deg (so that unwrapping
    # follows it): -10, -170, -300, -370, -500 deg, wrapped into [-360, 0):
    # -10, -170, -300, -10, -140, with a break (NaN) at the wrap between the 3rd and 4th
    phi = np.radians([10.0, 170.0, 300.0, 370.0, 500.0])
    w = np.array([1.0, 2.0, 4.0, 8.0, 16.0])
    w2, ph = wrapped_phase_deg(w, np.exp(-1j * phi))
    np.testing.assert_allclose(ph[~np.isnan(ph)], [-10.0, -170.0, -300.0, -10.0, -140.0],
                               atol=1e-9)
    assert np.isnan(ph[3]) and w2[3] == pytest.approx(np.sqrt(4.0 * 8.0))  # between w=4, 8
    assert np.isnan(ph).sum() == 1
    assert np.all((ph[~np.isnan(ph)] >= -360.0) & (ph[~np.isnan(ph)] < 0.0))


def test_loop_plot_nyquist_lines_labels_and_legends():
    import matplotlib.pyplot as plt

    from hasctl.analysis import loop_margins
    m = loop_margins(loop="ema", quick=True)
    cplt = m.plot()
    assert isinstance(cplt, control.ControlPlot) and cplt.axes.shape == (3, 1)
    fig = cplt.figure
    nyq = fig.axes[2]
    assert cplt.axes[2, 0] is nyq and cplt.lines[2, 0] == list(nyq.get_lines())
    assert nyq.get_xlabel().startswith("Re L") and nyq.get_ylabel().startswith("Im L")
    curve = nyq.get_lines()[0]
    assert curve.get_linestyle() == "-" and curve.get_marker() in ("None", None, "")
    # the drawn points are L(jw) where |L| < 5, NaN elsewhere (a break, not a jump)
    near = np.abs(m.L) < 5
    np.testing.assert_allclose(curve.get_xdata()[near], m.L.real[near])
    assert np.all(np.isnan(curve.get_xdata()[~near]))
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert "0 dB" in labels and any(lab.startswith("gain crossover: PM") for lab in labels)
    _legends_clear(fig)
    plt.close(fig)


def test_plant_bode_one_unit_per_panel():
    import matplotlib.pyplot as plt

    from hasctl.analysis.frequency import plant_bode
    b = plant_bode(w=np.logspace(-1, 4, 60))
    fig = b.plot().figure
    units = {u for _g, u in b.responses.values()}
    mags = [ax for ax in fig.axes if "dB re 1" in ax.get_ylabel()]
    # each unit has its own magnitude panel, and each panel names exactly one unit
    assert sorted(ax.get_ylabel().split("dB re 1 ")[1].rstrip("]") for ax in mags) \
        == sorted(units)
    for ax in mags:
        unit = ax.get_ylabel().split("dB re 1 ")[1].rstrip("]")
        n = sum(1 for _g, u in b.responses.values() if u == unit)
        assert len(ax.get_lines()) == n
    _legends_clear(fig)
    plt.close(fig)


def test_command_response_axes_markers_and_phase_range():
    import matplotlib.pyplot as plt

    from hasctl.analysis.closedloop import command_response
    cr = command_response(w=np.logspace(-2, 4, 300), t_final=0.2, dt=1e-3)
    fig = cr.plot().figure
    a, b, c, d = fig.axes[:4]
    for ax in (a, b, c):
        assert ax.get_xlabel() == "frequency [rad/s]" and ax.get_ylabel()
    labels = a.get_legend_handles_labels()[1] + c.get_legend_handles_labels()[1]
    assert any(lab.startswith("-3 dB bandwidth") for lab in labels)
    assert any(lab.startswith("-90 deg bandwidth") for lab in labels)
    ph = c.get_lines()[0].get_ydata()
    ph = ph[~np.isnan(ph)]
    assert ph.min() >= -360.0 and ph.max() < 0.0 and c.get_ylim() == (-360.0, 0.0)
    plt.close(fig)


def test_envelope_requirement_lines_labelled():
    import matplotlib.pyplot as plt

    from hasctl.analysis.envelope import gain_envelope
    env = gain_envelope(n_interior=2, quick=True)
    fig = env.plot().figure
    for ax in fig.axes:
        labels = ax.get_legend_handles_labels()[1]
        assert f"required GM {env.requirements.gain_margin_db:g} dB" in labels
        assert f"required PM {env.requirements.phase_margin_deg:g} deg" in labels
    _legends_clear(fig)
    plt.close(fig)


def test_every_result_objects_plot_is_a_control_plot():
    # one convention (python-control's): plot() returns a ControlPlot whose .axes are the
    # figure's panels in their layout and whose .lines[i, j] are the lines drawn in them
    import control
    import matplotlib.pyplot as plt

    from hasctl.analysis.closedloop import gang_of_four
    from hasctl.analysis.frequency import plant_bode
    from hasctl.controllers.fuzzy import FORCE
    cases = {"gang of four": (gang_of_four(loop="sha", w=np.logspace(-2, 3, 30)), (2, 2)),
             "plant Bode": (plant_bode(w=np.logspace(-1, 4, 30)), None),
             "fuzzy surface": (FORCE.surface(n=5), None)}
    for name, (obj, shape) in cases.items():
        cplt = obj.plot()
        assert isinstance(cplt, control.ControlPlot), name
        assert cplt.axes.ndim == 2 and cplt.lines.shape == cplt.axes.shape, name
        if shape is not None:
            assert cplt.axes.shape == shape, name
        for idx, ax in np.ndenumerate(cplt.axes):
            assert ax.figure is cplt.figure and cplt.lines[idx] == list(ax.get_lines()), name
        plt.close(cplt.figure)
