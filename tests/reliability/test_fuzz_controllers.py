"""Fuzzing the loaders of a strategy's own controllers: ``[controllers.<loop>]`` tables
(num/den, ``ss = "file.npz"``, inline A, B, C, D, dt, inputs; position and force loops) and
``gains = "file.toml"``.

Asserted for every case: :func:`hasctl.controllers.load_strategy` returns a strategy or
raises a one-line :class:`~hasctl.ParameterError` (nothing else); a strategy it returns
packs for the 10 kHz loop or is refused with a one-line ParameterError (a discrete ``dt``
other than the loop's); the loaders write nothing (the folder's files are unchanged).
Documents are mutations of valid tables (a value replaced by a random one: wrong types,
NaN and infinities, huge and tiny numbers, wrong shapes) and free-form tables.
"""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tomli_w import dumps

from hasctl import ParameterError
from hasctl.controllers import load_strategy
from hasctl.controllers.kernels.layout import pack_controller

from .conftest import TRIED

SET = settings(deadline=None, max_examples=150, derandomize=True,
               suppress_health_check=[HealthCheck.too_slow,
                                      HealthCheck.function_scoped_fixture])

NUMBER = st.one_of(st.floats(), st.integers(-10**6, 10**6),
                   st.sampled_from([0.0, 1e-4, 2e-4, 1e300, -1e300, 5e-324, 1.0, -1.0]))
SCALAR = st.one_of(NUMBER, st.booleans(), st.text(max_size=12),
                   st.sampled_from(["e", "F", "v", "x", "ctrl.npz", "gains.toml", ""]))
VECTOR = st.lists(NUMBER, max_size=5)
MATRIX = st.lists(st.lists(NUMBER, min_size=0, max_size=3), max_size=3)
VALUE = st.one_of(SCALAR, VECTOR, MATRIX, st.lists(SCALAR, max_size=3),
                  st.dictionaries(st.text(max_size=4), SCALAR, max_size=2))
KEYS = ("num", "den", "dt", "ss", "A", "B", "C", "D", "inputs")
VALID_TABLES = (
    {"num": [0.05, 40.0, 2000.0], "den": [0.001, 1.0, 0.0]},
    {"num": [300.0, -290.0], "den": [1.0, -0.9], "dt": 1e-4},
    {"ss": "ctrl.npz"},
    {"A": [[-10.0]], "B": [[1.0]], "C": [[5.0]], "D": [[100.0]]},
    {"A": [[-10.0]], "B": [[1.0, 0.0]], "C": [[5.0]], "D": [[100.0, 0.001]],
     "inputs": ["e", "F"]},
)


@st.composite
def table(draw):
    t = dict(draw(st.sampled_from(VALID_TABLES)))
    for _ in range(draw(st.integers(0, 3))):
        k = draw(st.sampled_from(KEYS + ("bogus",)))
        if draw(st.integers(0, 4)) == 0:
            t.pop(k, None)
        else:
            t[k] = draw(VALUE)
    return t


@st.composite
def npz_arrays(draw):
    """Arrays for ctrl.npz: sometimes missing names, wrong shapes, non-finite values."""
    n = draw(st.integers(0, 3))
    shapes = {"A": (n, n), "B": (n, 1), "C": (1, n), "D": (1, 1)}
    out = {}
    for k, shape in shapes.items():
        if draw(st.integers(0, 9)) == 0:
            continue
        if draw(st.integers(0, 6)) == 0:
            shape = (draw(st.integers(0, 3)), draw(st.integers(0, 3)))
        vals = draw(st.lists(st.floats(width=64), min_size=int(np.prod(shape)),
                             max_size=int(np.prod(shape))))
        out[k] = np.array(vals, dtype=float).reshape(shape)
    return out


def _write_doc(path, doc) -> bool:
    try:
        path.write_text(dumps(doc), encoding="utf-8")
    except (ValueError, TypeError, OverflowError):
        return False
    return True


def _check(path):
    before = sorted(p.name for p in path.parent.iterdir())
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = load_strategy(path)
        try:
            pack_controller(s, 1e-4)
        except ParameterError as exc:
            assert "\n" not in str(exc), str(exc)
    except ParameterError as exc:
        msg = str(exc)
        assert "\n" not in msg and len(msg) <= 2000, msg
    assert sorted(p.name for p in path.parent.iterdir()) == before


