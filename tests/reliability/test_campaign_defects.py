"""Reliability II: each class of defect found by the hostile-user campaign, pinned.

1. an unstable run never prints numbers (linear pre-check; the engine's envelope is
   in ``test_divergence.py``);
2. tuning checkpoints know what they belong to;
3. no traceback from any input;
4. contradictory settings are refused with the reason;
5. output folders: a command owns only its files, one writer at a time.

Every row here is written against the command line or the public API, so the same
file can be run against an older checkout to show which defects existed there.
"""

from __future__ import annotations

import fcntl
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from _interrupt import paused_command
from hasctl import ParameterError
from hasctl.cli import main

from .conftest import TRIED

SHORT = ('name = "short"\nduration = 0.02\n[command]\nkind = "step"\n'
         '[load]\nenabled = false\n')
UNSTABLE_PID = 'base = "pid"\n[gains.sha]\nki = 1e7\n'   # pole 175.8 +- 1592j rad/s (10 kHz)


def run_cli(argv, capsys):
    """``hasctl argv`` in this process: (exit code, stdout, stderr)."""
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected ONE stderr line, got {lines}"
    assert "Traceback" not in err and "internal error" not in err, err
    return lines[0]


# ---------------------------------------------------------------- 1. unstable runs


def test_unstable_fixed_gain_run_is_refused_with_its_pole(tmp_path, capsys):
    (tmp_path / "u.toml").write_text(UNSTABLE_PID, encoding="utf-8")
    rc, out, err = run_cli(["simulate", "--strategy", tmp_path / "u.toml", "--json"], capsys)
    assert rc == 2
    line = one_error_line(err)
    assert "unstable" in line and "pole" in line and "rad/s" in line and "--force" in line
    assert out == ""                      # no metric printed
    TRIED["reliability II classes (unstable run)"] += 1


def test_unstable_run_refused_before_writing_anything(tmp_path, capsys):
    (tmp_path / "u.toml").write_text(UNSTABLE_PID, encoding="utf-8")
    rc, _out, err = run_cli(["simulate", "--strategy", tmp_path / "u.toml", "--out",
                             tmp_path / "run"], capsys)
    assert rc == 2 and not (tmp_path / "run" / "metrics.json").exists()
    one_error_line(err)
    TRIED["reliability II classes (unstable run)"] += 1


def test_scheduled_strategy_with_an_unstable_corner_warns(tmp_path, capsys):
    from hasctl.analysis.precheck import linear_precheck
    from hasctl.controllers.strategies import load_strategy
    from hasctl.parameters import TABLE5
    (tmp_path / "s.toml").write_text('base = "intelligent"\n[ranges]\nsha_ki = [1.0, 1e7]\n',
                                     encoding="utf-8")
    check = linear_precheck(load_strategy(tmp_path / "s.toml"), TABLE5)
    # K_max corners have SHA ki = 1e7 (unstable, as the fixed-gain case above); K_min
    # corners have ki = 1 (stable): exactly two of four corners fail.
    assert check.scheduled and [ok for _l, ok, _p in check.cases] == [True, True, False, False]
    (tmp_path / "sc.toml").write_text(SHORT, encoding="utf-8")
    rc, _out, err = run_cli(["simulate", "--strategy", tmp_path / "s.toml", "--scenario",
                             tmp_path / "sc.toml", "--json"], capsys)
    assert rc == 0, err
    assert "warning: linear pre-check" in err and "K_max" in err
    TRIED["reliability II classes (unstable run)"] += 1


