"""``hasctl tune``: PSO-tune pid, classical or intelligent under the fair-comparison protocol.

Without options it writes ``./pid_gains.toml`` (the fair protocol: step + dynamic cost,
robustness constraint, :mod:`hasctl.tuning.run`); ``--strategy classical`` /
``intelligent`` the classical / intelligent file; ``--all`` all three for the
``--weight`` given into ``--out-dir`` (PID first, since the intelligent ranges are
centred on the tuned PID gains). The defaults are in the working folder, never in the
package. Writing into the package's data folder (``src/hasctl/data``) is allowed only
when it is named explicitly and the package is a source checkout (``--out-dir
src/hasctl/data`` regenerates the stored files); into an installed copy (site-packages)
it is refused: a reinstall would silently discard the files, and every user of that
installation would get the new defaults.
``--quick`` is a tiny budget on short scenarios (for tests).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..controllers.tuned import WEIGHTS
from ..tuning.settings import (
    DEFAULT_SETTINGS,
    QUICK_ITERATIONS,
    QUICK_PARTICLES,
    QUICK_SCENARIOS,
    STRATEGY_NAMES,
    TUNE_SCENARIOS,
    TuneSettings,
    quick_settings,
)
from . import add_params_option, params_from_args

if TYPE_CHECKING:
    from ..simulation.scenarios import Scenario

__all__ = ["output_path"]


def register(sub: argparse._SubParsersAction) -> None:
    """Register the ``tune`` subcommand."""
    d = DEFAULT_SETTINGS
    p = sub.add_parser(
        "tune", help="PSO-tune pid, classical or intelligent (fair-comparison protocol)",
        description="Particle-swarm tuning on the step and dynamic scenarios (each cut at "
                    "4 s) with the cost sum of ITAE + weight x integral |F_fight|, under the "
                    "robustness constraint (docs/tuning.md). Writes ./<stored file name> "
                    "unless --out is given.")
    p.add_argument("--strategy", choices=STRATEGY_NAMES, default="pid",
                   help="the strategy to tune (default %(default)s)")
    p.add_argument("--protocol", choices=("fair", "step-only"), default="fair",
                   help="fair: step + dynamic cost, robustness constraint, omega_tr/zeta_tr "
                        "tuned (default); step-only: the protocol of the *_step_only.toml "
                        "files (pid, intelligent)")
    p.add_argument("--weight", choices=tuple(WEIGHTS), default="default",
                   help="force-fight weight tag: " +
                        ", ".join(f"{k} = {v:g} mrad s/kN" for k, v in WEIGHTS.items()))
    p.add_argument("--all", action="store_true",
                   help="tune pid, classical and intelligent at --weight (into --out-dir)")
    p.add_argument("--particles", type=int, default=d.n_particles, metavar="N",
                   help="swarm size (default %(default)s)")
    p.add_argument("--iterations", type=int, default=d.max_iter, metavar="N",
                   help="most PSO iterations (default %(default)s)")
    p.add_argument("--seed", type=int, default=d.seed,
                   help="seed of the swarm's random numbers (default %(default)s)")
    p.add_argument("--gain-margin", type=float, default=d.gain_margin_db, metavar="DB",
                   help="robustness constraint: least gain margin [dB] (default %(default)g)")
    p.add_argument("--phase-margin", type=float, default=d.phase_margin_deg, metavar="DEG",
                   help="robustness constraint: least phase margin [deg] (default "
                        "%(default)g)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of simulate_many (1 = serial; default: the CPUs "
                        "available)")
    p.add_argument("--out", metavar="FILE",
                   help="output TOML (default: ./<stored file name>, e.g. ./pid_gains.toml; "
                        "never the installed package)")
    p.add_argument("--out-dir", metavar="DIR", default=".",
                   help="folder of the files written by --all (default: the working folder)")
    p.add_argument("--quick", action="store_true",
                   help=f"small budget ({QUICK_PARTICLES} particles, {QUICK_ITERATIONS} "
                        "iteration; replaces --particles/--iterations) on the 1-s scenarios "
                        "(tests); the result is never worse than the starting point")
    p.add_argument("--checkpoint", metavar="FILE", help="PSO checkpoint, rewritten every "
                                                       "iteration")
    p.add_argument("--resume", action="store_true", help="continue from --checkpoint")
    add_params_option(p)
    p.set_defaults(func=run, prepare=prepare)


def _one(args, strategy, weight, settings, params, out, scenario, workers, pid_gains=None,
         all_dir=None):
    from ..tuning.progress import TerminalProgress
    from ..tuning.run import command_line, tune
    t0 = time.perf_counter()
    cmd = command_line(strategy, weight, settings, args.protocol, quick=args.quick,
                       params_file=args.params, all_dir=all_dir)
    with TerminalProgress(f"tune {strategy} ({weight})", every=5) as bar:
        r = tune(strategy, weight, settings, out=out, params=params, workers=workers,
                 progress=bar, checkpoint=args.checkpoint, resume=args.resume,
                 scenario=scenario if args.protocol == "fair" else scenario[:1],
                 pid_gains=pid_gains, protocol=args.protocol, command=cmd)
    res = r["result"]
    if r["note"]:
        print(f"{strategy}: {r['note']}"
              + ("; the file holds the starting point" if r["kept_start"] else ""))
    print(f"{strategy} (weight {weight} = {r['weight']:g} mrad s/kN): cost "
          f"{r['cost_before']['cost']:.4g} -> {res.cost_best:.4g} mrad s^2 in "
          f"{res.n_evaluations} evaluations ({res.n_rejected} rejected by the "
          "constraint, "
          f"{res.n_nonfinite} non-finite, {r['n_failed']} diverged); {res.stop_message}; "
          f"{time.perf_counter() - t0:.1f} s; wrote {r['path']}")
    return r


def _same_gains(a, b) -> bool:
    """Whether two gain sets hold the same values (names and sources aside)."""
    return all(a.to_dict()[k] == b.to_dict()[k] for k in ("sha", "ema"))


def output_path(args: argparse.Namespace) -> Path:
    """The file written by ``hasctl tune`` without ``--all``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.

    Returns
    -------
    pathlib.Path
        ``--out``, or the stored file's name (e.g. ``pid_gains.toml``) in the working
        folder.
    """
    from ..controllers.tuned import data_path
    return Path(args.out or data_path(args.strategy, args.weight, args.protocol).name)


def _source_checkout(data: Path) -> bool:
    """Whether the package data folder ``data`` is ``<checkout>/src/hasctl/data`` of a
    source checkout (a ``pyproject.toml`` beside ``src``), not an installed copy."""
    src = data.parent.parent
    return src.name == "src" and (src.parent / "pyproject.toml").is_file()


def _refuse_installed_data(folder: Path, flag: str) -> None:
    """Refuse an output folder inside the data folder of an installed package."""
    from ..controllers.tuned import data_path
    from ..errors import ParameterError
    data = data_path().parent.resolve()
    target = folder.resolve()
    if (target == data or data in target.parents) and not _source_checkout(data):
        raise ParameterError(f"{flag} {folder}: is the data folder of the installed hasctl "
                             f"package ({data}); allowed any other folder (the stored files "
                             "are regenerated from a source checkout: --out-dir "
                             "src/hasctl/data)")


def prepare(args: argparse.Namespace) -> tuple:
    """Check every input of ``hasctl tune`` before any work. Returns ``(settings,
    scenarios, params, workers)``: the budget, the tuning scenarios, the plant
    parameters (SI) and the local worker count (capped at the CPUs available, with a
    warning). Refuses (ParameterError): invalid budget or seed, ``--all`` with
    ``--out``/``--checkpoint``, ``--resume`` without ``--checkpoint``, an output or
    checkpoint path that is a folder, an output in the data folder of an installed (not
    source-checkout) package."""
    from ..errors import ParameterError
    from ..fs import check_file_target, check_folder_target
    from ..simulation.workers import local_workers
    settings = TuneSettings(n_particles=args.particles, max_iter=args.iterations,
                            seed=args.seed, patience=DEFAULT_SETTINGS.patience,
                            tol=DEFAULT_SETTINGS.tol, gain_margin_db=args.gain_margin,
                            phase_margin_deg=args.phase_margin)
    scenario: tuple[Scenario, ...] = TUNE_SCENARIOS
    if args.quick:
        if (args.particles, args.iterations) != (DEFAULT_SETTINGS.n_particles,
                                                 DEFAULT_SETTINGS.max_iter):
            raise ParameterError(f"--quick sets the budget ({QUICK_PARTICLES} particles x "
                                 f"{QUICK_ITERATIONS} iteration); allowed --quick or "
                                 "--particles/--iterations, not both")
        settings = quick_settings(settings)
        scenario = QUICK_SCENARIOS
    if args.protocol == "step-only" and (args.all or args.strategy == "classical"):
        raise ParameterError("--protocol step-only tunes pid or intelligent (one --strategy); "
                             "classical and --all are fair-protocol only")
    if args.all and (args.out or args.checkpoint):
        raise ParameterError("--all writes one file per strategy and weight into --out-dir; "
                             "drop --out/--checkpoint")
    if args.resume and not args.checkpoint:
        raise ParameterError("--resume needs --checkpoint FILE (the checkpoint to continue)")
    if args.all:
        check_folder_target(args.out_dir, "--out-dir")
        _refuse_installed_data(Path(args.out_dir), "--out-dir")
    else:
        if args.out:
            check_file_target(args.out, "--out")
        _refuse_installed_data(output_path(args).parent, "--out")
    if args.checkpoint:
        check_file_target(args.checkpoint, "--checkpoint")
    params = params_from_args(args)
    return settings, scenario, params, local_workers(args.workers, "--workers")


def run(args: argparse.Namespace) -> int:
    """Run ``hasctl tune``."""
    from ..controllers.tuned import data_path
    settings, scenario, params, workers = prepare(args)
    if args.all:
        from ..tuning.run import default_centre
        w = args.weight
        _one(args, "pid", w, settings, params,
                  Path(args.out_dir) / data_path("pid", w).name, scenario, workers)
        rc = _one(args, "classical", w, settings, params,
                  Path(args.out_dir) / data_path("classical", w).name, scenario, workers)
        # the protocol's order: the intelligent ranges are centred on the tuned classical
        # gains (docs/assumptions.md, "Fair comparison protocol", Budget); the file's
        # command is the single one when that centre is the stored classical set (which
        # hasctl tune --strategy intelligent centres on), else this --all run
        centre = rc["strategy"].gains
        same = _same_gains(centre, default_centre(w, args.protocol))
        _one(args, "intelligent", w, settings, params,
             Path(args.out_dir) / data_path("intelligent", w).name, scenario,
             workers, pid_gains=centre, all_dir=None if same else args.out_dir)
        return 0
    _one(args, args.strategy, args.weight, settings, params, output_path(args), scenario,
         workers)
    return 0
