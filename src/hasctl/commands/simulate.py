"""``hasctl simulate``: run one scenario with one strategy, write metrics, CSV and figures.

Run configuration (``--config run.toml``; command-line options override it; every key:
:data:`CONFIG_KEYS`, :data:`DESIGN_KEYS`, docs/configuration.md)::

    scenario = "step"            # a name, or a table in the scenario TOML layout
    strategy = "intelligent"     # a name, or a table in the strategy TOML layout
    params = "p.toml"            # optional parameter file (relative to the config)
    log_every = 1
    [options]                    # plant options
    valve_law = "linear"
    efficiency = "paper"
    limits = true
    [design]                     # optional: the controller's design model
    params = "nominal.toml"      # parameter file it believes (relative to the config)
    [design.options]             # and the plant options it believes
    valve_law = "linear"

Without ``[design]`` (and ``--design-params``) the controller's design model is the
simulated plant itself (a perfect model).

Time series (docs/results.md): ``--format csv|npz|mat`` chooses the file written into
``--out`` (``timeseries.csv``, the default, 9 significant digits; ``timeseries.npz`` or
``timeseries.mat``, exact float64); ``--log-every N`` keeps every N-th sample and
``--log-rate HZ`` the samples at HZ (the loop rate divided by an integer); one or the other.

Faults (docs/model.md, section 'Faults'): ``--fault KIND`` puts one fault into the
scenario (``--fault-time`` [s], default 0; ``--fault-size`` in the kind's SI unit, for the
kinds with a size; ``--no-monitor``: no fault monitors, docs/model.md 'Monitoring and
reconfiguration'); without ``--fault`` the three others change the scenario file's own
``[fault]``. ``--operation`` sets active/active or active/standby operation. With a
fault the run is paired with its healthy twin and the fault metrics
(:mod:`hasctl.analysis.fault_metrics`) are printed (``--json``: in ``"metrics"`` beside the
run's own, and listed apart under ``"fault_metrics"``; the monitors' actions under
``"events"``).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

from .._toml import read_toml
from ..controllers.strategies import STRATEGIES, get_strategy, load_strategy, strategy_from_dict
from ..errors import ParameterError, shorten, suggest
from ..parameters import TABLE5, load_parameters
from ..plant.options import VALVE_LAWS, PlantOptions
from ..simulation.export import FORMATS
from ..simulation.scenarios import SCENARIOS, get_scenario, load_scenario, scenario_from_dict
from . import add_params_option

if TYPE_CHECKING:
    import argparse

__all__ = ["run_config", "log_every_for_rate", "CONFIG_KEYS",
           "DESIGN_KEYS"]

CONFIG_KEYS = {
    "scenario": "a scenario name or a table in the scenario TOML layout (default step); "
                "--scenario overrides it",
    "strategy": "a strategy name or a table in the strategy TOML layout (default "
                "intelligent); --strategy overrides it",
    "params": "parameter file (relative to the config; default Table 5); --params "
              "overrides it",
    "log_every": "keep every N-th sample in the time series (default 1); --log-every and "
                 "--log-rate override it",
    "options": "table: the simulated plant's options (PlantOptions: valve_law, efficiency, "
               "limits); --valve-law overrides valve_law",
    "design": "table: the controller's design model (params, options, name; default: the "
              "simulated plant itself); --design-params overrides design.params",
}
"""The top-level keys of a ``hasctl simulate --config`` file and what each means: the table
the loader validates against (docs/configuration.md is checked against it)."""

DESIGN_KEYS = {
    "params": "parameter file the controller believes (relative to the config; default "
              "Table 5)",
    "options": "table: the plant options it believes (default: the simulated plant's)",
    "name": "a name of the design model shown in outputs (default: from its parameters)",
}
"""The keys of the config's ``[design]`` table (the loader's table)."""

_CONFIG_KEYS = tuple(CONFIG_KEYS)


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``simulate`` subcommand."""
    p = sub.add_parser(
        "simulate", help="simulate a scenario with a control strategy",
        description="Simulate the nonlinear plant with a sampled-data controller; print the "
                    "metrics and optionally write metrics.json, timeseries.csv (or .npz, "
                    ".mat: --format), figure.png and the exact scenario.toml/strategy.toml "
                    "into --out.")
    p.add_argument("--scenario", metavar="NAME|FILE",
                   help=f"scenario name ({', '.join(SCENARIOS)}) or TOML file "
                        "(default: step)")
    p.add_argument("--strategy", metavar="NAME|FILE",
                   help="strategy name (pid, intelligent, an ablation such as pid+traj+ff "
                        "or intelligent-no-force; see --list) or TOML file "
                        "(default: intelligent)")
    add_params_option(p)
    p.add_argument("--config", metavar="FILE",
                   help="run configuration TOML: scenario, strategy, params, log_every, "
                        "[options], [design] (every key: docs/configuration.md); the "
                        "options on the command line override it")
    p.add_argument("--valve-law", choices=list(VALVE_LAWS), default=None,
                   help="servo-valve flow law of the simulated plant (default: the config's "
                        "[options] valve_law, else linear, paper Eq. 9); the design model "
                        "believes the same unless the config's [design.options] says otherwise")
    p.add_argument("--design-params", metavar="FILE",
                   help="parameter TOML of the controller's design model (default: the "
                        "simulated plant's parameters, a perfect model)")
    p.add_argument("--out", metavar="DIR", help="write metrics.json, timeseries.csv, figure.png")
    p.add_argument("--format", default=None, choices=FORMATS,
                   help="file format of the time series in --out: csv (default; 9 "
                        "significant digits), npz (NumPy) or mat (MATLAB), both exact "
                        "(docs/results.md)")
    rate = p.add_mutually_exclusive_group()
    rate.add_argument("--log-every", type=int, default=None, metavar="N",
                      help="keep every N-th sample in the time series (default 1)")
    rate.add_argument("--log-rate", type=float, default=None, metavar="HZ",
                      help="keep the time series at HZ [Hz]: the loop rate (10 kHz) divided "
                           "by an integer, e.g. 1000")
    p.add_argument("--force", action="store_true",
                   help="run even when the linear pre-check finds the frozen-gain closed loop "
                        "unstable (the divergence envelope still stops a diverging run)")
    p.add_argument("--fault", metavar="KIND",
                   help="inject one fault (e.g. ema-jam, sha-supply-loss, sha-sensor-bias; "
                        "docs/model.md 'Faults') and print the fault metrics")
    p.add_argument("--fault-time", type=float, default=None, metavar="T",
                   help="fault onset [s] (default 0; acts from the first sample at or after)")
    p.add_argument("--fault-size", type=float, default=None, metavar="X",
                   help="fault size in its SI unit: bias [m], drift [m/s], valve bias [A]")
    p.add_argument("--no-monitor", action="store_true",
                   help="run the fault without the fault monitors and reconfiguration "
                        "(docs/model.md 'Monitoring and reconfiguration')")
    p.add_argument("--operation", default=None,
                   choices=("active-active", "sha-active", "ema-active"),
                   help="both lanes active (default), or one active and the other in "
                        "standby (switchover when the active lane fails)")
    p.add_argument("--from-montecarlo", metavar="DIR", default=None,
                   help="reproduce run --run K of the Monte Carlo study in DIR (its sampled "
                        "plant, scenario, sensor seed, nominal design model) with --strategy")
    p.add_argument("--run", type=int, default=None, metavar="K",
                   help="run index of --from-montecarlo")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--list", action="store_true", help="list scenarios and strategies")
    p.set_defaults(func=run, prepare=prepare)