def test_precheck_agrees_with_the_closed_loop_poles_of_python_control():
    """The pre-check's pole is that of the discrete-time loop assembled by python-control
    (``tests/_discrete_loop.py``: zero-order-hold plant, the kernel's PID as C(z))."""
    import dataclasses

    from _discrete_loop import pid_z, reference_rightmost
    from hasctl.analysis.precheck import linear_precheck
    from hasctl.controllers.strategies import STRATEGIES
    from hasctl.parameters import TABLE5
    st = STRATEGIES["pid"]
    g = dataclasses.replace(st.gains, sha=dataclasses.replace(st.gains.sha, ki=1e7))
    check = linear_precheck(st.replace(gains=g), TABLE5)
    ref = reference_rightmost(pid_z(g.sha.kp, g.sha.ki, g.sha.kd, g.sha.omega_d),
                              pid_z(g.ema.kp, g.ema.ki, g.ema.kd, g.ema.omega_d))
    # control.feedback of transfer functions against the direct matrix assembly: 1e-6
    # relative covers the eigen-solvers on two realisations of the same loop.
    assert abs(check.cases[0][2] - ref) <= 1e-6 * abs(ref)
    assert not check.stable and ref.real > 0
    TRIED["reliability II classes (unstable run)"] += 1


# ------------------------------------------------------------- 2. checkpoints


def _quick_tune(tmp_path, capsys, *extra):
    return run_cli(["tune", "--quick", "--workers", "1", "--out", tmp_path / "g.toml",
                    "--checkpoint", tmp_path / "c.json", *extra], capsys)


@pytest.mark.parametrize("change, name", [
    (["--weight", "high"], "weight"),
    (["--seed", "7"], "seed"),
    (["--params", "{d}/p.toml"], "parameters"),
    (["--strategy", "intelligent"], "strategy"),
])
def test_checkpoint_refused_when_the_problem_changed(tmp_path, capsys, change, name):
    (tmp_path / "p.toml").write_text("[sha]\nbulk_modulus = 7e8\n", encoding="utf-8")
    rc, _o, err = _quick_tune(tmp_path, capsys)
    assert rc == 0, err
    change = [c.replace("{d}", str(tmp_path)) for c in change]
    rc, _o, err = _quick_tune(tmp_path, capsys, "--resume", *change)
    assert rc == 2
    line = one_error_line(err)
    assert "checkpoint" in line and name in line
    TRIED["reliability II classes (checkpoints)"] += 1


def test_checkpoint_resumes_unchanged_problem(tmp_path, capsys):
    assert _quick_tune(tmp_path, capsys)[0] == 0
    first = (tmp_path / "g.toml").read_text(encoding="utf-8")
    rc, _o, err = _quick_tune(tmp_path, capsys, "--resume")
    assert rc == 0, err
    second = (tmp_path / "g.toml").read_text(encoding="utf-8")

    def gains(text):       # the date line differs between the two writes
        return [ln for ln in text.splitlines() if ln.startswith(("kp", "ki", "kd"))]
    assert gains(first) == gains(second)
    TRIED["reliability II classes (checkpoints)"] += 1


def test_checkpoint_refused_when_the_sources_changed(tmp_path, monkeypatch):
    """The version string does not change between builds: the source digest does."""
    from hasctl.tuning import run as run_mod
    from hasctl.tuning.settings import TUNE_SCENARIO, TuneSettings
    sc = TUNE_SCENARIO.replace(duration=0.3, load=TUNE_SCENARIO.load.__class__(enabled=False))
    kw = dict(settings=TuneSettings(n_particles=2, max_iter=1), out=False, workers=1,
              checkpoint=tmp_path / "c.json", scenario=sc)
    run_mod.tune("pid", **kw)
    monkeypatch.setattr(run_mod, "source_digest", lambda: "0" * 64)
    with pytest.raises(ParameterError, match="problem.source_digest"):
        run_mod.tune("pid", resume=True, **kw)
    TRIED["reliability II classes (checkpoints)"] += 1


