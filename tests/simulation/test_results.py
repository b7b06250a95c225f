"""SimulationResult's python-control conventions, its exports (.npz, .mat, .csv) and
load_result, and hasctl simulate --format / --log-rate."""

import json
import sys

import numpy as np
import pytest
import scipy.io

from hasctl import ParameterError
from hasctl.cli import main
from hasctl.commands.simulate import log_every_for_rate
from hasctl.controllers.strategies import STRATEGIES
from hasctl.parameters import TABLE5
from hasctl.plant.layout import STATE_NAMES
from hasctl.simulation import load_scenario, simulate
from hasctl.simulation.export import MATLAB_NAME_MAX, check_matlab_name, load_result
from hasctl.simulation.results import SIGNALS

SHORT = ('base = "step"\nduration = 0.3\n[load]\nstart_time = 0.1\nhold_time = 0.05\n')


@pytest.fixture(scope="module")
def short_file(tmp_path_factory):
    f = tmp_path_factory.mktemp("sc") / "short.toml"
    f.write_text(SHORT)
    return f


@pytest.fixture(scope="module")
def res(short_file):
    return simulate(load_scenario(short_file), STRATEGIES["intelligent"], log_every=3)


# ------------------------------------------------------ python-control conventions

def test_time_states_inputs_outputs_from_the_raw_log(res):
    r_c = TABLE5.surface.radius
    assert np.array_equal(res.time, res.raw("t"))
    assert res.states.shape == (8, len(res.time)) and res.state_labels == STATE_NAMES
    # the display units, derived here from the SI log: p_f [Pa -> MPa], F_load [N -> kN]
    k = res.state_labels.index("p_f")
    assert np.array_equal(res.states[k], res.raw("p_f") * 1e-6)
    assert res.input_labels == ("u_sv", "u_m", "F_load")
    assert np.array_equal(res.inputs[2], res.raw("F_load") * 1e-3)
    j = res.output_labels.index("theta_c")
    assert np.array_equal(res.outputs[j], res.raw("x_c") / r_c * 1e3 * 1.0)   # [rad -> mrad]
    assert np.array_equal(res["F_fight"], (res.raw("F_s") - res.raw("F_m")) * 1e-3)
    # the three groups and t are every signal of SIGNALS, each once
    names = ("t",) + res.input_labels + res.output_labels + res.state_labels
    assert sorted(names) == sorted(n for n, *_ in SIGNALS)
    assert res.units["theta_c"] == "mrad" and res.units["p_f"] == "MPa"
    assert "theta_c" in res and "theta" not in res


def test_unknown_name_one_line_with_close_match(res):
    with pytest.raises(ParameterError, match=r"unknown signal 'theta_cc' \(did you mean "
                                             r"'theta_c'\?\); allowed: t, ") as exc:
        res["theta_cc"]
    assert "\n" not in str(exc.value)


def test_to_pandas(res, monkeypatch):
    pd = pytest.importorskip("pandas")
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == [n for n, *_ in SIGNALS]
    assert np.array_equal(df["theta_c"].to_numpy(), res["theta_c"])
    assert df.attrs["units"]["F_fight"] == "kN" and df.attrs["meta"]["log_every"] == 3
    monkeypatch.setitem(sys.modules, "pandas", None)     # as if not installed
    with pytest.raises(ParameterError, match="pip install pandas"):
        res.to_pandas()


def test_plot_returns_a_control_plot(res):
    import control
    import matplotlib.pyplot as plt
    cplt = res.plot()
    assert isinstance(cplt, control.ControlPlot) and cplt.axes.shape == (4, 1)
    assert cplt.lines[0, 0][-1] is cplt.axes[0, 0].lines[-1]
    np.testing.assert_array_equal(cplt.lines[0, 0][-1].get_ydata(), res["theta_c"])
    plt.close(cplt.figure)


# ---------------------------------------------------------------- exports

def test_matlab_names():
    for n, *_ in SIGNALS:
        assert check_matlab_name(n) == n and len(n) <= MATLAB_NAME_MAX
    for bad in ("1x", "_x", "a-b", "end", "units", "x" * 32, "θ"):
        with pytest.raises(ParameterError, match="not a MATLAB variable name"):
            check_matlab_name(bad)


def test_to_mat_read_by_scipy(res, tmp_path):
    path = res.to_mat(tmp_path / "run.mat")
    m = scipy.io.loadmat(path)        # scipy's own reader, not ours
    for n, unit, *_ in SIGNALS:
        assert m[n].shape == (len(res.time), 1) and m[n].dtype == np.float64
        assert np.array_equal(m[n][:, 0], res[n])        # exact: float64 written as is
        assert m["units"][n][0, 0][0] == unit
    meta = m["meta"]
    assert meta["scenario"][0, 0][0] == "step" and meta["strategy"][0, 0][0] == "intelligent"
    assert meta["log_rate_hz"][0, 0][0, 0] == 10000.0 / 3