def _resolve(value, names, getter, loader, from_dict, kind, base_dir):
    if isinstance(value, dict):
        return from_dict(value, source=f"config [{kind}]")
    if not isinstance(value, str):
        raise ParameterError(f"{kind} must be a name or a file, got {shorten(value)}")
    if value in names:
        return getter(value)
    path = Path(value) if base_dir is None else base_dir / value
    try:
        exists = path.exists()
    except OSError:                  # e.g. a name longer than the file system allows
        exists = False
    if value.endswith(".toml") or exists:
        return loader(path)
    raise ParameterError(f"{kind} {shorten(value)} is neither a known name"
                         f"{suggest(value, names)} nor a file; names: {', '.join(names)}")


def run_config(scenario: str | None = None, strategy: str | None = None,
               params_file: str | None = None, config: str | None = None,
               log_every: int | None = None, design_params: str | None = None,
               valve_law: str | None = None) -> tuple:
    """Resolve a run from command-line values and an optional config file.

    Parameters
    ----------
    scenario, strategy : str, optional
        Names or TOML files (override the config).
    params_file : str, optional
        Parameter TOML (SI units; overrides the config's ``params``).
    config : str, optional
        Run configuration TOML (module docstring).
    log_every : int, optional
        Logging decimation.
    design_params : str, optional
        Parameter TOML of the controller's design model (SI units; overrides the
        config's ``[design] params``).
    valve_law : {"linear", "orifice"}, optional
        The simulated plant's valve law (overrides the config's ``[options]
        valve_law``; the design model follows unless ``[design.options]`` is given).

    Returns
    -------
    tuple
        ``(scenario, strategy, params, options, log_every, design)``; ``design`` is a
        DesignModel or None (the plant itself).
    """
    cfg, base = {}, None
    if config:
        cp = Path(config)
        cfg = read_toml(cp, "config", f"is empty; expected at least one of "
                                      f"{', '.join(_CONFIG_KEYS)} (an empty or truncated "
                                      "file is rejected)")
        base = cp.parent
        for k in cfg:
            if k not in _CONFIG_KEYS:
                raise ParameterError(f"config {cp}: unknown key '{k}'{suggest(k, _CONFIG_KEYS)};"
                                     f" allowed: {', '.join(_CONFIG_KEYS)}")
    sc = _resolve(scenario or cfg.get("scenario", "step"), SCENARIOS, get_scenario,
                  load_scenario, scenario_from_dict, "scenario",
                  None if scenario else base)
    st = _resolve(strategy or cfg.get("strategy", "intelligent"), STRATEGIES, get_strategy,
                  load_strategy, strategy_from_dict, "strategy", None if strategy else base)
    if params_file:
        params = load_parameters(params_file)
    elif "params" in cfg:
        if not isinstance(cfg["params"], str):
            raise ParameterError(f"config: params = {shorten(cfg['params'])} must be a "
                                 "parameter file "
                                 "name (a string, relative to the config file)")
        assert base is not None  # for the type checker: cfg is read only with its folder
        params = load_parameters(base / cfg["params"])
    else:
        params = TABLE5
    options = _options(cfg.get("options", {}), "options")
    if valve_law is not None:
        options = dataclasses.replace(options, valve_law=valve_law)
    le = log_every if log_every is not None else cfg.get("log_every", 1)
    design = _design(cfg.get("design"), design_params, base, options)
    return sc, st, params, options, le, design