def test_problem_fingerprint_covers_every_setting():
    """Each setting that changes the problem changes a named entry of the fingerprint."""
    import dataclasses

    from hasctl.controllers.tuned import tuned_pid_gains
    from hasctl.parameters import TABLE5
    from hasctl.plant import Plant
    from hasctl.tuning.problems import intelligent_problem, pid_problem
    from hasctl.tuning.run import problem_fingerprint
    from hasctl.tuning.settings import TUNE_SCENARIO
    lin = Plant(TABLE5).linear()
    base = problem_fingerprint("pid", "default", 0.5, TABLE5, TUNE_SCENARIO, pid_problem(lin))
    variants = {
        "weight_mrad_s_per_kN": problem_fingerprint("pid", "default", 0.6, TABLE5,
                                                    TUNE_SCENARIO, pid_problem(lin)),
        "parameters": problem_fingerprint("pid", "default", 0.5,
                                          TABLE5.replace(sha__bulk_modulus=7e8),
                                          TUNE_SCENARIO, pid_problem(lin)),
        "scenario": problem_fingerprint("pid", "default", 0.5, TABLE5,
                                        TUNE_SCENARIO.replace(duration=3.6), pid_problem(lin)),
    }
    prob = pid_problem(lin)
    space = dataclasses.replace(prob.space, upper=tuple(u * 2 for u in prob.space.upper))
    variants["search_space"] = problem_fingerprint("pid", "default", 0.5, TABLE5,
                                                   TUNE_SCENARIO,
                                                   dataclasses.replace(prob, space=space))
    g = tuned_pid_gains("default")
    other = dataclasses.replace(g, sha=dataclasses.replace(g.sha, kp=g.sha.kp * 1.01))
    a = problem_fingerprint("intelligent", "default", 0.5, TABLE5, TUNE_SCENARIO,
                            intelligent_problem(lin, g))
    b = problem_fingerprint("intelligent", "default", 0.5, TABLE5, TUNE_SCENARIO,
                            intelligent_problem(lin, other))
    assert [k for k in a if a[k] != b[k]] == ["strategy_base"]
    for key, fp in variants.items():
        assert [k for k in base if base[k] != fp[k]] == [key], key
    TRIED["reliability II classes (checkpoints)"] += 1


# ------------------------------------------------------ 3./4. input -> one line, exit 2

