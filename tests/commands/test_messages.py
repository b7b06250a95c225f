"""Options and messages (issue 22, Part A): the --config page lists the loader's keys,
simulate --valve-law, a warning once per run, units on printed numbers, refusals naming
the option, file or parameter at fault in the words of the interface used."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from hasctl.cli import build_parser, main
from hasctl.errors import ParameterError, command_line_interface, in_words

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "configuration.md"


def _table_keys(text: str, heading: str) -> set[str]:
    """The `key` cells of the first column of the table under ``heading``."""
    part = text.split(heading, 1)[1].split("\n## ", 1)[0]
    return set(re.findall(r"^\| `([a-z_]+)` \|", part, re.M))


def test_the_config_page_lists_every_key_the_loader_accepts():
    from hasctl.commands.simulate import CONFIG_KEYS, DESIGN_KEYS
    from hasctl.plant.options import EFFICIENCY_PLACEMENTS, VALVE_LAWS, PlantOptions
    text = PAGE.read_text(encoding="utf-8")
    assert _table_keys(text, "## Top-level keys") == set(CONFIG_KEYS)
    assert _table_keys(text, "## `[options]` and `[design.options]`") == \
        set(PlantOptions().to_dict())
    assert _table_keys(text, "## `[design]`") == set(DESIGN_KEYS)
    row = {k: re.search(rf"^\| `{k}` \| (.*)$", text, re.M).group(1)
           for k in ("valve_law", "efficiency")}
    assert all(f'`"{v}"`' in row["valve_law"] for v in VALVE_LAWS)
    assert all(f'`"{v}"`' in row["efficiency"] for v in EFFICIENCY_PLACEMENTS)
    # the page is in the documentation site and the option's help points to it
    assert "configuration" in (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    sim = build_parser()._subparsers._group_actions[0].choices["simulate"]
    helps = {a.dest: a.help for a in sim._actions}
    assert "docs/configuration.md" in helps["config"]


def test_the_config_example_is_accepted(tmp_path):
    from hasctl.commands.simulate import run_config
    block = PAGE.read_text(encoding="utf-8").split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "run.toml").write_text(block, encoding="utf-8")
    for name, change in (("aerated.toml", "bulk_modulus = 5.6e8"), ("nominal.toml", "")):
        (tmp_path / name).write_text(f"[sha]\n{change}\n", encoding="utf-8")
    sc, st, params, opts, le, design = run_config(config=str(tmp_path / "run.toml"))
    assert (sc.name, st.name, le, opts.valve_law) == ("dynamic", "pid", 10, "orifice")
    assert params.sha.bulk_modulus == 5.6e8 and design.options.valve_law == "linear"


@pytest.mark.parametrize("cfg, flag, plant, believed", [
    ("", "orifice", "orifice", "orifice"),          # no config: the design is the plant
    ('[options]\nvalve_law = "linear"\n', "orifice", "orifice", "orifice"),
    ('[options]\nvalve_law = "orifice"\n', None, "orifice", "orifice"),
    ('[design.options]\nvalve_law = "linear"\n', "orifice", "orifice", "linear"),
])
def test_simulate_valve_law_overrides_the_config(tmp_path, cfg, flag, plant, believed):
    from hasctl.commands.simulate import prepare
    argv = ["simulate", "--strategy", "pid"]
    if cfg:
        (tmp_path / "c.toml").write_text(cfg, encoding="utf-8")
        argv += ["--config", str(tmp_path / "c.toml")]
    if flag:
        argv += ["--valve-law", flag]
    _sc, _st, _p, opts, _le, design = prepare(build_parser().parse_args(argv))
    assert opts.valve_law == plant
    assert (opts if design is None else design.options).valve_law == believed


def test_valve_law_is_refused_with_a_montecarlo_run(capsys, tmp_path):
    rc = main(["simulate", "--from-montecarlo", str(tmp_path), "--run", "0", "--strategy",
               "pid", "--valve-law", "orifice"])
    err = capsys.readouterr().err
    assert rc == 2 and "--valve-law" in err


def test_a_warning_is_printed_once_per_run_in_cli_words(capsys):
    # the fault run and its healthy twin: the linear valve law's warning, once
    assert main(["simulate", "--strategy", "pid", "--scenario", "step", "--fault", "ema-jam",
                 "--fault-time", "0.5"]) == 0
    err = [ln for ln in capsys.readouterr().err.splitlines() if ": warning: " in ln]
    assert len(err) == 1 and "--valve-law orifice" in err[0], err


def test_in_words_follows_the_interface():
    assert in_words("resume=False", "without --resume") == "resume=False"
    with command_line_interface():
        assert in_words("resume=False", "without --resume") == "without --resume"
    assert in_words("a", "b") == "a"


def test_sweep_amplitudes_carry_their_unit():
    from hasctl.commands.sweep import _amplitude_text
    assert _amplitude_text("command", 1e-3) == "1 mrad"     # --closed --amplitude 1 [mrad]
    assert _amplitude_text("sha", 0.005) == "0.005 A"
    assert _amplitude_text("ema", 0.5) == "0.5 V"


@pytest.mark.parametrize("flag, values", [("--e-range", ["-1e308", "1e308"]),
                                          ("--e-range", ["0", "1e308"]),
                                          ("--de-range", ["-1e9", "1e9"])])
def test_fuzzy_range_refused_naming_the_option(capsys, flag, values):
    rc = main(["fuzzy", "position", flag, *values])
    out = capsys.readouterr()
    assert rc == 2 and out.out == ""
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and "warning" not in out.err and "nan" not in out.err
    assert flag in lines[0] and "table units" in lines[0] and "allowed" in lines[0]


def test_fuzzy_range_at_the_bound_runs(capsys):
    from hasctl.commands.fuzzy import RANGE_FACTOR
    from hasctl.controllers.fuzzy import SCHEDULERS
    lo, hi = SCHEDULERS["position"].limits()[0]
    b = RANGE_FACTOR * max(abs(lo), abs(hi))
    assert main(["fuzzy", "position", "--grid", "3", "--e-range", f"{-b!r}", f"{b!r}"]) == 0
    assert "warning" not in capsys.readouterr().err


def _checkpoint(tmp_path):
    from hasctl.tuning.pso import pso_minimize
    ck = tmp_path / "run.json"
    kw = dict(seed=3, n_particles=4, max_iter=2, patience=None)
    pso_minimize(lambda X: np.sum(X ** 2, axis=1), [[-1, 1]] * 2, checkpoint=ck, **kw)
    return ck, kw


def test_a_checkpoint_with_nan_positions_is_refused_naming_the_file(tmp_path):
    from hasctl.tuning.pso import pso_minimize
    ck, kw = _checkpoint(tmp_path)
    doc = json.loads(ck.read_text())
    doc["x"][1][0] = float("nan")            # what a NaN gain would be in search coordinates
    ck.write_text(json.dumps(doc))
    with pytest.raises(ParameterError) as err:
        pso_minimize(lambda X: np.sum(X ** 2, axis=1), [[-1, 1]] * 2, checkpoint=ck,
                     resume=True, **kw)
    msg = str(err.value)
    assert str(ck) in msg and "x holds 1 non-finite value" in msg and "resume=False" in msg
    with command_line_interface(), pytest.raises(ParameterError) as err:
        pso_minimize(lambda X: np.sum(X ** 2, axis=1), [[-1, 1]] * 2, checkpoint=ck,
                     resume=True, **kw)
    assert "without --resume" in str(err.value) and "resume=False" not in str(err.value)


def test_an_absurd_parameter_names_itself_and_the_sample_rate(tmp_path, capsys):
    (tmp_path / "p.toml").write_text("[sha]\ndamping = 1e300\n[surface]\ninertia = 7.0\n",
                                     encoding="utf-8")
    rc = main(["simulate", "--strategy", "pid", "--params", str(tmp_path / "p.toml")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    # the parameter in the file's words, value and unit, the loop's rate, Table 5's value
    for part in ("[sha] damping = 1e+300 N*s/m", "10 kHz loop", "1000 Hz",
                 "Table 5: damping = 10000 N*s/m"):
        assert part in err, err
    assert "pole" not in err        # not the pre-check's closed-loop pole


def test_the_library_names_the_parameter_as_a_field():
    from hasctl import TABLE5
    from hasctl.plant.options import PlantOptions
    from hasctl.simulation.job import check_representable
    with pytest.raises(ParameterError, match=r"^sha\.damping = 1e\+300 N\*s/m gives"):
        check_representable(TABLE5.replace(sha__damping=1e300), PlantOptions(), 10_000.0)
    # Table 5 at a too low rate: the sample rate is at fault
    with pytest.raises(ParameterError, match="sample_rate = 100 Hz is too low"):
        check_representable(TABLE5, PlantOptions(), 100.0)