def _design(table, design_params, base, plant_options):
    """The run's design model from ``[design]`` and ``--design-params`` (or None)."""
    from ..controllers.design import DesignModel
    if table is None and design_params is None:
        return None
    table = {} if table is None else table
    if not isinstance(table, dict):
        raise ParameterError("config: [design] must be a table (params, options)")
    for k in table:
        if k not in DESIGN_KEYS:
            raise ParameterError(f"config: unknown key design.{k}"
                                 f"{suggest(k, DESIGN_KEYS)}; allowed: "
                                 f"{', '.join(DESIGN_KEYS)}")
    if design_params is not None:
        params = load_parameters(design_params)
    elif "params" in table:
        if not isinstance(table["params"], str):
            raise ParameterError("config: design.params must be a parameter file name")
        params = load_parameters(base / table["params"])
    else:
        params = TABLE5
    opts = (_options(table["options"], "design.options") if "options" in table
            else plant_options)
    name = table.get("name", "")
    if not isinstance(name, str):
        raise ParameterError("config: design.name must be a string")
    return DesignModel(params, opts, name=name)


def _options(opts, where) -> PlantOptions:
    """PlantOptions from a config table (unknown keys refused with the close match)."""
    if not isinstance(opts, dict):
        raise ParameterError(f"config: [{where}] must be a table")
    allowed = tuple(PlantOptions().to_dict())
    for k in opts:
        if k not in allowed:
            raise ParameterError(f"config: unknown option '{k}' in [{where}]"
                                 f"{suggest(k, allowed)}; allowed: {', '.join(allowed)}")
    return PlantOptions(**opts)