@SET
@given(data=st.data())
def test_fuzz_controller_tables(data, tmp_path):
    doc = {"base": data.draw(st.sampled_from(["pid", "intelligent"])), "name": "fz",
           "controllers": {data.draw(st.sampled_from(["sha", "ema", "sha_force", "ema_force",
                                                      "x"])): data.draw(table())}}
    if data.draw(st.booleans()):
        np.savez(tmp_path / "ctrl.npz", **data.draw(npz_arrays()))
    elif (tmp_path / "ctrl.npz").exists():
        (tmp_path / "ctrl.npz").unlink()
    path = tmp_path / "strategy.toml"
    if _write_doc(path, doc):
        _check(path)
        TRIED["fuzz: strategy [controllers.<loop>] tables"] += 1


@SET
@given(data=st.data())
def test_fuzz_gains_file(data, tmp_path):
    name = data.draw(st.sampled_from(["gains.toml", "missing.toml", "", "sub/../gains.toml"]))
    gains = {"sha": {k: data.draw(st.one_of(NUMBER, SCALAR)) for k in
                     data.draw(st.lists(st.sampled_from(["kp", "ki", "kd", "omega_d", "x"]),
                                        max_size=4, unique=True))}}
    if data.draw(st.booleans()):
        gains["tuning"] = data.draw(st.dictionaries(st.text(max_size=5), SCALAR, max_size=3))
    (tmp_path / "sub").mkdir(exist_ok=True)
    if not _write_doc(tmp_path / "gains.toml", gains):
        return
    doc = {"base": "pid", "gains": data.draw(st.one_of(st.just(name), VALUE))}
    path = tmp_path / "strategy.toml"
    if _write_doc(path, doc):
        _check(path)
        TRIED["fuzz: strategy gains = \"file.toml\""] += 1


def test_bad_inputs_each_give_one_line(tmp_path):
    """The documented bad inputs, each refused with its own one-line message."""
    cases = {
        "improper": ({"num": [1.0, 2.0, 3.0], "den": [1.0, 1.0]}, "improper"),
        "nan": ({"num": [float("nan")], "den": [1.0]}, "non-finite"),
        "dt": ({"num": [1.0], "den": [1.0], "dt": -1.0}, "dt"),
        "file": ({"ss": "nope.npz"}, "not found"),
        "shape": ({"A": [[1.0, 0.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}, "shape"),
        "both": ({"num": [1.0], "den": [1.0], "ss": "x.npz"}, "exactly one"),
    }
    np.savez(tmp_path / "partial.npz", A=np.zeros((1, 1)), B=np.ones((1, 1)))
    cases["arrays"] = ({"ss": "partial.npz"}, "lacks array")
    for key, (tbl, needle) in cases.items():
        path = tmp_path / f"{key}.toml"
        path.write_text(dumps({"base": "pid", "controllers": {"sha": tbl}}), encoding="utf-8")
        try:
            load_strategy(path)
        except ParameterError as exc:
            assert needle in str(exc) and "\n" not in str(exc), (key, str(exc))
        else:
            raise AssertionError(f"{key}: accepted")


def test_bad_force_tables_each_give_one_line(tmp_path):
    """An own force controller's documented refusals: no force loop in the strategy, extra
    inputs (a force controller is error-only), a discrete dt other than the loop's, an
    unknown loop name; each one line naming the table."""
    cases = {
        "no-force-loop": ("pid", "sha_force", {"num": [1e-4], "den": [1.0]}, "force_loop"),
        "inputs": ("intelligent", "ema_force", {"A": [[-10.0]], "B": [[1.0, 0.0]],
                                                "C": [[5.0]], "D": [[1e-3, 0.0]],
                                                "inputs": ["e", "F"]}, "error-only"),
        "inputs-tf": ("intelligent", "sha_force", {"num": [1e-4], "den": [1.0],
                                                   "inputs": ["e", "v"]}, "error-only"),
        "loop": ("intelligent", "sha_forse", {"num": [1e-4], "den": [1.0]}, "sha_force"),
        "improper": ("intelligent", "sha_force", {"num": [1.0, 2.0], "den": [1.0]},
                     "improper"),
    }
    for key, (base, loop, tbl, needle) in cases.items():
        path = tmp_path / f"{key}.toml"
        path.write_text(dumps({"base": base, "controllers": {loop: tbl}}), encoding="utf-8")
        try:
            load_strategy(path)
        except ParameterError as exc:
            assert needle in str(exc) and "\n" not in str(exc), (key, str(exc))
        else:
            raise AssertionError(f"{key}: accepted")
    path = tmp_path / "dt.toml"
    path.write_text(dumps({"base": "intelligent", "controllers": {"ema_force": {
        "num": [1e-3, -0.9e-3], "den": [1.0, -0.5], "dt": 2e-4}}}), encoding="utf-8")
    try:
        pack_controller(load_strategy(path), 1e-4)
    except ParameterError as exc:
        assert "ema_force.dt" in str(exc) and "\n" not in str(exc), str(exc)
    else:
        raise AssertionError("dt: accepted")