HUGE = "1" + "0" * 30
BAD = [
    # (class, files, argv, fragments of the one error line)
    ("strategy gains is a scalar", {"s.toml": 'base = "pid"\ngains = 5\n'},
     ["simulate", "--strategy", "{d}/s.toml"], ["gains", "table", "5"]),
    ("scenario load is a scalar", {"s.toml": "load = 5\n"},
     ["simulate", "--scenario", "{d}/s.toml"], ["[load]", "table"]),
    ("scenario base is a table", {"s.toml": "[base]\nx = 1\n"},
     ["simulate", "--scenario", "{d}/s.toml"], ["scenario", "unknown"]),
    ("strategy base is a list", {"s.toml": "base = [1, 2]\n"},
     ["simulate", "--strategy", "{d}/s.toml"], ["strategy", "[1, 2]", "unknown"]),
    ("strategy ranges is a scalar", {"s.toml": 'base = "intelligent"\nranges = 1.5\n'},
     ["simulate", "--strategy", "{d}/s.toml"], ["[ranges]", "table", "1.5"]),
    ("strategy name is a number", {"s.toml": "name = 3.0\n"},
     ["simulate", "--strategy", "{d}/s.toml"], ["strategy.name", "3.0", "string"]),
    ("parameter section is a scalar", {"p.toml": "sha = 2\n"},
     ["model", "--params", "{d}/p.toml"], ["[sha]", "table"]),
    ("gain file section is a scalar", {"g.toml": "sha = 2\n"},
     ["frequency", "--quick", "--gains", "{d}/g.toml", "--out", "{d}/o"], ["[sha]", "table"]),
    ("config design is a scalar", {"c.toml": "design = 1\n"},
     ["simulate", "--config", "{d}/c.toml"], ["[design]", "table"]),
    ("integer too large for a float", {"p.toml": f"[sha]\nbulk_modulus = {'9' * 400}\n"},
     ["model", "--params", "{d}/p.toml"], ["sha.bulk_modulus", "too large", "Pa"]),
    ("efficiency overflows a derived quantity", {"p.toml": "[ema]\nefficiency = 1e-300\n"},
     ["model", "--params", "{d}/p.toml"], ["ema.efficiency", "1e-300", "coefficient"]),
    ("radius overflows a derived quantity", {"p.toml": "[surface]\nradius = 1e300\n"},
     ["model", "--params", "{d}/p.toml"], ["surface.radius", "1e+300", "m", "coefficient"]),
    ("chamber volume overflows a derived quantity",
     {"p.toml": "[sha]\nchamber_volume = 1e-300\n"},
     ["model", "--params", "{d}/p.toml"], ["sha.chamber_volume", "1e-300", "m^3"]),
    ("file not UTF-8", {"p.toml": b"[sha]\nbulk_modulus = 7e8 # \xff\xfe\n"},
     ["model", "--params", "{d}/p.toml"], ["p.toml", "UTF-8"]),
    ("file is binary", {"p.toml": bytes(range(256))},
     ["model", "--params", "{d}/p.toml"], ["p.toml"]),
    ("file is a folder", {"p.toml/x": ""}, ["model", "--params", "{d}/p.toml"],
     ["p.toml", "directory"]),
    ("unsupported figure extension", {}, ["fuzzy", "position", "--out", "{d}/f.xyz"],
     ["f.xyz", "'xyz'", "not supported", "png"]),
    ("absurd --log-every", {}, ["simulate", "--log-every", HUGE], ["log_every", "samples"]),
    ("absurd --grid", {}, ["fuzzy", "position", "--grid", HUGE], ["--grid", "[2, 1001]"]),
    ("absurd --particles", {}, ["tune", "--quick", "--particles", HUGE, "--out", "{d}/g.toml"],
     ["particles", "[2, 10000]"]),
    ("absurd --workers", {}, ["tune", "--workers", HUGE, "--out", "{d}/g.toml"],
     ["--workers", "[1, 4096]"]),
    ("negative --seed", {}, ["tune", "--seed", "-1", "--out", "{d}/g.toml"], ["seed", "-1"]),
    ("long value shortened", {}, ["simulate", "--scenario", "x" * 5000],
     ["scenario", "xxx", "neither a known name"]),
    # 4. contradictory settings
    ("command starts after the run ends",
     {"s.toml": "duration = 1.0\n[command]\nstart_time = 1.5\n[load]\nenabled = false\n"},
     ["simulate", "--scenario", "{d}/s.toml"], ["command.start_time", "1.5 s", "duration"]),
    ("sine at Nyquist",
     {"s.toml": 'sample_rate = 10000.0\n[command]\nkind = "sine"\nfrequency = 5000.0\n'},
     ["simulate", "--scenario", "{d}/s.toml"], ["command.frequency", "5000 Hz", "Nyquist"]),
    ("chirp end above Nyquist", {"s.toml": '[command]\nkind = "chirp"\nf_end = 7000.0\n'},
     ["simulate", "--scenario", "{d}/s.toml"], ["command.f_end", "7000 Hz", "Nyquist"]),
    ("multisine component above Nyquist",
     {"s.toml": '[command]\nkind = "multisine"\nfrequencies = [1.0, 6000.0]\n'},
     ["simulate", "--scenario", "{d}/s.toml"], ["command.frequencies[1]", "Nyquist"]),
    ("scheduler faster than the loop",
     {"s.toml": 'base = "intelligent"\nschedule_rate = 20000.0\n'},
     ["simulate", "--strategy", "{d}/s.toml"], ["schedule_rate", "20000 Hz", "sample rate"]),
    ("derivative filter above Nyquist",
     {"s.toml": 'base = "pid"\n[gains.sha]\nomega_d = 40000.0\n'},
     ["simulate", "--strategy", "{d}/s.toml"], ["omega_d", "40000 rad/s", "Nyquist"]),
    ("tune output is a folder", {"d/x": ""}, ["tune", "--out", "{d}/d"], ["--out", "folder"]),
    ("tune checkpoint is a folder", {"d/x": ""},
     ["tune", "--out", "{d}/g.toml", "--checkpoint", "{d}/d"], ["--checkpoint", "folder"]),
    ("simulate output is a file", {"f": "x"}, ["simulate", "--out", "{d}/f"],
     ["--out", "not a folder"]),
    ("report output is a file", {"f": "x"}, ["report", "--quick", "--out", "{d}/f"],
     ["--out", "not a folder"]),
    ("resume without checkpoint", {}, ["tune", "--resume", "--out", "{d}/g.toml"],
     ["--resume", "--checkpoint"]),
]