def prepare(args: argparse.Namespace) -> tuple:
    """Check every input of ``hasctl simulate`` before the run (files, values, output
    folder). Returns ``(scenario, strategy, params, options, log_every, design)`` as
    from :func:`run_config`. Refuses (ParameterError): any invalid input, named with its
    value and what is allowed."""
    if args.log_every is not None and (isinstance(args.log_every, bool)
                                       or args.log_every < 1):
        raise ParameterError(f"log_every = {args.log_every} (--log-every) must be an integer "
                             ">= 1 (the time series keeps every N-th sample)")
    log_rate = getattr(args, "log_rate", None)
    if log_rate is not None and args.log_every is not None:
        raise ParameterError("--log-rate and --log-every both set the time series' sampling; "
                             "allowed one of them")
    fmt = getattr(args, "format", None)
    if fmt is not None and not args.out:
        raise ParameterError(f"--format {fmt} chooses the file format of the time series "
                             "written into --out DIR; give --out DIR (or drop --format)")
    if args.out:
        from ..fs import check_folder_target
        check_folder_target(args.out)
    if getattr(args, "from_montecarlo", None) is not None or getattr(args, "run", None) \
            is not None:
        return _from_montecarlo(args)
    sc, st, params, opts, le, design = run_config(args.scenario, args.strategy, args.params,
                                                  args.config, args.log_every,
                                                  args.design_params,
                                                  getattr(args, "valve_law", None))
    if log_rate is not None:
        le = log_every_for_rate(sc.sample_rate, log_rate, sc.n_samples)
    if le is not None and not isinstance(le, bool) and isinstance(le, int) \
            and le > sc.n_samples:
        raise ParameterError(f"log_every = {le} is larger than the run's {sc.n_samples} "
                             "samples; allowed an integer in [1, number of samples]")
    sc = _with_fault(sc, args)
    if getattr(args, "operation", None) is not None:
        sc = sc.replace(operation=args.operation)
    st.check_rates(sc.sample_rate)
    from ..simulation.job import check_representable
    check_representable(params, opts, sc.sample_rate)   # before the pre-check: its cause
    _precheck(st, params, opts, args.force, sc.sample_rate)
    return sc, st, params, opts, le, design


def _from_montecarlo(args):
    """The run ``--run K`` of the study in ``--from-montecarlo DIR`` for ``--strategy``
    (its sampled plant, scenario and sensor seed; the nominal design model): exactly what the
    study simulated, so the metrics are bit-identical to its ``runs.csv`` row. The linear
    pre-check is not made (the study made none)."""
    from ..errors import check_int
    from ..montecarlo.runs import run_inputs
    from ..montecarlo.study import load_study
    if args.from_montecarlo is None or args.run is None:
        raise ParameterError("--from-montecarlo DIR and --run K go together; allowed both or "
                             "neither")
    other = [f for f, v in (("--scenario", args.scenario), ("--params", args.params),
                            ("--config", args.config), ("--design-params", args.design_params),
                            ("--fault", args.fault), ("--fault-time", args.fault_time),
                            ("--fault-size", args.fault_size),
                            ("--operation", args.operation),
                            ("--valve-law", getattr(args, "valve_law", None))) if v is not None]
    if args.no_monitor:
        other.append("--no-monitor")
    if other:
        raise ParameterError(f"--from-montecarlo takes the run's scenario and plant from the "
                             f"study; drop {', '.join(other)}")
    spec, n, _state = load_study(args.from_montecarlo)
    k = check_int("--run", args.run, low=0, high=n - 1)
    if args.strategy is None:
        raise ParameterError(f"--from-montecarlo needs --strategy; allowed one of the study's: "
                             f"{', '.join(spec.strategies)}")
    if args.strategy not in spec.strategies:
        raise ParameterError(f"--strategy {shorten(args.strategy)}"
                             f"{suggest(args.strategy, spec.strategies)} is not in the study; "
                             f"allowed: {', '.join(spec.strategies)}")
    sc, st, values, _seed = run_inputs(spec, k, args.strategy)
    params = spec.uncertainty.params(values)
    le = 1 if args.log_every is None else args.log_every
    if getattr(args, "log_rate", None) is not None:
        le = log_every_for_rate(sc.sample_rate, args.log_rate, sc.n_samples)
    if le > sc.n_samples:
        raise ParameterError(f"log_every = {le} is larger than the run's {sc.n_samples} "
                             "samples; allowed an integer in [1, number of samples]")
    return sc, st, params, PlantOptions(), le, None