def test_to_npz_read_by_numpy(res, tmp_path):
    path = res.to_npz(tmp_path / "run.npz")
    with np.load(path, allow_pickle=False) as z:   # no pickles needed
        assert list(z["names"]) == [n for n, *_ in SIGNALS]
        assert list(z["units"]) == [u for _n, u, *_ in SIGNALS]
        for n, *_ in SIGNALS:
            assert np.array_equal(z[n], res[n])
        assert json.loads(str(z["meta"]))["log_every"] == 3


@pytest.mark.parametrize("fmt", ["npz", "mat", "csv"])
def test_load_result_round_trip(res, tmp_path, fmt):
    path = getattr(res, f"to_{fmt}")(tmp_path / f"run.{fmt}")
    ts = load_result(path)
    assert ts.names == tuple(n for n, *_ in SIGNALS)
    assert ts.units == res.units
    for n in ts.names:
        if fmt == "csv":
            # %.9g: 9 significant digits, a relative rounding of at most 5e-9
            np.testing.assert_allclose(ts[n], res[n], rtol=5e-9, atol=0.0)
        else:
            assert np.array_equal(ts[n], res[n])
    if fmt != "csv":
        assert ts.meta["provenance"] == res.provenance_line()
        assert ts.meta["log_every"] == 3 and ts.meta["loop_rate_hz"] == 10000.0
    else:
        assert ts.meta == {}            # plain CSV: the provenance lives beside the file
    assert len(ts) == len(res.time) and np.array_equal(ts.time, ts["t"])


def test_csv_layout_is_plain_csv(res, tmp_path):
    """to_csv writes one header row and the rows only (%.9g), nothing else."""
    path = res.to_csv(tmp_path / "run.csv")
    cols = res.columns()
    expected = tmp_path / "expected.csv"
    np.savetxt(expected, np.column_stack(list(cols.values())), delimiter=",",
               header=",".join(cols), comments="", fmt="%.9g")
    assert path.read_bytes() == expected.read_bytes()
    assert not any(line.startswith("#") for line in path.read_text().splitlines())


def test_csv_reads_as_numbers_with_pandas(res, tmp_path):
    # the check: pandas.read_csv(path) gives numeric columns, one row per sample
    pd = pytest.importorskip("pandas")
    path = res.to_csv(tmp_path / "timeseries.csv")
    df = pd.read_csv(path)
    assert list(df.columns) == list(res.columns())
    # numbers, not text (flags such as a limit indicator read as integers)
    assert all(pd.api.types.is_numeric_dtype(df[c]) for c in df.columns)
    assert len(df) == len(res.time)
    # %.9g: 9 significant digits, a relative rounding of at most 5e-9
    np.testing.assert_allclose(df["theta_c [mrad]"].to_numpy(), res["theta_c"], rtol=5e-9)


def test_csv_of_the_older_layout_still_reads(res, tmp_path):
    # files written before the CSV became plain carry '# <provenance>' after the header
    cols = res.columns()
    old = tmp_path / "old.csv"
    np.savetxt(old, np.column_stack(list(cols.values())), delimiter=",",
               header=",".join(cols) + "\n# " + res.provenance_line(), comments="",
               fmt="%.9g")
    ts = load_result(old)
    assert ts.meta == {"provenance": res.provenance_line()}
    assert len(ts) == len(res.time)
    np.testing.assert_allclose(ts["theta_c"], res["theta_c"], rtol=5e-9)   # %.9g


def test_failed_write_leaves_nothing(res, tmp_path, monkeypatch):
    import scipy.io as sio
    target = tmp_path / "run.mat"
    target.write_bytes(b"old")

    def boom(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(sio, "savemat", boom)
    with pytest.raises(OSError):
        res.to_mat(target)
    assert target.read_bytes() == b"old" and sorted(tmp_path.iterdir()) == [target]


@pytest.mark.parametrize("name, content, match", [
    ("missing.npz", None, "not found"),
    ("run.txt", b"x", "suffix '.txt' is not known"),
    ("bad.npz", b"PK\x03\x04garbage", "not a readable .npz file"),
    ("bad.mat", b"\x00" * 200, "not a readable .mat file|has no struct"),
    ("bad.csv", b"\xff\xfe", "not UTF-8"),
    ("short.csv", b"t [s]\n", "not a hasctl CSV time series"),
    ("cols.csv", b"t [s],x [m]\n# p\n0,1\n1\n", "is not 2 numbers|rows of"),
    ("back.csv", b"t [s],x [m]\n# p\n1,1\n0,1\n", "not finite and strictly increasing"),
    ("first.csv", b"x [m],t [s]\n# p\n1,0\n2,1\n", "first signal"),
])
def test_load_result_errors(tmp_path, name, content, match):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ParameterError, match=match) as exc:
        load_result(path)
    assert "\n" not in str(exc.value) and str(path) in str(exc.value)