@pytest.mark.parametrize("files, argv, fragments", [r[1:] for r in BAD], ids=[r[0] for r in BAD])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, files, argv, fragments):
    for name, content in files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    t0 = time.perf_counter()
    rc, out, err = run_cli([a.replace("{d}", str(tmp_path)) for a in argv], capsys)
    assert rc == 2, (rc, out[-300:], err)
    line = one_error_line(err)
    for frag in fragments:
        assert frag in line, f"{frag!r} not in {line!r}"
    assert len(line) <= 1200, len(line)        # long values are shortened
    assert time.perf_counter() - t0 < 60       # refused before any long work (generous)
    TRIED["reliability II classes (input)"] += 1


def test_negative_numbers_in_e_notation_are_values(capsys):
    rc, out, err = run_cli(["fuzzy", "position", "--at", "-1e-3", "-2.5E+1", "--json"], capsys)
    assert rc == 0, err
    doc = json.loads(out)
    assert json.dumps(doc)         # the firing table for e = -0.001, de = -25 was printed
    TRIED["reliability II classes (input)"] += 1


def test_workers_beyond_the_cpus_are_capped_and_said(tmp_path, capsys):
    from hasctl.simulation.workers import available_cpus
    n = available_cpus()
    rc, _o, err = run_cli(["--validate-only", "tune", "--quick", "--workers", n + 5,
                           "--out", tmp_path / "g.toml"], capsys)
    assert rc == 0, err
    assert f"--workers = {n + 5} exceeds the {n} CPUs" in err and err.count("\n") == 1
    TRIED["reliability II classes (input)"] += 1


@pytest.mark.parametrize("fn, fragments", [
    (lambda: __import__("hasctl.simulation", fromlist=["x"]).SCENARIOS["step"]
     .replace(duraton=1.0), ["duraton", "did you mean 'duration'"]),
    (lambda: __import__("hasctl.controllers", fromlist=["x"]).STRATEGIES["pid"]
     .replace(feedfoward=True), ["feedfoward", "did you mean 'feedforward'"]),
    (lambda: __import__("hasctl.simulation", fromlist=["x"]).SCENARIOS["step"]
     .replace(name=["a"]), ["scenario.name", "['a']", "string"]),
    (lambda: __import__("hasctl.controllers", fromlist=["x"]).STRATEGIES["pid"]
     .replace(name=1), ["strategy.name", "1", "string"]),
    (lambda: __import__("hasctl.parameters", fromlist=["x"]).TABLE5.replace(name=2.0),
     ["name", "2.0", "string"]),
], ids=["scenario unknown field", "strategy unknown field", "scenario name type",
        "strategy name type", "parameter set name type"])
def test_api_replace_refuses_unknown_fields_and_wrong_text_types(fn, fragments):
    with pytest.raises(ParameterError) as exc:
        fn()
    for frag in fragments:
        assert frag in str(exc.value)
    TRIED["reliability II classes (input)"] += 1


def test_wall_time_cap_nan_is_refused():
    from hasctl.controllers import STRATEGIES
    from hasctl.simulation import SCENARIOS, simulate
    from hasctl.simulation.scenarios import JerkLoad
    with pytest.raises(ParameterError, match="max_wall_time"):
        simulate(SCENARIOS["step"].replace(duration=0.01, load=JerkLoad(enabled=False)),
                 STRATEGIES["pid"],
                 max_wall_time=math.nan)
    TRIED["reliability II classes (input)"] += 1


