"""visible_points: the decimation of long series in the report's figures keeps what a
figure shows (every bucket's extremes, in time order)."""

from __future__ import annotations

import numpy as np

from hasctl._plotting import visible_points


def test_extremes_order_and_ends_are_kept():
    rng = np.random.default_rng(7)
    t = np.arange(50_001) * 1e-4                     # a 5 s run at 10 kHz
    y = np.sin(2 * np.pi * 1.0 * t) + 0.05 * rng.standard_normal(t.size)
    y[12_345] = 3.0                                  # a one-sample spike
    tt, yy = visible_points(t, y, buckets=1000)
    assert tt.size <= 2 * 1000 + 2
    assert np.all(np.diff(tt) > 0)                   # time order, no duplicates
    assert tt[0] == t[0] and tt[-1] == t[-1]
    assert yy.max() == 3.0 and yy.min() == y.min()
    # every kept point is a sample of the series, unchanged
    idx = np.round(tt / 1e-4).astype(int)
    assert np.array_equal(yy, y[idx])
    # each bucket of k = 51 samples keeps its own extremes: the envelope is exact
    k = -(-y.size // 1000)
    rows = -(-y.size // k)                           # 981 buckets of 51 (the last shorter)
    for b in (0, 250, rows - 1):
        seg = slice(b * k, min((b + 1) * k, y.size))
        inside = (idx >= seg.start) & (idx < seg.stop)
        assert yy[inside].max() == y[seg].max() and yy[inside].min() == y[seg].min()


def test_short_or_nonfinite_series_are_unchanged():
    t = np.linspace(0.0, 1.0, 100)
    y = np.cos(t)
    assert visible_points(t, y)[1] is not None and visible_points(t, y)[1].size == 100
    y = np.full(50_000, np.nan)
    assert visible_points(np.arange(50_000.0), y)[1].size == 50_000
