"""Fuzzing campaign of the time-series readers (:func:`hasctl.simulation.export.load_result`).

Asserted for every case: the reader returns a well-formed
:class:`~hasctl.simulation.timeseries.TimeSeries` (``t`` first, finite and strictly
increasing, one length, one unit per name) or raises a one-line
:class:`~hasctl.ParameterError` naming the file; never another exception. Files are drawn
three ways: raw bytes under each suffix; a valid file of each format with bytes flipped,
cut or inserted; and files written by the formats' own libraries (``numpy.savez``,
``scipy.io.savemat``, CSV text) with random entries (names, units, meta, shapes, dtypes).
The cases tried are counted in ``TRIED["fuzz: ..."]`` (printed at the end of the session).
``HASCTL_FUZZ_SCALE`` multiplies the case counts as in ``test_fuzz.py``.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hasctl import ParameterError
from hasctl.simulation.export import FORMAT_ID, FORMATS, load_result, write
from hasctl.simulation.timeseries import TimeSeries

from .conftest import TRIED

SCALE = int(os.environ.get("HASCTL_FUZZ_SCALE", "1"))
FIXED = SCALE == 1
SET = settings(deadline=None, max_examples=60 * SCALE, derandomize=FIXED,
               suppress_health_check=[HealthCheck.too_slow,
                                      HealthCheck.function_scoped_fixture])


def _valid_series() -> TimeSeries:
    t = np.arange(5) * 1e-3
    data = np.vstack([t, np.sin(t * 1e3), np.linspace(-1.0, 1.0, 5)])
    meta = {"scenario": "step", "strategy": "pid", "loop_rate_hz": 1e4, "log_every": 10,
            "log_rate_hz": 1e3, "provenance": "scenario step; strategy pid"}
    return TimeSeries(("t", "theta_c", "F_fight"), ("s", "mrad", "kN"), data, meta)


def _assert_reads(path):
    """A well-formed TimeSeries, or one ParameterError line naming the file."""
    try:
        ts = load_result(path)
    except ParameterError as exc:
        msg = str(exc)
        assert "\n" not in msg and str(path) in msg, msg
        assert len(msg) <= 2000, len(msg)
        return False
    assert ts.names[0] == "t" and len(set(ts.names)) == len(ts.names)
    assert ts.data.shape == (len(ts.names), len(ts)) and len(ts) >= 1
    assert np.all(np.isfinite(ts.time)) and np.all(np.diff(ts.time) > 0)
    assert set(ts.units) == set(ts.names)
    return True


@pytest.fixture(scope="module")
def valid_bytes(tmp_path_factory):
    d = tmp_path_factory.mktemp("valid")
    out = {}
    for fmt in FORMATS:
        p = write(_valid_series(), d / f"v.{fmt}")
        assert load_result(p).names == ("t", "theta_c", "F_fight")   # the seed reads back
        out[fmt] = p.read_bytes()
    return out


@pytest.mark.parametrize("fmt", FORMATS)
@SET
@given(raw=st.binary(max_size=400))
def test_fuzz_raw_bytes(fmt, raw, tmp_path):
    path = tmp_path / f"f.{fmt}"
    path.write_bytes(raw)
    _assert_reads(path)
    TRIED[f"fuzz: time-series raw bytes (.{fmt})"] += 1


@st.composite
def _mutated(draw, data: bytes):
    b = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["flip", "cut", "insert", "truncate"]))
        i = draw(st.integers(0, max(len(b) - 1, 0)))
        if kind == "flip" and b:
            b[i] ^= 1 << draw(st.integers(0, 7))
        elif kind == "cut" and b:
            del b[i:i + draw(st.integers(1, 16))]
        elif kind == "insert":
            b[i:i] = draw(st.binary(min_size=1, max_size=16))
        else:
            del b[draw(st.integers(0, len(b))):]
    return bytes(b)


@pytest.mark.parametrize("fmt", FORMATS)
@SET
@given(data=st.data())
def test_fuzz_mutated_files(fmt, data, valid_bytes, tmp_path):
    path = tmp_path / f"m.{fmt}"
    path.write_bytes(data.draw(_mutated(valid_bytes[fmt]), label="bytes"))
    _assert_reads(path)
    TRIED[f"fuzz: time-series mutated files (.{fmt})"] += 1


NAME = st.one_of(st.sampled_from(["t", "theta_c", "x", "names", "units", "meta", "end"]),
                 st.text(max_size=8))
ARRAY = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6).map(np.array),
    st.sampled_from([np.arange(4.0), np.arange(3.0)[::-1], np.zeros((2, 2)),
                     np.array([1, 2, 3]), np.array(["a", "b"]), np.array(True),
                     np.array(np.nan), np.array([]), np.arange(4.0) + 1j]))
META = st.one_of(
    st.just({"format": FORMAT_ID}),
    st.dictionaries(st.sampled_from(["format", "scenario", "log_every", "loop_rate_hz",
                                     "x"]),
                    st.one_of(st.just(FORMAT_ID), st.text(max_size=5),
                              st.integers(-5, 10**20), st.floats(), st.booleans(),
                              st.none()), max_size=5))


@SET
@given(entries=st.dictionaries(NAME, ARRAY, max_size=4),
       names=st.one_of(st.none(), st.lists(NAME, max_size=4)),
       units=st.one_of(st.none(), st.lists(st.text(max_size=4), max_size=4)),
       meta=st.one_of(st.none(), META, st.text(max_size=10)))
def test_fuzz_npz_entries(entries, names, units, meta, tmp_path):
    doc = {k: v for k, v in entries.items() if k and k.isidentifier()}
    if names is not None:
        doc["names"] = np.array(names if names else [], dtype=str)
    if units is not None:
        doc["units"] = np.array(units if units else [], dtype=str)
    if meta is not None:
        try:
            doc["meta"] = np.array(json.dumps(meta) if isinstance(meta, dict) else meta)
        except (TypeError, ValueError):
            return
    path = tmp_path / "e.npz"
    np.savez(path, **doc)
    _assert_reads(path)
    TRIED["fuzz: time-series npz entries"] += 1


@SET
@given(entries=st.dictionaries(st.sampled_from(["t", "theta_c", "x", "F_fight"]), ARRAY,
                               max_size=4),
       units=st.one_of(st.none(), st.dictionaries(
           st.sampled_from(["t", "theta_c", "x", "y"]),
           st.one_of(st.text(alphabet="abcs/", max_size=4), st.integers()), max_size=4)),
       meta=st.one_of(st.none(), META))
def test_fuzz_mat_entries(entries, units, meta, tmp_path):
    doc = {k: v for k, v in entries.items() if v.dtype.kind != "c" or k != "t"}
    if units is not None:
        doc["units"] = units
    if meta is not None:
        doc["meta"] = {k: ("" if v is None else v) for k, v in meta.items()}
    path = tmp_path / "e.mat"
    try:
        scipy.io.savemat(path, doc)
    except (ValueError, TypeError, OverflowError):     # not representable in a .mat file
        return
    _assert_reads(path)
    TRIED["fuzz: time-series mat entries"] += 1


CELL = st.one_of(st.floats().map(repr), st.integers(-3, 3).map(str),
                 st.sampled_from(["", "nan", "inf", "x", "1e999", " 1", "1,2"]))


@SET
@given(header=st.lists(st.one_of(st.sampled_from(["t [s]", "x [m]", "theta_c [mrad]",
                                                  "t", "[s]", "t [s", "a b [c]"]),
                                 st.text(max_size=6)), min_size=1, max_size=4),
       comment=st.one_of(st.just("# p"), st.text(max_size=6)),
       rows=st.lists(st.lists(CELL, min_size=1, max_size=4), max_size=5))
def test_fuzz_csv_text(header, comment, rows, tmp_path):
    text = "\n".join([",".join(header), comment] + [",".join(r) for r in rows]) + "\n"
    path = tmp_path / "e.csv"
    path.write_text(text, encoding="utf-8")
    _assert_reads(path)
    TRIED["fuzz: time-series CSV text"] += 1