# ------------------------------------------------------------------ 5. folders


def _short_run(tmp_path, capsys, out):
    (tmp_path / "sc.toml").write_text(SHORT, encoding="utf-8")
    return run_cli(["simulate", "--scenario", tmp_path / "sc.toml", "--strategy", "pid",
                    "--out", out], capsys)


def _listing(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*")
            if p.is_file()}


def test_output_folder_keeps_foreign_files_and_subfolders(tmp_path, capsys):
    out = tmp_path / "run"
    (out / "montecarlo").mkdir(parents=True)
    (out / "notes.md").write_text("my notes\n")
    (out / "montecarlo" / "results.json").write_text("{}\n")
    rc, _o, err = _short_run(tmp_path, capsys, out)
    assert rc == 0, err
    files = _listing(out)
    assert files["notes.md"] == b"my notes\n" and files["montecarlo/results.json"] == b"{}\n"
    assert {"metrics.json", "timeseries.csv", "figure.png"} <= set(files)
    assert not [p for p in out.iterdir() if "stage" in p.name or p.name.endswith(".tmp")]
    TRIED["reliability II classes (folders)"] += 1


def test_out_dot_writes_into_the_working_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("x")
    rc, _o, err = _short_run(tmp_path, capsys, ".")
    assert rc == 0, err
    assert (tmp_path / "metrics.json").is_file() and (tmp_path / "keep.txt").read_text() == "x"
    TRIED["reliability II classes (folders)"] += 1


def test_second_concurrent_writer_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    fd = os.open(out / ".hasctl.lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)     # a writer holds the folder
        rc, _o, err = _short_run(tmp_path, capsys, out)
    finally:
        os.close(fd)
    assert rc == 2
    line = one_error_line(err)
    assert "another hasctl command" in line and str(out) in line
    assert not (out / "metrics.json").exists()
    TRIED["reliability II classes (folders)"] += 1


def test_two_real_concurrent_simulate_runs_never_mix(tmp_path):
    """Two processes write the same folder: one is refused or they run one after the
    other; the CSV always has exactly the rows of one run."""
    (tmp_path / "sc.toml").write_text(SHORT.replace("0.02", "0.2"), encoding="utf-8")
    cmd = [sys.executable, "-m", "hasctl", "simulate", "--scenario", str(tmp_path / "sc.toml"),
           "--strategy", "pid", "--out", str(tmp_path / "run")]
    procs = [subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True) for _ in range(2)]
    results = []
    for p in procs:
        _out, err = p.communicate(timeout=300)
        results.append((p.returncode, err))
    assert all(rc in (0, 2) for rc, _e in results), results
    assert any(rc == 0 for rc, _e in results)
    for rc, err in results:
        if rc == 2:
            assert "another hasctl command" in err and "Traceback" not in err
    rows = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()
    data = [r for r in rows if r and not r.startswith("#")]
    assert len(data) == 1 + 2000          # header + 0.2 s at 10 kHz: samples 0..1999
    times = [float(r.split(",")[0]) for r in data[1:]]
    assert times == sorted(times)
    TRIED["reliability II classes (folders)"] += 1


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_removes_the_staging_folder(tmp_path, sig, code):
    out = tmp_path / "freq"
    out.mkdir()
    (out / "keep.md").write_text("mine\n")
    # the command pauses once its staging folder exists and says so (a marker file), so
    # the signal arrives while the folder is there - no sleep to guess (tests/_interrupt)
    with paused_command(["frequency", "--out", str(out)], "output.staged",
                        tmp_path / "paused") as p:
        assert [q for q in out.iterdir() if "stage" in q.name], "no staging folder at pause"
        p.send_signal(sig)
        _out, err = p.communicate(timeout=120)
    rc = p.returncode
    assert rc == code, (rc, err)
    assert "Traceback" not in err
    assert sorted(q.name for q in out.iterdir()) == ["keep.md"]     # nothing left behind
    TRIED["reliability II classes (folders)"] += 1
