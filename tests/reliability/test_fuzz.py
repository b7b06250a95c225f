"""Fuzzing campaign: random TOML documents for every loader, random argument vectors for
every subcommand.

Asserted for every case: no exception other than :class:`~hasctl.ParameterError`
(or, where a run happens, :class:`~hasctl.SimulationError`) from a loader; from the
command line exit status 0 or 2, never a traceback or an "internal error", exactly one
stderr line on error, and no partial output left (no staging folder, no temporary
file, nothing written by a validate-only run). The cases tried are counted in
``TRIED["fuzz: ..."]`` and printed at the end of the session.

Loaders: parameters, scenario, strategy, gain set, tuned gain file, intelligent
tuning file, simulate run configuration, PSO checkpoint (JSON). Documents are drawn
two ways: free-form (random nesting, types, unicode, sizes) and mutations of a valid
document (a value at a random path replaced by a random value: a table where a scalar
belongs, a scalar where a table belongs, a huge or tiny number, a long or odd string).

Subcommands run with the hidden ``--validate-only`` (every input check, no long work);
``simulate`` also runs for real on a 20-ms scenario.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hasctl import ParameterError, SimulationError
from hasctl._toml import dumps
from hasctl.cli import main

from .conftest import TRIED

SCALE = int(os.environ.get("HASCTL_FUZZ_SCALE", "1"))
"""Multiplies every case count; above 1 the cases are also drawn afresh (not derandomized),
for a longer local campaign: ``HASCTL_FUZZ_SCALE=20 pytest tests/reliability/test_fuzz.py``."""
FIXED = SCALE == 1


def _n(k: int) -> int:
    return k * SCALE


SET = settings(deadline=None, max_examples=_n(80), derandomize=FIXED, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large])

KEY = st.one_of(st.sampled_from(["sha", "ema", "surface", "name", "base", "gains", "kp",
                                 "ranges", "load", "command", "kind", "enabled", "design",
                                 "params", "options", "duration", "sample_rate", "tuning"]),
                st.text(min_size=1, max_size=8))
NUMBER = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e300, -1e300, 1.7e308, 1e-12, 1e12, 0.5]),
    st.integers(-2**63, 2**63 - 1),
    st.integers(min_value=2**63, max_value=10**400))          # beyond a float
SCALAR = st.one_of(NUMBER, st.booleans(), st.text(max_size=20),
                   st.text(min_size=300, max_size=2000),
                   st.sampled_from(["pid", "intelligent", "step", "sine", "chirp", "exact",
                                    "rk4", "linear", "orifice", "paper", "measured"]))
VALUE = st.recursive(SCALAR, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(KEY, inner, max_size=4)), max_leaves=10)
FREE_DOC = st.dictionaries(KEY, VALUE, max_size=6)


def _valid_documents() -> dict:
    from hasctl.controllers.strategies import STRATEGIES
    from hasctl.controllers.tuned import data_path
    from hasctl.montecarlo.uncertainty import DEFAULT_UNCERTAINTY_PATH
    from hasctl.parameters import TABLE5
    from hasctl.simulation import SCENARIOS
    from hasctl.simulation.fault_spec import Fault
    return {
        "parameters": TABLE5.to_dict(),
        # with a [fault] table, an operation and the monitor key, so that the mutations
        # reach them too
        "scenario": tomllib.loads(SCENARIOS["dynamic"].replace(
            fault=Fault("sha-sensor-bias", 1.0, 1e-4), operation="sha-active",
            monitor=True).to_toml()),
        "strategy": tomllib.loads(STRATEGIES["intelligent"].to_toml()),
        "gains": tomllib.loads(data_path("pid").read_text(encoding="utf-8")),
        "tuned gains": tomllib.loads(data_path("pid").read_text(encoding="utf-8")),
        "intelligent tuning": tomllib.loads(
            data_path("intelligent").read_text(encoding="utf-8")),
        "uncertainty": tomllib.loads(
            DEFAULT_UNCERTAINTY_PATH.read_text(encoding="utf-8")),
        "run config": {"scenario": "step", "strategy": "pid", "log_every": 10,
                       "options": {"valve_law": "linear", "limits": True},
                       "design": {"options": {"efficiency": "paper"}}},
    }


VALID = _valid_documents()


def _loader(kind: str):
    from hasctl.commands.simulate import run_config
    from hasctl.controllers.gains import load_gains
    from hasctl.controllers.strategies import load_strategy
    from hasctl.controllers.tuned import read_intelligent_tuning, read_tuned_gains
    from hasctl.montecarlo.uncertainty import load_uncertainty
    from hasctl.parameters import load_parameters
    from hasctl.plant.summary import model_summary
    from hasctl.simulation.scenarios import load_scenario

    def params(p):
        model_summary(load_parameters(p))        # the loaded set must also build a model
    return {"parameters": params, "scenario": load_scenario, "strategy": load_strategy,
            "gains": load_gains, "tuned gains": read_tuned_gains,
            "intelligent tuning": read_intelligent_tuning,
            "uncertainty": load_uncertainty,
            "run config": lambda p: run_config(config=str(p))}[kind]


@st.composite
def mutated(draw, kind):
    """A valid document of ``kind`` with 1-3 values at random paths replaced."""
    doc = json.loads(json.dumps(VALID[kind]))
    for _ in range(draw(st.integers(1, 3))):
        node, path = doc, []
        while isinstance(node, dict) and node:
            key = draw(st.sampled_from(sorted(node)))
            path.append(key)
            if not isinstance(node[key], dict) or draw(st.booleans()):
                break
            node = node[key]
        if not path:
            doc[draw(KEY)] = draw(VALUE)
            continue
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if draw(st.integers(0, 5)) == 0:
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(VALUE)
    return doc


def _assert_loader(kind, path):
    try:
        _loader(kind)(path)
    except (ParameterError, SimulationError) as exc:
        msg = str(exc)
        assert "\n" not in msg, msg
        assert len(msg) <= 2000, len(msg)


def _write(path: Path, doc) -> bool:
    try:
        path.write_text(dumps(doc), encoding="utf-8")
    except (ValueError, TypeError, OverflowError):   # not representable in TOML at all
        return False
    return True


KINDS = sorted(VALID)


@pytest.mark.parametrize("kind", KINDS)
@SET
@given(data=st.data())
def test_fuzz_loader_toml(kind, data, tmp_path):
    doc = data.draw(st.one_of(mutated(kind), FREE_DOC), label="document")
    path = tmp_path / f"{kind.replace(' ', '_')}.toml"
    if not _write(path, doc):
        return
    _assert_loader(kind, path)
    TRIED[f"fuzz: TOML documents ({kind})"] += 1


@pytest.mark.parametrize("kind", KINDS)
@settings(deadline=None, max_examples=_n(25), derandomize=FIXED,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(raw=st.one_of(st.binary(max_size=300),
                     st.text(max_size=300).map(lambda t: t.encode("utf-16"))))
def test_fuzz_loader_bytes(kind, raw, tmp_path):
    """Files that are not UTF-8, not text, or not TOML."""
    path = tmp_path / "f.toml"
    path.write_bytes(raw)
    _assert_loader(kind, path)
    TRIED[f"fuzz: raw bytes ({kind})"] += 1


@SET
@given(doc=st.dictionaries(st.sampled_from(["kind", "version", "settings", "x", "v",
                                            "iteration", "history", "rng_state"]),
                           VALUE, max_size=8))
def test_fuzz_checkpoint_json(doc, tmp_path):
    from hasctl.tuning.checkpoint import CHECKPOINT_KIND, CHECKPOINT_VERSION
    from hasctl.tuning.pso import pso_minimize
    doc.setdefault("kind", CHECKPOINT_KIND)
    doc.setdefault("version", CHECKPOINT_VERSION)
    path = tmp_path / "c.json"
    try:
        path.write_text(json.dumps(doc, allow_nan=False))
    except (ValueError, TypeError):
        return
    try:
        pso_minimize(lambda x: (x ** 2).sum(axis=1), [[-1.0, 1.0]], n_particles=2, max_iter=1,
                     checkpoint=path, resume=True)
    except ParameterError as exc:
        assert "\n" not in str(exc)
    TRIED["fuzz: checkpoint documents"] += 1


# ------------------------------------------------------------ argument vectors

FILES = {
    "good_params.toml": "[sha]\nbulk_modulus = 7e8\n",
    "bad_params.toml": "[ema]\nefficiency = 1e-300\n",
    "short.toml": 'duration = 0.02\n[command]\nkind = "sine"\nfrequency = 20.0\n'
                  '[load]\nenabled = false\n',
    "bad_scenario.toml": "load = 5\n",
    "strategy.toml": 'base = "intelligent"\nschedule_rate = 500.0\n',
    "bad_strategy.toml": 'base = "pid"\ngains = 5\n',
    "gains.toml": "[sha]\nkp = 40.0\n",
    "config.toml": 'scenario = "short.toml"\nstrategy = "pid"\nlog_every = 5\n',
    "binary.toml": b"\x00\xff\xfe\x80",
    "unc.toml": '[sha.damping]\ndistribution = "uniform"\nunit = "N*s/m"\nlow = 5e3\n'
                'high = 2e4\n',
    "bad_unc.toml": '[sha.damping]\ndistribution = "normal"\nunit = "N*s/m"\nstd = -1\n',
}
PATHS = st.sampled_from(sorted(FILES) + ["missing.toml", "dir", "out", ".", "x" * 300, "mc",
                                         "out/f.png", "f.xyz", "g.toml", "c.json"])
INT = st.one_of(st.integers(-3, 12), st.sampled_from([2**31, 10**30, 0, 1, 2, 4096]))
FLOAT = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                  st.sampled_from([-1e-3, 0.0, 1e300]))
TOKEN = st.one_of(st.text(max_size=12), st.sampled_from(["--", "-", "-1e-3", "--help"]))

COMMAND_FLAGS = {
    "model": {"--params": PATHS, "--json": None, "--valve-law": st.sampled_from(
        ["linear", "orifice", "orifce"]), "--efficiency": st.sampled_from(
        ["paper", "physical", "x"])},
    "frequency": {"--params": PATHS, "--out": PATHS, "--gains": st.one_of(
        PATHS, st.sampled_from(["pso-tuned", "hand-tuned", "pso-tuned-high", "nope"])),
        "--quick": None, "--broadband": None},
    "fuzzy": {"--grid": INT, "--at": (FLOAT, FLOAT), "--e-range": (FLOAT, FLOAT),
              "--de-range": (FLOAT, FLOAT), "--json": None, "--out": PATHS,
              "--kind": st.sampled_from(["contour", "3d", "2d"])},
    "simulate": {"--scenario": st.one_of(PATHS, st.sampled_from(["step", "dynamic", "stp"])),
                 "--valve-law": st.sampled_from(["linear", "orifice", "x"]),
                 "--strategy": st.one_of(PATHS, st.sampled_from(["pid", "intelligent",
                                                                 "pid+traj", "pdi"])),
                 "--params": PATHS, "--config": PATHS, "--design-params": PATHS,
                 "--out": PATHS, "--log-every": INT, "--json": None, "--force": None,
                 "--list": None,
                 "--fault": st.sampled_from(["ema-jam", "sha-sensor-bias", "sha-supply-loss",
                                             "ema-jamm", "x"]),
                 "--fault-time": FLOAT, "--fault-size": FLOAT, "--no-monitor": None,
                 "--operation": st.sampled_from(["active-active", "sha-active", "ema-active",
                                                 "standby", "x"]),
                 "--from-montecarlo": PATHS, "--run": INT,
                 "--format": st.sampled_from(["csv", "npz", "mat", "xlsx"]),
                 "--log-rate": st.one_of(FLOAT, st.sampled_from(
                     ["1000", "10000", "3000", "50", "0.1", "3333.333333"]))},
    "sweep": {"--loop": st.sampled_from(["sha", "ema", "x"]), "--closed": None,
              "--amplitude": FLOAT, "--amplitudes": st.sampled_from(["1,10", "0.05", "x,1",
                                                                       "-1", ""]),
              "--strategy": st.sampled_from(["pid", "intelligent", "pdi"]),
              "--frequencies": st.sampled_from(["1,10", "6000", "0", "a"]),
              "--points": INT, "--workers": INT, "--out": PATHS, "--params": PATHS,
              "--dask": st.sampled_from(["tcp://127.0.0.1:1", ""]), "--dask-local": INT,
              "--signal": st.sampled_from(["sine", "multisine", "chirp", "prbs", "noise"]),
              "--periods": INT, "--noise": st.sampled_from(["ideal", "typical", "x"]),
              "--fit": INT, "--compare-sine": None},
    "montecarlo": {"--n": INT, "--scenario": st.one_of(PATHS, st.sampled_from(
                       ["step", "dynamic", "stp"])),
                   "--strategy": st.sampled_from(["pid", "pid,classical,intelligent",
                                                  "pid,pdi", "pid,pid", ",", ""]),
                   "--seed": INT, "--uncertainty": PATHS, "--noise": st.sampled_from(
                       ["ideal", "typical", "x"]), "--no-linear": None, "--workers": INT,
                   "--chunk": INT, "--dask": st.sampled_from(["tcp://127.0.0.1:1", ""]),
                   "--dask-local": INT, "--out": PATHS, "--resume": None},
    "sensitivity": {"--method": st.sampled_from(["sobol", "morris"]), "--n": INT,
                    "--scenario": st.one_of(PATHS, st.sampled_from(["step", "stp"])),
                    "--strategy": st.sampled_from(["pid", "pid,intelligent", "pid,pdi", ""]),
                    "--uncertainty": PATHS, "--seed": INT, "--workers": INT,
                    "--out": PATHS},
    "tune": {"--strategy": st.sampled_from(["pid", "intelligent", "pdi"]),
             "--weight": st.sampled_from(["default", "low", "high", "x"]), "--all": None,
             "--particles": INT, "--iterations": INT, "--seed": INT, "--workers": INT,
             "--out": PATHS, "--out-dir": PATHS, "--quick": None, "--checkpoint": PATHS,
             "--resume": None, "--params": PATHS,
             "--protocol": st.sampled_from(["fair", "step-only", "x"]),
             "--gain-margin": FLOAT, "--phase-margin": FLOAT},
    "report": {"--out": PATHS, "--quick": None, "--retune": None, "--workers": INT,
               "--params": PATHS, "--montecarlo": None},
}
POSITIONAL = {"fuzzy": st.sampled_from(["position", "force", "pos"])}


@st.composite
def argv_for(draw, command):
    flags = COMMAND_FLAGS[command]
    argv = [command]
    if command in POSITIONAL and draw(st.integers(0, 9)) > 0:
        argv.append(draw(POSITIONAL[command]))
    for flag in draw(st.lists(st.sampled_from(sorted(flags)), max_size=5)):
        val = flags[flag]
        argv.append(flag)
        if isinstance(val, tuple):
            argv += [str(draw(v)) for v in val]
        elif val is not None:
            argv.append(str(draw(val)))
    if draw(st.integers(0, 9)) == 0:
        argv.insert(draw(st.integers(1, len(argv))), draw(TOKEN))
    return argv


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz_cli")
    for name, content in FILES.items():
        (d / name).write_bytes(content if isinstance(content, bytes) else content.encode())
    (d / "dir").mkdir()
    # a finished two-run Monte Carlo study, for --resume and --from-montecarlo
    from hasctl.montecarlo import monte_carlo
    from hasctl.montecarlo.uncertainty import load_uncertainty
    from hasctl.simulation.scenarios import load_scenario
    monte_carlo(2, load_scenario(d / "short.toml"), ("pid",), uncertainty=load_uncertainty(
        d / "unc.toml"), out=d / "mc", workers=1, linear=False, progress=False)
    return d


def _snapshot(d: Path) -> set:
    return {p.relative_to(d).as_posix() for p in d.rglob("*")}


def _run(argv, cwd: Path):
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(argv)
            except SystemExit as exc:        # argparse (usage errors, --help)
                rc = exc.code
    finally:
        os.chdir(old)
    return rc, out.getvalue(), err.getvalue()


def _assert_clean_exit(argv, rc, err):
    assert rc in (0, 2), (argv, rc, err)
    assert "Traceback" not in err and "internal error" not in err, (argv, err)
    if rc == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1, (argv, lines)


def _leftovers(d: Path) -> list:
    return [p for p in d.rglob("*") if "-stage-" in p.name or p.name.endswith(".tmp")
            or p.name == ".hasctl.lock"]


def test_fuzz_covers_every_option_of_every_subcommand():
    """A new subcommand or option joins the campaign: the parser's own list is the spec."""
    import argparse

    from hasctl.cli import build_parser
    sub = next(a for a in build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))
    missing = {}
    for name, parser in sub.choices.items():
        opts = {o for a in parser._actions for o in a.option_strings
                if o.startswith("--") and o != "--help"}
        left = opts - set(COMMAND_FLAGS.get(name, {}))
        if left:
            missing[name] = sorted(left)
    assert not missing, f"options the fuzz campaign does not draw: {missing}"


