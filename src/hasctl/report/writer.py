"""``hasctl report``: model summary, linear analyses and the time-domain comparison in one folder.

Everything is computed first (:mod:`hasctl.analysis.linear_study`,
:mod:`hasctl.study`), then the two renderers (:mod:`.frequency`,
:mod:`.time_domain`) and the README, ``results.json`` and ``manifest.json``
writers fill a staging folder inside the locked target, whose files are moved into
place only when complete (:func:`hasctl.output.publish`): an interrupted or failed
run leaves the previous report untouched, and files the report does not own (a
user's notes, a Monte Carlo study in a sub-folder) are kept.
"""

from __future__ import annotations

import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..analysis.linear_study import linear_study
from ..controllers.tuned import WEIGHTS
from ..errors import ParameterError, shorten
from ..fs import DEFAULT_REPORT_FOLDER
from ..output import clean_json, publish, write_json
from ..parameters import TABLE5
from ..study.comparison import ABLATION, LOAD_FACTORS, comparison_strategies, run_comparison
from ..study.paper import SIX_METRICS
from ..study.tuning_summary import tuning_summary
from ..tuning.run import DEFAULT_SETTINGS, tune
from ..tuning.settings import quick_settings
from .frequency import render_frequency_report
from .text import readme_lines
from .time_domain import render_time_domain_report

if TYPE_CHECKING:
    from collections.abc import Callable

    from ..parameters import HASParameters

__all__ = ["write_report", "clean_json", "manifest", "StageProgress"]

_DEPENDENCIES = ("numpy", "scipy", "control", "matplotlib", "numba")