def log_every_for_rate(sample_rate: float, log_rate: float, n_samples: int) -> int:
    """The logging decimation that keeps the time series at ``log_rate``.

    Parameters
    ----------
    sample_rate : float
        The loop's sample rate [Hz] (e.g. 10 000).
    log_rate : float
        The rate asked for (``--log-rate``) [Hz].
    n_samples : int
        Samples of the run [-] (the decimation cannot exceed them).

    Returns
    -------
    int
        ``N = sample_rate / log_rate``, an integer in [1, n_samples].

    Raises
    ------
    ParameterError
        ``log_rate`` not positive and finite, or ``sample_rate / log_rate`` not an integer
        (to 1e-9 relative: a rate typed with 10 significant digits, e.g. 3333.333333 Hz,
        is accepted) in [1, n_samples]; the message lists the whole-number rates allowed.
    """
    from ..errors import check_real
    rate = check_real("--log-rate", log_rate, "Hz", low=0.0)
    ratio = sample_rate / rate
    n = round(ratio) if math.isfinite(ratio) else 0
    # 1e-9 relative: far above float rounding (1e-16), far below any other integer ratio
    if 1 <= n <= n_samples and abs(ratio - n) <= 1e-9 * ratio:
        return int(n)
    allowed = [sample_rate / k for k in range(1, n_samples + 1)
               if sample_rate % k == 0] if float(sample_rate).is_integer() else []
    shown = ", ".join(f"{r:g}" for r in allowed[:40]) if allowed else "none whole"
    raise ParameterError(f"--log-rate {rate:g} Hz does not divide the loop rate "
                         f"{sample_rate:g} Hz to an integer decimation in [1, {n_samples}]; "
                         f"allowed {sample_rate:g} Hz / N for an integer N, whole-number "
                         f"rates: {shown}")


def _with_fault(sc, args):
    """The scenario with the fault of ``--fault``, ``--fault-time``, ``--fault-size``,
    ``--no-monitor`` (module docstring); every value checked (one-line errors)."""
    import dataclasses

    from ..simulation.fault_spec import Fault
    kind = getattr(args, "fault", None)
    time = getattr(args, "fault_time", None)
    size = getattr(args, "fault_size", None)
    no_mon = getattr(args, "no_monitor", False)
    if kind is None and time is None and size is None and not no_mon:
        return sc
    try:
        if kind is not None:
            fault = Fault(kind, 0.0 if time is None else time, size, not no_mon)
        elif sc.fault is None:
            raise ParameterError("--fault-time, --fault-size and --no-monitor need --fault "
                                 "KIND (or a [fault] table in the scenario file)")
        else:
            change = {"time": time, "size": size}
            change = {k: v for k, v in change.items() if v is not None}
            if no_mon:
                change["monitor"] = False
            fault = dataclasses.replace(sc.fault, **change)
        return sc.replace(fault=fault)
    except ParameterError as exc:
        raise ParameterError(f"--fault: {exc}") from None


def _precheck(strategy, params, options, force: bool, sample_rate: float) -> None:
    """Refuse (fixed gains) or warn about (scheduled gains, Python controllers) an unstable
    or unchecked linear closed loop: :meth:`hasctl.analysis.precheck.PreCheck.enforce`."""
    from ..analysis.precheck import linear_precheck
    linear_precheck(strategy, params, options, sample_rate).enforce(force, "--force")


def run(args: argparse.Namespace) -> int:
    """Entry point of ``hasctl simulate``."""
    if args.list:
        print("scenarios: " + ", ".join(SCENARIOS))
        print("strategies: " + ", ".join(STRATEGIES))
        return 0
    sc, st, params, opts, le, design = prepare(args)
    from ..output import fmt
    from ..report.run_folder import simulate_run
    from ..study.paper import PAPER_METRICS
    series_format = getattr(args, "format", None) or "csv"
    run1 = simulate_run(sc, st, params, opts, log_every=le, design=design,
                        out=args.out or None, fmt=series_format)
    res, met, fmet = run1.result, run1.document, run1.fault_metrics
    if args.json:
        print(json.dumps(run1.to_json(), indent=2))
        return 0
    print(res.provenance_line())
    print(f"{sc.duration:g} s at {sc.sample_rate:g} Hz, loop wall time "
          f"{res.wall_time * 1e3:.1f} ms")
    paper = PAPER_METRICS.get(st.name, {}) if sc.name == "step" else {}
    for k, v in met["metrics"].items():
        ref = f"   (paper: {paper[k]:g})" if k in paper else ""
        print(f"  {k:42s} {fmt(v, '.6g')}{ref}")
    if fmet is not None:
        print(f"fault {sc.fault.label()} (metrics against the healthy run; delays from the "
              "onset):")
        for k, v in fmet.items():
            print(f"  {k:42s} {fmt(v, '.6g')}")
    if "events" in met:
        ev = met["events"]
        print("monitors: " + ", ".join(f"{k} = {'n/a' if v is None else v}"
                                       for k, v in ev.items()))
    if args.out:
        print(f"wrote {Path(args.out) / 'metrics.json'}, timeseries.{series_format}, "
              "figure.png, scenario.toml, strategy.toml")
    return 0