@pytest.mark.parametrize("command", sorted(COMMAND_FLAGS))
@settings(deadline=None, max_examples=_n(120), derandomize=FIXED,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_cli_validate_only(command, data, workdir):
    argv = ["--validate-only"] + data.draw(argv_for(command), label="argv")
    if "--help" in argv:
        argv.remove("--help")
    before = _snapshot(workdir)
    rc, _out, err = _run(argv, workdir)
    _assert_clean_exit(argv, rc, err)
    assert _snapshot(workdir) == before, argv      # validation writes nothing
    TRIED[f"fuzz: argument vectors ({command}, validate only)"] += 1


@settings(deadline=None, max_examples=_n(40), derandomize=FIXED,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_cli_simulate_runs(data, workdir):
    """simulate for real on the 20-ms scenario: complete output or none."""
    argv = data.draw(argv_for("simulate"), label="argv")
    argv = [a for a in argv if a not in ("--help", "--config")]
    argv += ["--scenario", "short.toml"]
    out_dir = workdir / "runs" / f"r{TRIED['fuzz: simulate runs']}"
    argv += ["--out", str(out_dir)]
    rc, _out, err = _run(argv, workdir)
    _assert_clean_exit(argv, rc, err)
    assert not _leftovers(workdir), _leftovers(workdir)
    if rc == 0 and "--list" not in argv:
        names = {p.name for p in out_dir.iterdir()}
        fmts = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--format"]
        fmt = fmts[-1] if fmts else "csv"          # argparse keeps the last one
        assert {"metrics.json", f"timeseries.{fmt}", "figure.png", "scenario.toml",
                "strategy.toml"} <= names
    elif out_dir.exists():
        assert not [p for p in out_dir.iterdir() if not p.name.startswith(".hasctl-")], argv
    TRIED["fuzz: simulate runs"] += 1
