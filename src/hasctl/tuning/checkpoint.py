"""Checkpoints of the particle-swarm optimiser: the full state, written atomically.

A checkpoint holds the optimiser's settings, its random-generator state, every
particle's position, velocity and best, and the history, so that
:func:`hasctl.tuning.pso.pso_minimize` resumes exactly where it stopped (the
result is identical to an uninterrupted run). A resume is refused when the
checkpoint's settings differ from the call's (:data:`MATCHED_SETTINGS`), including
the description of the problem (``problem``: for ``hasctl tune`` the cost weight,
parameter digest, scenario, strategy base, search space, cost definition and a
digest of the package's sources), each difference named.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import ParameterError, in_words, shorten
from ..fs import atomic_write_text

__all__ = ["write_checkpoint", "load_checkpoint", "CHECKPOINT_KIND",
           "CHECKPOINT_VERSION",
           "MATCHED_SETTINGS"]

CHECKPOINT_KIND = "hasctl.tuning.pso.checkpoint"
CHECKPOINT_VERSION = 1
MATCHED_SETTINGS = ("dim", "bounds", "n_particles", "max_iter", "seed", "variant", "w_start",
                    "w_end", "c1", "c2", "vmax_fraction", "boundary", "tol", "patience",
                    "constrained", "problem")
"""Settings that must agree between a checkpoint and the resuming call."""


def nullable(a):
    """Floats of ``a`` as a list with None for non-finite values (JSON has no infinity)."""
    return [float(z) if math.isfinite(z) else None for z in np.asarray(a, dtype=float).ravel()]


def json_settings(s):
    """The settings dict as JSON-ready data (str, int, float, None and lists of them)."""
    return dict(s)  # settings hold only str/int/float/None/lists of them


def write_checkpoint(path: Path, s: dict, st: dict) -> None:
    """Write the full optimiser state atomically (temporary file + os.replace).

    Parameters
    ----------
    path : pathlib.Path
        Checkpoint file (JSON).
    s : dict
        The optimiser's settings.
    st : dict
        Its state (positions, velocities, bests, RNG state, history).
    """
    h = st["hist"]
    doc = {
        "kind": CHECKPOINT_KIND,
        "version": CHECKPOINT_VERSION,
        "settings": s,
        "iteration": st["iteration"],
        "stall": st["stall"],
        "stop_reason": st["stop_reason"],
        "stop_message": st["stop_message"],
        "rng_state": st["rng"],
        # positions/velocities are always finite; costs use null for +inf.
        "x": st["x"].tolist(),
        "v": st["v"].tolist(),
        "pbest_x": st["pbest_x"].tolist(),
        "pbest_cost": nullable(st["pbest_cost"]),
        "gbest_x": st["gbest_x"].tolist(),
        "gbest_cost": st["gbest_cost"] if math.isfinite(st["gbest_cost"]) else None,
        "history": {"best_cost": nullable(h["best_cost"]),
                    "mean_cost": [None if math.isnan(z) else z for z in h["mean_cost"]],
                    "best_x": h["best_x"], "evaluations": h["evaluations"],
                    "rejected": h["rejected"], "nonfinite": h["nonfinite"]},
    }
    atomic_write_text(path, json.dumps(doc, allow_nan=False))


def _problem_diff(old, new) -> list[str]:
    """What differs between two problem descriptions, entry by entry."""
    if old == new:
        return []
    if not isinstance(old, dict) or not isinstance(new, dict):
        return [f"problem (checkpoint {shorten(old)}, this call {shorten(new)})"]
    return [f"problem.{k} (checkpoint {shorten(old.get(k))}, this call {shorten(new.get(k))})"
            for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]


def _inf(a):
    return np.array([np.inf if z is None else z for z in a], dtype=float)


def load_checkpoint(path: Path, s: dict) -> dict:
    """Read a checkpoint and check that its settings match the call's.

    Parameters
    ----------
    path : pathlib.Path
        Checkpoint file.
    s : dict
        The resuming call's settings.

    Returns
    -------
    dict
        The optimiser state.

    Raises
    ------
    ParameterError
        Unreadable, malformed or truncated file, or settings that differ.
    """
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError(f"pso checkpoint {path}: cannot be read ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise ParameterError(f"pso checkpoint {path}: not valid JSON ({exc}); delete it or "
                             f"run {in_words('without resume', 'without --resume')}") from None
    if not isinstance(doc, dict) or doc.get("kind") != CHECKPOINT_KIND or \
            doc.get("version") != CHECKPOINT_VERSION:
        raise ParameterError(f"pso checkpoint {path}: not a version-{CHECKPOINT_VERSION} "
                             f"'{CHECKPOINT_KIND}' file")
    cs = doc.get("settings")
    if not isinstance(cs, dict):
        raise ParameterError(f"pso checkpoint {path}: malformed (no settings table); delete "
                             f"it or run {in_words('without resume', 'without --resume')}")
    diff = [f"{k} (checkpoint {shorten(cs.get(k))}, this call {shorten(s[k])})"
            for k in MATCHED_SETTINGS if k != "problem" and cs.get(k) != s[k]]
    diff += _problem_diff(cs.get("problem"), s.get("problem"))
    if diff:
        raise ParameterError(f"pso checkpoint {path}: settings differ from this call: "
                             f"{'; '.join(diff)}; resume with the same settings or start afresh "
                             f"({in_words('resume=False', 'without --resume')})")
    try:
        st = _state_from_doc(doc)
    except (KeyError, TypeError, ValueError) as exc:
        raise ParameterError(f"pso checkpoint {path}: malformed or truncated ({shorten(exc)}); "
                             "delete it or run "
                             f"{in_words('without resume', 'without --resume')}") from None
    n, dim = s["n_particles"], s["dim"]
    if st["x"].shape != (n, dim) or st["pbest_cost"].shape != (n,):
        raise ParameterError(f"pso checkpoint {path}: state arrays have shape {st['x'].shape}, "
                             f"expected ({n}, {dim})")
    for key in ("x", "v", "pbest_x", "gbest_x"):
        bad = int(np.count_nonzero(~np.isfinite(st[key])))
        if bad:
            raise ParameterError(f"pso checkpoint {path}: {key} holds {bad} non-finite "
                                 f"value{'s' if bad > 1 else ''} (positions and velocities "
                                 "in search coordinates must be finite); the file is "
                                 "corrupt: delete it or start afresh "
                                 f"({in_words('resume=False', 'without --resume')})")
    return st


def _state_from_doc(doc: dict) -> dict:
    h = doc["history"]
    gc = doc["gbest_cost"]
    return {
        "iteration": int(doc["iteration"]), "stall": int(doc["stall"]),
        "stop_reason": doc["stop_reason"], "stop_message": doc["stop_message"],
        "rng": doc["rng_state"],
        "x": np.array(doc["x"], dtype=float), "v": np.array(doc["v"], dtype=float),
        "pbest_x": np.array(doc["pbest_x"], dtype=float),
        "pbest_cost": _inf(doc["pbest_cost"]),
        "gbest_x": np.array(doc["gbest_x"], dtype=float),
        "gbest_cost": math.inf if gc is None else float(gc),
        "hist": {"best_cost": _inf(h["best_cost"]).tolist(),
                 "mean_cost": [math.nan if z is None else z for z in h["mean_cost"]],
                 "best_x": h["best_x"], "evaluations": h["evaluations"],
                 "rejected": h["rejected"], "nonfinite": h["nonfinite"]},
    }
