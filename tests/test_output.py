"""The one output layer (hasctl.output): the formatter's spellings, the JSON cleaner, the
figure saver's resolution, compared with numbers and strings written out here."""

from __future__ import annotations

import json
import math
import struct

import numpy as np
import pytest

from hasctl.output import FIGURE_DPI, MISSING, clean_json, fmt, save_figure, write_json


@pytest.mark.parametrize("value, spec, text", [
    (None, ".3g", "n/a"), (float("nan"), ".2f", "n/a"), (np.float64("nan"), ".3g", "n/a"),
    (math.inf, ".2f", "inf"), (-math.inf, ".4g", "-inf"), (np.float32("inf"), ".3g", "inf"),
    (True, ".3g", "yes"), (np.bool_(False), ".3g", "no"), (1.23456, ".3g", "1.23"),
    (0.5, ".2f", "0.50"), (7, ".3g", "7"), (np.int64(12), "d", "12"),
])
def test_fmt_has_one_spelling_for_missing_and_infinite(value, spec, text):
    assert fmt(value, spec) == text
    assert MISSING == "n/a"


def test_clean_json_converts_numpy_and_non_finite():
    bad: list = []
    doc = {"a": np.float64(1.5), "b": [np.int64(3), np.bool_(True), float("nan")],
           "c": (math.inf, -1), 4: {"d": np.float32(0.25)}}
    out = clean_json(doc, "", bad)
    assert out == {"a": 1.5, "b": [3, True, None], "c": [None, -1], "4": {"d": 0.25}}
    assert type(out["b"][0]) is int and type(out["b"][1]) is bool
    assert bad == ["b[2]", "c[0]"]
    json.dumps(out, allow_nan=False)            # strict JSON


def test_write_json_is_strict_and_clean(tmp_path):
    write_json(tmp_path / "x.json", {"v": [np.float64(2.0), float("-inf")]}, indent=2)
    text = (tmp_path / "x.json").read_text(encoding="utf-8")
    assert json.loads(text) == {"v": [2.0, None]}
    assert text.endswith("}\n") and "Infinity" not in text


def _png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def test_save_figure_writes_at_the_one_dpi(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(3.0, 2.0))
    assert save_figure(fig, tmp_path / "sub" / "f.png") == "f.png"
    assert _png_size(tmp_path / "sub" / "f.png") == (3 * FIGURE_DPI, 2 * FIGURE_DPI)
    assert not plt.fignum_exists(fig.number)     # closed
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["f.png"]   # no temp file