def test_load_result_foreign_npz_and_mat(tmp_path):
    np.savez(tmp_path / "f.npz", t=np.arange(3.0))
    with pytest.raises(ParameterError, match="has no names, units, meta entry"):
        load_result(tmp_path / "f.npz")
    scipy.io.savemat(tmp_path / "f.mat", {"t": np.arange(3.0)})
    with pytest.raises(ParameterError, match="has no struct 'units'"):
        load_result(tmp_path / "f.mat")
    scipy.io.savemat(tmp_path / "g.mat", {"t": np.arange(3.0), "units": {"t": "s"},
                                          "meta": {"format": "other/2"}})
    with pytest.raises(ParameterError, match="meta.format = 'other/2'"):
        load_result(tmp_path / "g.mat")


# -------------------------------------------------------------- command line

def test_log_every_for_rate():
    assert log_every_for_rate(10000.0, 1000.0, 50000) == 10
    assert log_every_for_rate(10000.0, 10000.0, 50000) == 1
    assert log_every_for_rate(10000.0, 3333.333333, 50000) == 3   # 10 digits of 10 kHz / 3
    for bad in (3000.0, 20000.0, 0.0, -1.0, float("nan"), float("inf"), 0.1):
        with pytest.raises(ParameterError, match="--log-rate") as exc:
            log_every_for_rate(10000.0, bad, 50000)
        assert "\n" not in str(exc.value)
    with pytest.raises(ParameterError, match=r"whole-number rates: 10000, 5000, 2500, 2000, "
                                             r"1250, 1000, "):
        log_every_for_rate(10000.0, 3000.0, 50000)
    # 0.1 Hz would keep one sample in 100 000: more than the run's 50 000
    with pytest.raises(ParameterError, match=r"in \[1, 50000\]"):
        log_every_for_rate(10000.0, 0.1, 50000)


@pytest.mark.parametrize("fmt", ["npz", "mat"])
def test_cli_format_and_log_rate(short_file, tmp_path, capsys, fmt):
    out = tmp_path / "out"
    assert main(["simulate", "--scenario", str(short_file), "--strategy", "pid",
                 "--out", str(out), "--format", fmt, "--log-rate", "1000"]) == 0
    assert f"timeseries.{fmt}" in capsys.readouterr().out
    assert not (out / "timeseries.csv").exists()
    ts = load_result(out / f"timeseries.{fmt}")
    assert ts.meta["log_every"] == 10 and ts.meta["log_rate_hz"] == 1000.0
    # 0.3 s at 1 kHz: samples 0, 10, 20, ... of 3000 -> 300 rows, 1 ms apart
    assert len(ts) == 300
    np.testing.assert_allclose(np.diff(ts.time), 1e-3, rtol=1e-9)  # k dt products, rounding
    api = simulate(load_scenario(short_file), STRATEGIES["pid"], log_every=10)
    assert np.array_equal(ts["theta_c"], api["theta_c"])


def test_cli_flag_errors(short_file, tmp_path, capsys):
    argv = ["simulate", "--scenario", str(short_file)]
    assert main(argv + ["--log-rate", "3000"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "whole-number rates: 10000, 5000" in err
    with pytest.raises(SystemExit) as exc:      # argparse: mutually exclusive
        main(argv + ["--log-rate", "1000", "--log-every", "10"])
    assert exc.value.code == 2
    assert "not allowed with" in capsys.readouterr().err
    assert main(argv + ["--format", "mat"]) == 2
    assert "give --out DIR" in capsys.readouterr().err


def test_docs_signal_table_is_generated():
    """docs/results.md's table is signals_markdown()'s output (names and units' one home)."""
    from pathlib import Path

    from hasctl.display import signals_markdown
    doc = (Path(__file__).resolve().parents[2] / "docs" / "results.md").read_text("utf-8")
    inner = doc.split("<!-- signals:begin -->\n", 1)[1].split("\n<!-- signals:end -->", 1)[0]
    assert inner == signals_markdown()
    for n, unit, *_ in SIGNALS:
        assert f"| `{n}` | {unit} |" in inner
