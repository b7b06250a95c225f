"""The Monte Carlo study: :func:`monte_carlo` runs N sampled plants x strategies, streams the
rows to ``runs.csv``, resumes an interrupted study, and summarises (docs/montecarlo.md).

Output folder (``out``):

- ``runs.csv``: one row per run x strategy (:func:`hasctl.montecarlo.runs.columns`),
  written in run order in chunks as they complete; every float is written as its shortest
  round-trip text (``repr``), so a row read back is bit-identical to the value computed.
  The only machine-dependent column is ``wall_time_s``.
- ``state.json``: the study's definition (scenario TOML, strategies, uncertainty TOML,
  seed, noise, linear, columns) and its progress: ``done`` runs and ``csv_bytes``, the
  size of ``runs.csv`` holding exactly those runs. It is replaced atomically after each
  chunk's rows are written and flushed, so an interruption at any instant leaves a
  consistent pair: on ``resume`` the file is cut back to ``csv_bytes`` and the study goes
  on from run ``done``, giving the same rows as an uninterrupted study.
- ``uncertainty.toml``, ``scenario.toml``: the study's inputs, as used.
- ``summary.json``, ``README.md`` and figures, written (each atomically) when every run is
  done (:mod:`hasctl.montecarlo.stats`, :mod:`hasctl.montecarlo.readme`).

Memory: the writer holds at most the rows of the chunks in flight (2 per worker); the
summary loads the metric columns only.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._testhooks import pause_point
from ..errors import ParameterError, check_choice, check_int, shorten
from .runs import NOISE_CHOICES, StudySpec, columns, engine_metrics, run_chunk
from .store import (  # noqa: F401  (their home; importable here as before)
    STATE_KIND,
    STATE_VERSION,
    _csv_text,
    _spec_state,
    _write_state,
    load_study,
    read_runs,
    spec_from_state,
)

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    import control
    import pandas as pd

    from ..simulation.scenarios import Scenario
    from .uncertainty import Uncertainty

__all__ = ["monte_carlo", "MonteCarloResult", "load_study", "read_runs", "STATE_KIND",
           "STATE_VERSION", "spec_from_state", "default_chunk"]

def default_chunk(n: int, workers: int) -> int:
    """Runs per task [-]: about 8 tasks per worker, between 1 and 16 runs.

    Parameters
    ----------
    n : int
        Runs of the study.
    workers : int
        Workers.

    Returns
    -------
    int
    """
    return max(1, min(16, n // (8 * max(1, workers)) or 1))


@dataclass
class MonteCarloResult:
    """A finished study: its definition, its folder and its summary.

    Attributes
    ----------
    spec : StudySpec
        The study.
    n : int
        Runs.
    out : pathlib.Path
        The output folder (``runs.csv``, ``summary.json``, ``README.md``).
    summary_doc : dict
        The content of ``summary.json`` (:mod:`hasctl.montecarlo.stats`).
    reused : bool
        A resume found the study complete and returned its stored summary (nothing was
        run or written).
    """

    spec: StudySpec
    n: int
    out: Path
    summary_doc: dict
    reused: bool = False

    def summary(self) -> dict:
        """The summary (``summary.json``): statistics per strategy and metric [metric units].

        Returns
        -------
        dict
        """
        return self.summary_doc

    def runs(self) -> dict:
        """The rows of ``runs.csv`` as columns (:func:`read_runs`; SI and metric units)."""
        return read_runs(self.out, self.spec)

    def to_frame(self) -> pd.DataFrame:
        """The rows as a ``pandas.DataFrame`` (one row per run x strategy; needs pandas).

        Returns
        -------
        pandas.DataFrame
            Columns of :func:`hasctl.montecarlo.runs.columns` (SI and metric units).
        """
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - pandas is optional
            raise ParameterError("to_frame() needs pandas: pip install 'hasctl[sensitivity]'")\
                from None
        return pd.DataFrame(self.runs())

    def plot(self, metric: str | None = None) -> control.ControlPlot:
        """Histograms of one metric per strategy (default the first headline metric).

        Parameters
        ----------
        metric : str, optional
            A metric column (e.g. ``"load_max_deviation_mrad"`` [mrad]).

        Returns
        -------
        control.ControlPlot
            ``.figure`` is the matplotlib Figure, ``.axes`` its panels (python-control's
            convention, like :meth:`SimulationResult.plot`).
        """
        from .._plotting import control_plot
        from .readme import histogram_figure
        return control_plot(histogram_figure(self.runs(), self.spec, metric))


def _executor(workers: int, dask_address, dask_local):
    """``(submit, wait_first, close, n_workers)`` of the chosen executor."""
    if dask_address is not None or dask_local is not None:
        from ..simulation.cluster import dask_executor
        return dask_executor(dask_address, dask_local)
    if workers == 1:
        return None
    import concurrent.futures
    ex = concurrent.futures.ProcessPoolExecutor(max_workers=workers)

    def wait_first(futs):
        done, _ = concurrent.futures.wait(futs, return_when=concurrent.futures.FIRST_COMPLETED)
        return done

    def close(cancel):
        ex.shutdown(wait=True, cancel_futures=cancel)
    return ex.submit, wait_first, close, workers


def _progress_bar(progress, total, initial):
    """A callable ``update(runs_done)`` and its ``close``: tqdm on a terminal, else quiet
    (:func:`hasctl._progress.progress_bar`)."""
    from .._progress import progress_bar
    return progress_bar(progress, total, initial, "montecarlo", "run")


def monte_carlo(n: int = 0, scenario: str | Scenario = "step",
                strategies: Iterable[str] = ("pid", "classical", "intelligent"), seed: int = 0,
                uncertainty: Uncertainty | str | Path | None = None, noise: str = "ideal",
                out: str | Path = "mc",
                workers: int | None = None, resume: bool = False, linear: bool = True,
                chunk: int | None = None, dask: str | None = None, dask_local: int | None = None,
                progress: Callable[..., Any] | bool | None = None, stop_after: int | None = None
                ) -> MonteCarloResult | None:
    """Run (or resume) a Monte Carlo study over the parameter uncertainty.

    Parameters
    ----------
    n : int
        Runs (sampled plants); each is simulated with every strategy. Ignored with
        ``resume`` (the stored study's N).
    scenario : str or Scenario
        A scenario name or object (times [s], load [N]).
    strategies : iterable of str
        Strategy names; each keeps the nominal design model.
    seed : int
        Study seed: run k draws from ``SeedSequence(seed, spawn_key=(k,))``.
    uncertainty : Uncertainty, str or path, optional
        The distributions (default the packaged ``uncertainty_default.toml``).
    noise : {"ideal", "typical"}
        Sensor model (the noise seed of run k comes from its seed sequence).
    out : str or pathlib.Path
        Output folder (module docstring).
    workers : int, optional
        Local worker processes (default: the CPUs available; 1 runs in this process).
    resume : bool
        Continue the study stored in ``out`` (its definition comes from ``state.json``).
    linear : bool
        Compute the linear margins of each sampled plant (gain margin [dB], phase margin
        [deg]).
    chunk : int, optional
        Runs per task (default :func:`default_chunk`); the rows do not depend on it.
    dask : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``).
    dask_local : int, optional
        Start a local Dask cluster of this many worker processes (no dashboard).
    progress : callable, bool or None
        ``progress(runs_done)``; None: a tqdm bar on a terminal, quiet otherwise; False:
        quiet.
    stop_after : int, optional
        Stop (as if interrupted) after this many runs are written (tests).

    Returns
    -------
    MonteCarloResult
        Or None when stopped by ``stop_after`` before the end.

    Raises
    ------
    ParameterError
        Invalid arguments, or ``resume`` without a stored study, or an existing study in
        ``out`` without ``resume``.
    """
    from ..fs import _FolderLock, check_folder_target
    from ..simulation.workers import local_workers
    out = check_folder_target(out)
    if dask is not None and dask_local is not None:
        raise ParameterError("dask = ADDRESS and dask_local = N exclude each other; allowed "
                             "one of them")
    if dask_local is not None:
        dask_local = check_int("--dask-local", dask_local, low=1, high=256)
    nw = dask_local or 1 if (dask or dask_local) else local_workers(workers, "--workers")
    if resume:
        spec, n, state = load_study(out)
    else:
        spec = _new_spec(scenario, strategies, seed, uncertainty, noise, linear)
        n = check_int("n (--n)", n, low=1, high=10**9)
        state = None
        if (out / "state.json").exists():
            raise ParameterError(f"{out}: holds a Monte Carlo study already (state.json); "
                                 "allowed: --resume to continue it, or another --out folder")
    if chunk is None:
        chunk = default_chunk(n, nw)
    chunk = check_int("chunk", chunk, low=1)
    out.mkdir(parents=True, exist_ok=True)
    lock = _FolderLock(out, "montecarlo")
    try:
        if state is None:
            # the nominal runs fix the metric columns and load the compiled code here
            # before any worker starts (workers then read the cache, never compile)
            spec = StudySpec(spec.scenario, spec.strategies, spec.uncertainty, spec.seed,
                             spec.noise, spec.linear,
                             engine_metrics(spec.scenario, spec.strategies))
            state = _spec_state(spec, n)
            header = _csv_text([{c: c for c in columns(spec)}], columns(spec))
            (out / "uncertainty.toml").write_text(spec.uncertainty.to_toml(), encoding="utf-8")
            (out / "scenario.toml").write_text(spec.scenario.to_toml(), encoding="utf-8")
            with open(out / "runs.csv", "w", encoding="utf-8", newline="") as f:
                f.write(header)
                f.flush()
                os.fsync(f.fileno())
            state.update(done=0, csv_bytes=len(header.encode()), complete=False)
            _write_state(out, state)
        else:
            finished = _finished_study(out, spec, n, state)
            if finished is not None:
                return finished
            engine_metrics(spec.scenario, spec.strategies[:1])   # warm the cache
            with open(out / "runs.csv", "r+b") as f:
                f.truncate(int(state["csv_bytes"]))
        done = _run_rows(spec, n, out, state, chunk, nw, dask, dask_local, progress,
                         stop_after)
        if done < n:
            return None
        from ..output import write_json
        from .readme import write_readme
        from .stats import summarise
        doc = summarise(out, spec, n)
        write_json(out / "summary.json", doc)
        write_readme(out, spec, n, doc)
        return MonteCarloResult(spec, n, out, doc)
    finally:
        lock.release()


def _finished_study(out: Path, spec: StudySpec, n: int, state: dict
                    ) -> MonteCarloResult | None:
    """The stored result of a complete study (every run in ``runs.csv``, ``summary.json``
    and ``README.md`` written after them), or None when something remains to do.

    A resume of a complete study then returns at once: nothing is simulated, summarised
    or drawn again (the summary is written atomically after the last row, so its presence
    with ``done == n`` and the study's own N, seed and strategies means it summarises
    exactly these rows)."""
    summary, readme = out / "summary.json", out / "README.md"
    if int(state["done"]) < n or not summary.is_file() or not readme.is_file():
        return None
    try:
        doc = json.loads(summary.read_text(encoding="utf-8"))
        study = doc["study"]
        same = (study["n"] == n and study["seed"] == spec.seed
                and list(study["strategies"]) == list(spec.strategies))
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return MonteCarloResult(spec, n, out, doc, reused=True) if same else None


def _new_spec(scenario, strategies, seed, uncertainty, noise, linear) -> StudySpec:
    from ..controllers.strategies import STRATEGIES
    from ..simulation.scenarios import Scenario, get_scenario
    from .uncertainty import Uncertainty, load_uncertainty
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    if not isinstance(sc, Scenario):
        raise ParameterError(f"scenario = {shorten(scenario)}; allowed a name or a Scenario")
    if isinstance(strategies, str):
        strategies = [s.strip() for s in strategies.split(",")]
    strategies = tuple(strategies)
    if not strategies:
        raise ParameterError("strategies is empty; allowed at least one strategy name")
    for s in strategies:
        check_choice("strategy", s, STRATEGIES)
    if len(set(strategies)) != len(strategies):
        raise ParameterError(f"strategies {', '.join(strategies)} repeat a name; allowed each "
                             "once")
    seed = check_int("seed (--seed)", seed, low=0, high=2**63 - 1)
    check_choice("noise (--noise)", noise, NOISE_CHOICES)
    unc = uncertainty if isinstance(uncertainty, Uncertainty) else load_uncertainty(uncertainty)
    return StudySpec(sc, strategies, unc, seed, noise, bool(linear))


def _run_rows(spec, n, out, state, chunk, nw, dask, dask_local, progress, stop_after) -> int:
    """Run every remaining chunk; write rows in run order; return the runs done."""
    cols = columns(spec)
    done = int(state["done"])
    update, close_bar = _progress_bar(progress, n, done)
    starts = list(range(done, n, chunk))
    ex = _executor(nw, dask, dask_local) if starts else None
    pending: dict[int, list] = {}
    try:
        with open(out / "runs.csv", "a", encoding="utf-8", newline="") as f:
            def write_ready():
                nonlocal done
                while done in pending:
                    rows = pending.pop(done)
                    f.write(_csv_text(rows, cols))
                    f.flush()
                    os.fsync(f.fileno())
                    done = min(n, done + chunk)
                    state.update(done=done, csv_bytes=f.tell())
                    _write_state(out, state)
                    update(done)
                    pause_point("montecarlo.rows", done)   # tests interrupt here

                    if stop_after is not None and done >= stop_after and done < n:
                        return True
                return False
            if ex is None:
                for k0 in starts:
                    pending[k0] = run_chunk(spec, k0, min(n, k0 + chunk))
                    if write_ready():
                        return done
                return done
            submit, wait_first, close, workers = ex
            inflight: dict = {}
            it = iter(starts)
            try:
                while True:
                    while len(inflight) < 2 * workers:
                        k1 = next(it, None)
                        if k1 is None:
                            break
                        inflight[submit(run_chunk, spec, k1, min(n, k1 + chunk))] = k1
                    if not inflight:
                        break
                    for fut in wait_first(list(inflight)):
                        pending[inflight.pop(fut)] = fut.result()
                    if write_ready():
                        return done
            except BaseException:
                close(True)
                ex = None
                raise
            finally:
                if ex is not None:
                    close(True)
    finally:
        close_bar()
    return done
