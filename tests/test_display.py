"""Notebook displays (hasctl.display): every _repr_html_ is well-formed HTML carrying the
key values with their units, and escapes text."""

import math
from html.parser import HTMLParser

import numpy as np
import pytest

from hasctl.analysis.margins import LoopMargins
from hasctl.controllers.gains import gain_unit
from hasctl.controllers.strategies import STRATEGIES
from hasctl.parameters import TABLE5
from hasctl.plant.coupled import Plant
from hasctl.simulation import load_scenario, simulate
from hasctl.study.comparison import ComparisonResult
from hasctl.study.paper import CLAIMS, SIX_METRICS, evaluate_claims

VOID = {"br", "hr", "img", "meta", "input", "col"}


class _Checker(HTMLParser):
    """Every start tag closed in order; the text cells collected."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.cells, self.tags = [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, (tag, self.stack)
        self.stack.pop()

    def handle_data(self, data):
        self.cells.append(data)


def parse(text: str) -> _Checker:
    c = _Checker()
    c.feed(text)
    c.close()
    assert not c.stack, c.stack
    assert "table" in c.tags
    return c


def rows_of(text: str) -> list:
    """The table rows as lists of cell texts (td only)."""
    class R(HTMLParser):
        def __init__(self):
            super().__init__(convert_charrefs=True)
            self.rows, self.cell = [], None

        def handle_starttag(self, tag, attrs):
            if tag == "tr":
                self.rows.append([])
            elif tag == "td":
                self.cell = ""

        def handle_endtag(self, tag):
            if tag == "td":
                self.rows[-1].append(self.cell)
                self.cell = None

        def handle_data(self, data):
            if self.cell is not None:
                self.cell += data
    r = R()
    r.feed(text)
    return [row for row in r.rows if row]


def test_parameters():
    text = TABLE5._repr_html_()
    parse(text)
    rows = {r[0]: r for r in rows_of(text)}
    # value in 6 significant digits and the field's unit (parameters.py metadata)
    assert rows["sha.bulk_modulus"][2:] == [f"{TABLE5.sha.bulk_modulus:.6g}", "Pa"]
    assert rows["surface.radius"][2:] == [f"{TABLE5.surface.radius:.6g}", "m"]


def test_escaping():
    text = TABLE5.replace(name="<b>x & y</b>")._repr_html_()
    parse(text)
    assert "&lt;b&gt;x &amp; y&lt;/b&gt;" in text and "<b>" not in text


def test_plant_modes():
    p = Plant()
    text = p._repr_html_()
    parse(text)
    modes = p.modes()
    w = modes[0].natural_frequency
    # the first mode's row: [rad/s], the same in Hz (w / 2 pi), damping (the rigid mode's
    # NaN damping is spelled n/a, as every missing value of the package's tables)
    z = modes[0].damping
    assert [f"{w:.6g}", f"{w / (2 * math.pi):.6g}",
            "n/a" if math.isnan(z) else f"{z:.6g}"] in rows_of(text)


def test_strategy_gains_with_units():
    st = STRATEGIES["pid"]
    text = st._repr_html_()
    parse(text)
    sha = next(r for r in rows_of(text) if r[0] == "sha")
    assert sha[1] == f"{st.gains.sha.kp:.6g} {gain_unit('sha', 'kp')}"      # A/m
    assert sha[2].endswith("A/(m*s)")
    assert "details" not in text                   # fixed gains: no scheduled ranges
    text = STRATEGIES["intelligent"]._repr_html_()
    parse(text)
    lo, hi = STRATEGIES["intelligent"].ranges.sha_kp
    assert ["sha_kp", f"{lo:.6g}", f"{hi:.6g}", "A/m"] in rows_of(text)


def test_margins():
    m = LoopMargins("sha", 12.5, 61.25, 150.0, 900.0, 0.004, 1.4, 200.0, 0.8,
                    (-5.1, 9.5), 43.6, stable=True)
    text = m._repr_html_()
    parse(text)
    rows = rows_of(text)
    assert ["gain margin", "12.5", "dB"] in rows and ["phase margin", "61.25", "deg"] in rows
    assert ["delay margin", "0.004", "s"] in rows
    assert ["disk gain margin", "[-5.1, 9.5]", "dB"] in rows
    m = LoopMargins("x", math.inf, math.inf, math.nan, math.nan, math.inf, 1.0, 0.0, 1.0,
                    (-math.inf, math.inf), 90.0, stable=False)
    text = m._repr_html_()
    parse(text)
    assert "UNSTABLE" in text and ["gain margin", "inf", "dB"] in rows_of(text)


def test_comparison():
    metrics = {k: 1.0 for k in SIX_METRICS} | {k: 1.0 for _i, _s, k, *_ in CLAIMS}
    td = {sc: {"pid": dict(metrics), "intelligent": {k: 0.5 for k in metrics}}
          for sc in ("step", "dynamic")}
    c = ComparisonResult(runs={}, time_domain=td, ablation={}, weights={}, loads={},
                         scenarios={}, strategies={}, ablation_strategies={},
                         weight_strategies={}, claims=evaluate_claims(td))
    text = c._repr_html_()
    parse(text)
    rows = rows_of(text)
    assert [SIX_METRICS[0], "1", "0.5", "1", "0.5"] in rows
    cid = CLAIMS[0][0]
    claim = next(r for r in rows if r[0] == cid)
    # ours: 0.5 / 1.0; the paper's ratio from its published pair
    assert claim[3:] == ["0.5", "yes"]
    assert claim[2] == f"{CLAIMS[0][4] / CLAIMS[0][3]:.6g}"


@pytest.fixture(scope="module")
def res(tmp_path_factory):
    f = tmp_path_factory.mktemp("sc") / "short.toml"
    f.write_text('base = "step"\nduration = 0.3\n[load]\nstart_time = 0.1\n'
                 'hold_time = 0.05\n')
    return simulate(load_scenario(f), STRATEGIES["pid"], log_every=10)


def test_result_and_loaded_series(res, tmp_path):
    from hasctl.simulation.export import load_result
    text = res._repr_html_()
    parse(text)
    rows = rows_of(text)
    assert ["log rate", "1000", "Hz"] in rows and ["duration", "0.3", "s"] in rows
    met = res.metrics()
    assert ["load_max_deviation_mrad", f"{met['load_max_deviation_mrad']:.6g}"] in rows
    assert ["theta_c", "mrad", f"{res['theta_c'][-1]:.6g}"] in rows
    ts = load_result(res.to_npz(tmp_path / "r.npz"))
    text = ts._repr_html_()
    parse(text)
    rows = rows_of(text)
    assert ["F_fight", "kN", f"{res['F_fight'][-1]:.6g}"] in rows
    assert ["samples", str(len(res.time))] in rows and np.isfinite(res["F_fight"][-1])