class StageProgress:
    """Stage messages ``[report  12.3 s] message`` on stderr (or any stream).

    Parameters
    ----------
    stream : file-like, optional
        Default ``sys.stderr``; ``False`` silences the messages.
    """

    def __init__(self, stream: Any = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.t0 = time.perf_counter()
        self.messages: list[str] = []

    def __call__(self, message: str) -> None:
        """Print one stage message with the elapsed time [s]."""
        line = f"[report {time.perf_counter() - self.t0:6.1f} s] {message}"
        self.messages.append(line)
        if self.stream is not False:
            self.stream.write(line + "\n")
            self.stream.flush()


def _git_revision():
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    rev = out.stdout.strip()
    if out.returncode != 0 or len(rev) != 40:
        return None
    st = subprocess.run(["git", "status", "--porcelain", "--", "src"], cwd=here,
                        capture_output=True, text=True, timeout=10, check=False)
    return rev + ("-dirty" if st.stdout.strip() else "")


def _version(name):
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def manifest(params: HASParameters, scenarios: dict, strategies: dict, tuning: dict, quick: bool,
             argv: list[str] | None = None) -> dict:
    """Everything needed to reproduce a report.

    Parameters
    ----------
    params : HASParameters
        Parameter set.
    scenarios : dict
        name -> Scenario.
    strategies : dict
        name -> Strategy (the compared ones and the ablation rows).
    tuning : dict
        Tuning summary (files, seeds, evaluations).
    quick : bool
        Quick mode flag.
    argv : list of str, optional
        Command line.

    Returns
    -------
    dict
        ``hasctl_version``, ``python``, ``platform``, ``dependencies``, ``git_revision``
        (None outside a git checkout), ``parameters``, ``scenarios``, ``strategies``,
        ``gains``, ``seeds``, ``tuning``, ``quick``, ``command``, ``date``. The revision
        ends in ``-dirty`` when ``src/`` has uncommitted changes.
    """
    from .._version import __version__
    return {
        "hasctl_version": __version__, "python": platform.python_version(),
        "platform": platform.platform(),
        "dependencies": {n: _version(n) for n in _DEPENDENCIES},
        "git_revision": _git_revision(),
        "parameters": {"name": params.name, **params.to_dict()},
        "scenarios": {k: v.to_dict() for k, v in scenarios.items()},
        "strategies": {k: v.to_dict() for k, v in strategies.items()},
        "gains": {k: v.gains.to_dict() for k, v in strategies.items()
                  if k in ("pid", "classical", "intelligent")},
        "seeds": {k: v["seed"] for k, v in tuning["files"].items()},
        "tuning": tuning, "quick": bool(quick),
        "command": " ".join(argv) if argv else "hasctl report",
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


MONTECARLO_N = 500
"""Runs of the report's Monte Carlo study (``hasctl report --montecarlo``; 20 in quick
mode): the step scenario, pid, classical and intelligent, study seed 0, the packaged
uncertainty file, ideal sensors."""


def write_report(out: str | Path = DEFAULT_REPORT_FOLDER, params: HASParameters = TABLE5,
                 quick: bool = False, retune: bool = False,
                 progress: Callable[..., Any] | None = None, workers: int = 2,
                 argv: list[str] | None = None, _hook: Callable[..., Any] | None = None,
                 montecarlo: bool = False) -> dict:
    """Write the whole report (README.md, frequency_response.md, time_domain.md, PNGs,
    results.json, manifest.json) atomically into ``out``.

    Parameters
    ----------
    out : str or pathlib.Path
        Report folder (replaced only when the run completes; default ``hasctl-report``
        in the working folder, :data:`hasctl.fs.DEFAULT_REPORT_FOLDER`).
    params : HASParameters
        Plant parameters (default Table 5).
    quick : bool
        Short horizons and coarse grids (tests); still every file and key.
    retune : bool
        Re-run the PSO for the default weight (pid, classical, then intelligent centred on
        the retuned classical gains; in quick mode on the stored ones) instead of using the
        stored tuned sets (the weight sensitivity keeps the stored sets of the other weights).
    progress : callable, optional
        ``progress(message)``; default :class:`StageProgress` on stderr.
    workers : int
        Worker processes of ``simulate_many`` (1 = serial).
    argv : list of str, optional
        Command line recorded in the manifest.
    montecarlo : bool
        Add the default Monte Carlo study (:data:`MONTECARLO_N` runs) in
        ``out/montecarlo/`` (its ``summary.json`` also under ``results.json`` ->
        ``montecarlo``); not part of the default report, which keeps its time budget.

    Returns
    -------
    dict
        The content of ``results.json``.

    Notes
    -----
    The comparison reproduces the paper's Section 5 (Figures 6-11) with the corrected
    model of docs/model.md (Eq. 4-15). Everything is computed before anything is
    written; the renderers (:mod:`.frequency`, :mod:`.time_domain`) then write into one
    staged folder whose files replace the report's files in ``out`` when complete.
    """
    say = StageProgress() if progress is None else progress
    hook = _hook or (lambda _stage: None)
    from ..plant.summary import model_summary
    from ..simulation import SerialExecutor

    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers = {shorten(workers)}; allowed an integer >= 1")
    with publish(out, "report") as tmp:
        strategies = comparison_strategies()
        fresh = None
        if retune:
            # quick: the quick budget of hasctl tune --quick (the full swarm, 1 iteration)
            st = quick_settings(DEFAULT_SETTINGS) if quick else DEFAULT_SETTINGS
            fresh, strategies = {}, {}
            centre = None
            for side in ("pid", "classical", "intelligent"):   # the protocol's order
                say(f"retuning {side} ({st.n_particles} particles x {st.max_iter} "
                    "iterations, fair protocol)")
                r = tune(side, settings=st, out=False, params=params, workers=workers,
                         pid_gains=centre if side == "intelligent" else None)
                strategies[side], fresh[side] = r["strategy"], r["result"]
                if side == "classical" and not quick:
                    # the protocol's order; a 4 x 2 quick classical tuning is no meaningful
                    # centre (its ranges up to 3x are infeasible everywhere), so quick mode
                    # centres on the stored classical set (tune()'s default)
                    centre = r["strategy"].gains
        # computation first ...
        say("model summary")
        model = model_summary(params)
        hook("model")
        say("linear analyses")
        linear = linear_study(params, strategies["pid"].gains, quick, workers=workers,
                              compared=strategies["intelligent"])
        hook("frequency")
        say("time-domain comparison")
        comp = run_comparison(params, quick, strategies, workers=workers, progress=say)
        hook("comparison")
        say("fault study")
        from ..study.faults import (
            SMALL_KINDS,
            SMALL_OFFSET,
            run_fault_study,
            steady_fight_reduction,
            strategy_summary,
        )
        faults = run_fault_study(strategies, params, quick, progress=say)
        small = run_fault_study(strategies, params, quick, kinds=SMALL_KINDS,
                                sizes=SMALL_OFFSET, progress=say)
        hook("faults")
        mc = None
        if montecarlo:
            from ..montecarlo import monte_carlo
            n_mc = 20 if quick else MONTECARLO_N
            say(f"Monte Carlo: {n_mc} sampled plants x pid, classical, intelligent (step)")
            mc = monte_carlo(n=n_mc, scenario="step",
                             strategies=("pid", "classical", "intelligent"), seed=0,
                             out=tmp / "montecarlo", workers=workers, progress=False)
            hook("montecarlo")
        say("tuning summary")
        tuning = tuning_summary(strategies, params, retune, SerialExecutor(), fresh)
        # ... then the renderers, into one staged folder published at the end
        say("figures and markdown")
        results = render_frequency_report(linear, tmp)
        figs = render_time_domain_report(comp, tuning, tmp, quick)
        from .faults import render_fault_report
        fault_figs = render_fault_report(faults, tmp, small)
        claims = comp.claims
        bad: list = []
        results["model"] = clean_json(model, "model", bad)
        results["time_domain"] = clean_json(comp.time_domain, "time_domain", bad)
        results["claims"] = clean_json(claims, "claims", bad)
        results["ablation"] = clean_json(
            {s: {k: {m: comp.ablation[s][k][m] for m in SIX_METRICS} for k, _l in ABLATION}
             for s in comp.ablation}, "ablation", bad)
        results["sensitivity"] = clean_json(
            {"weights": {t: {"weight_mrad_s_per_kN": WEIGHTS[t],
                             **{s: {k: {m: v[s][k][m] for m in SIX_METRICS} for k in v[s]}
                                for s in v}} for t, v in comp.weights.items()},
             "load_factors": {f"x{f:g}": {s: {k: {m: v[s][k][m] for m in SIX_METRICS}
                                               for k in v[s]} for s in v}
                              for f, v in comp.loads.items()}}, "sensitivity", bad)
        results["tuning"] = clean_json(tuning, "tuning", bad)
        results["out_of_sample"] = clean_json(comp.out_of_sample, "out_of_sample", bad)
        results["step_only"] = clean_json(comp.step_only, "step_only", bad)
        results["verdicts"] = clean_json(comp.verdicts, "verdicts", bad)
        results["contributions"] = clean_json(comp.contributions, "contributions", bad)
        results["mismatch"] = clean_json(comp.mismatch, "mismatch", bad)
        results["mismatch_verdicts"] = clean_json(comp.mismatch_verdicts, "mismatch_verdicts",
                                                  bad)
        results["noise"] = clean_json(comp.noise, "noise", bad)
        results["scheduler_noise"] = clean_json(comp.scheduler_noise, "scheduler_noise", bad)
        results["robustness"] = clean_json(comp.robustness, "robustness", bad)
        results["robustness_step_only"] = clean_json(comp.robustness_step_only,
                                                     "robustness_step_only", bad)
        results["faults"] = clean_json(faults.table, "faults", bad)
        results["faults_protocol"] = clean_json(faults.protocol, "faults_protocol", bad)
        results["faults_small_offset"] = clean_json(small.table, "faults_small_offset", bad)
        results["faults_summary"] = clean_json(strategy_summary(faults), "faults_summary", bad)
        results["fault_force_loop"] = clean_json(
            {"offset_0.5mm": steady_fight_reduction(faults),
             "offset_0.1mm": steady_fight_reduction(small)}, "fault_force_loop", bad)
        results["figures_faults"] = fault_figs
        if mc is not None:
            results["montecarlo"] = clean_json(mc.summary(), "montecarlo", bad)
        results["gains"] = strategies["pid"].gains.to_dict()
        results["gains_source"] = ("PSO-tuned PID baseline (retuned in this run)" if retune
                                   else "PSO-tuned PID baseline, hasctl/data/pid_gains.toml")
        results["figures_time_domain"] = figs
        results["nonfinite"] = bad
        results["report_meta"] = {"quick": bool(quick), "retune": bool(retune),
                                  "load_factors": list(LOAD_FACTORS),
                                  "weights": dict(WEIGHTS)}
        all_strats = dict(comp.ablation_strategies)
        all_strats.update(strategies)
        man = clean_json(manifest(params, comp.scenarios, all_strats, tuning, quick, argv))
        (tmp / "README.md").write_text(
            "\n".join(readme_lines(model, results, comp, claims, tuning, figs, quick)) + "\n",
            encoding="utf-8")
        hook("markdown")
        write_json(tmp / "results.json", results)
        write_json(tmp / "manifest.json", man)
        say(f"done: {Path(out)}")
    return results
