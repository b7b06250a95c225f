"""Golden master of the package's published numbers (structure issue).

Records, for every built-in strategy x the ``step`` and ``dynamic`` scenarios,
every metric and a digest of every logged time series, plus the
``results.json`` of ``hasctl frequency`` with the stored PSO-tuned gains
(runtimes, dates and the broadband section excluded: :func:`_frequency`). Two uses:

``python tests/golden/golden_master.py --write``
    regenerate ``tests/data/golden_master.json`` with the environment that wrote it
    (only in a commit whose purpose is to change numbers; the commit lists what
    changed: ``--diff`` prints it);
``python tests/golden/golden_master.py --check``
    recompute and say whether every number is *bit-identical* to the stored file
    (expected in the environment that wrote it) or, if not, which numbers differ.
``python tests/golden/golden_master.py --diff``
    print every metric that differs from the stored file, old -> new.
``python tests/golden/golden_master.py --dump FILE``
    recompute and write the numbers to FILE (the stored file's layout plus an
    ``environment`` fingerprint), changing nothing in the repository;
``python tests/golden/golden_master.py --spread A.json [B.json]``
    compare two dumps (or one dump against the stored file), without recomputing:
    the largest relative difference per quantity class (:data:`CLASSES`). This is
    how the cross-environment tolerances of ``tests/project/test_golden_master.py`` were
    measured (docs/installation.md, "Checking two environments").

Bit-identity is a developer tool for refactors within one environment (``--check``).
The committed test (``tests/project/test_golden_master.py``) compares with per-class
tolerances measured across the supported environments: numpy/scipy/LLVM versions
and CPU code paths (FMA, SIMD widths) move the last bits of a float between
machines, and a 50 000-step closed loop carries such differences along.

Series digest (per logged column, display units): the L2 norm, the maximum
absolute value, and the values at 9 evenly spaced samples; the raw log's
SHA-256 is kept for the bit-identical check only.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "data" / "golden_master.json"
SCENARIO_NAMES = ("step", "dynamic")
N_POINTS = 9


def _digest(res) -> dict:
    cols = res.columns()
    n = len(next(iter(cols.values())))
    idx = np.linspace(0, n - 1, N_POINTS).round().astype(int)
    out = {}
    for name, v in cols.items():
        v = np.asarray(v, dtype=float)
        out[name] = {"l2": float(np.sqrt(np.sum(v * v))), "max_abs": float(np.max(np.abs(v))),
                     "points": [float(x) for x in v[idx]]}
    return out


def _log_sha(res) -> str:
    cols = res.columns()
    h = hashlib.sha256()
    for name, v in cols.items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(v, dtype=float).tobytes())
    return h.hexdigest()


def _frequency() -> dict:
    from hasctl.cli import main
    gains = Path(__file__).resolve().parents[2] / "src" / "hasctl" / "data" / "pid_gains.toml"
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "freq"
        import contextlib
        import io
        with contextlib.redirect_stdout(io.StringIO()):
            rc = main(["frequency", "--gains", str(gains), "--out", str(out)])
        assert rc == 0
        res = json.loads((out / "results.json").read_text())
    res.get("meta", {}).pop("runtime_s", None)
    # the broadband section (issue 27) is checked against independent numbers instead
    # (tests/analysis/test_broadband.py, tests/analysis/test_sweep.py): its fitted models'
    # coefficients in z
    # are ill-conditioned (1e-6 relative, docs/frequency_response.md), no quantity for a
    # cross-environment tolerance; left out, every number recorded before it stays checked
    res.pop("broadband", None)
    res.get("meta", {}).get("figures", {}).pop("broadband", None)
    return res


def compute() -> dict:
    """Every recorded number, freshly computed (see the module docstring)."""
    from hasctl.controllers import STRATEGIES
    from hasctl.simulation import SCENARIOS, simulate
    runs = {}
    for sc in SCENARIO_NAMES:
        for name, st in STRATEGIES.items():
            res = simulate(SCENARIOS[sc], st, log_every=1)
            runs[f"{sc}/{name}"] = {"metrics": res.metrics(), "series": _digest(res),
                                    "sha256": _log_sha(res)}
    return {"runs": runs, "frequency": _frequency()}


CLASSES = ("metrics", "series.l2", "series.max_abs", "series.points", "frequency",
           "frequency.peak_location", "frequency.residual")
"""Quantity classes of the golden master, each with its own tolerance: the runs' metrics,
the three parts of a series digest, and the ``hasctl frequency`` results, split where
the conditioning differs: the location of a refined smooth maximum (``*peak_rad_s``,
``*.at_rad_s``: a maximum is flat, so it is fixed only to ~sqrt(eps) relative) and the
residuals (``validation.*`` differences and errors, the feed-forward's residual fight
and error), which are compared relative to the scale of what they are the residual of
(:func:`_scale`)."""


def quantity_class(key: str) -> str:
    """The class (one of :data:`CLASSES`) of a flattened key of :func:`compare`."""
    if key.startswith("frequency"):
        if _residual(key):
            return "frequency.residual"
        last = key.rsplit(".", 1)[-1]
        if last.endswith("peak_rad_s") or last == "at_rad_s":
            return "frequency.peak_location"
        return "frequency"
    if ".series." in key:
        last = key.rsplit(".", 1)[-1]
        if last.startswith("points["):
            return "series.points"
        if last in ("l2", "max_abs"):
            return f"series.{last}"
        raise ValueError(f"unknown series quantity: {key}")
    return "metrics"


_RESIDUAL_VALIDATION = (".difference.", ".settling_residue[", ".distortion[", ".max_error_")
_FF_CASE = "frequency.feedforward.cases."


def _residual(key: str) -> bool:
    if key.startswith("frequency.validation."):
        return any(r in key for r in _RESIDUAL_VALIDATION)
    return key.startswith(_FF_CASE) and not key.startswith(_FF_CASE + "none.")


def _scale(key: str, x: float, y: float, values: dict) -> tuple[float, float, float]:
    """``(x', y', scale)``: the two values as compared and the scale of their difference.

    Series points: their column's ``max_abs``. Validation residuals (frequency-response
    differences in dB and deg, settling residue and distortion as fractions of the
    amplitude): one unit, i.e. compared in absolute terms below 1. Feed-forward cases: the
    residual fight and error relative to those without feed-forward (``cases.none``) at the
    same frequency, and the attenuations [dB] as the ratios ``10^(dB/20)`` to that case
    (scale 1): a -160 dB residual is 1e-8 of the case it is measured against.
    """
    scale = max(abs(x), abs(y))
    if ".series." in key and ".points[" in key:
        return x, y, max(scale, abs(values.get(key.split(".points[")[0] + ".max_abs", 0.0)))
    if key.startswith("frequency") and _residual(key):
        if key.startswith(_FF_CASE):
            if "_attenuation_db." in key:
                x, y = 10 ** (x / 20), 10 ** (y / 20)
                return x, y, max(abs(x), abs(y), 1.0)
            # case names have dots ("bulk_modulus x0.8"), so split at the quantity
            q = next((q for q in (".error_abs.", ".fight_n_per_m.") if q in key), None)
            ref = values.get(_FF_CASE + "none" + q + key.split(q)[-1]) if q else None
            return x, y, max(scale, abs(ref) if isinstance(ref, (int, float)) else 0.0)
        return x, y, max(scale, 1.0)
    return x, y, scale


def _canonical(obj):
    """Closed-loop pole lists in a canonical order (by real, then imaginary part): the order
    of a conjugate pair from an eigenvalue solver is not a result (it differs between
    numpy 1.26 and 2.4)."""
    if isinstance(obj, dict):
        return {k: (sorted(v, key=lambda p: (p[0], p[1]))
                    if k.endswith("poles_rad_s") and isinstance(v, list)
                    and all(isinstance(p, list) and len(p) == 2 for p in v)
                    else _canonical(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_canonical(v) for v in obj]
    return obj


def _flatten(obj, prefix="", out=None):
    out = {} if out is None else out
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _flatten(v, f"{prefix}[{i}]", out)
    else:
        out[prefix] = obj
    return out


def flat(doc: dict) -> dict:
    """The numbers of a golden-master document as compared: flattened keys (``runs.<scenario>/
    <strategy>.metrics.<name>``, ``...series.<column>.l2``, ``frequency.<path>``), without the
    raw logs' SHA-256, pole lists in canonical order (:func:`_canonical`)."""
    return _flatten({"runs": {k: {kk: vv for kk, vv in v.items() if kk != "sha256"}
                              for k, v in doc["runs"].items()},
                     "frequency": _canonical(doc["frequency"])})


def _pairs(stored: dict, new: dict):
    return _pairs_flat(flat(stored), flat(new))


def _pairs_flat(a: dict, b: dict):
    """(key, stored value, new value, relative difference or None) for every number.

    The relative difference is taken to the larger magnitude, or to the scale of
    :func:`_scale` (series points: their column's ``max_abs``, as a value that crosses
    zero has no relative error of its own; residuals: what they are the residual of);
    None marks a missing entry or a changed non-numeric one (its own line in
    :func:`compare`). Pole lists are compared in a canonical order (:func:`_canonical`).
    """
    for k in sorted(set(a) | set(b)):
        if k not in a or k not in b:
            yield k, a.get(k), b.get(k), None
            continue
        x, y = a[k], b[k]
        if isinstance(x, bool) or isinstance(y, bool) or not isinstance(x, (int, float)) \
                or not isinstance(y, (int, float)):
            yield k, x, y, (0.0 if x == y else None)
            continue
        if math.isnan(x) and math.isnan(y):
            yield k, x, y, 0.0
            continue
        if math.isnan(x) or math.isnan(y):
            yield k, x, y, math.inf
            continue
        xs, ys, scale = _scale(k, x, y, a)
        yield k, x, y, (abs(xs - ys) / scale if scale else 0.0)


def compare(stored: dict, new: dict, rtol: float | dict[str, float] = 1e-12) -> list[str]:
    """:func:`compare_flat` of two golden-master documents."""
    return compare_flat(flat(stored), flat(new), rtol)


def compare_flat(a: dict, b: dict, rtol: float | dict[str, float] = 1e-12) -> list[str]:
    """Differences beyond ``rtol`` (relative to the larger magnitude, or the series scale).

    ``rtol`` is one number for every quantity or a dict ``{class: rtol}`` over
    :data:`CLASSES` (every class must be given). Series points are compared relative to
    their column's ``max_abs`` (a value that crosses zero has no relative error of its
    own). Returns one line per difference; keys missing on either side and changed
    non-numeric entries count as differences.
    """
    if isinstance(rtol, dict):
        missing = set(CLASSES) - set(rtol)
        if missing:
            raise ValueError(f"compare: no tolerance for {sorted(missing)}")
    bad = []
    for k, x, y, rel in _pairs_flat(a, b):
        if rel is None:
            if x is None or y is None:
                bad.append(f"{k}: only in {'stored' if y is None else 'new'}")
            else:
                bad.append(f"{k}: {x!r} -> {y!r}")
            continue
        tol = rtol[quantity_class(k)] if isinstance(rtol, dict) else rtol
        if rel > tol:
            bad.append(f"{k}: {x!r} -> {y!r} (rel {rel:.3g})")
    return bad


def spread(a: dict, b: dict) -> dict[str, tuple[float, str, int]]:
    """Largest relative difference per quantity class between two results.

    Returns ``{class: (max relative difference, its key, number of values that differ
    at all)}``; a missing or changed non-numeric entry counts as ``inf``.
    """
    out = {c: (0.0, "", 0) for c in CLASSES}
    for k, _x, _y, rel in _pairs(a, b):
        rel = math.inf if rel is None else rel
        c = quantity_class(k)
        m, key, n = out[c]
        out[c] = (rel, k, n + (rel > 0)) if rel > m else (m, key, n + (rel > 0))
    return out


def environment() -> dict:
    """The environment fingerprint of a dump (:func:`hasctl.provenance.environment`)."""
    from hasctl.provenance import environment as env
    return env()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true")
    g.add_argument("--check", action="store_true")
    g.add_argument("--diff", action="store_true")
    g.add_argument("--dump", metavar="FILE", type=Path,
                   help="recompute and write the numbers (and the environment) to FILE")
    g.add_argument("--spread", metavar="DUMP", type=Path, nargs="+",
                   help="one or two dumps: largest relative difference per quantity class "
                        "(between the two, or the one and the stored file)")
    a = ap.parse_args(argv)
    if a.spread:
        if len(a.spread) > 2:
            ap.error("--spread takes one or two files")
        docs = [json.loads(p.read_text()) for p in a.spread]
        if len(docs) == 1:
            docs.insert(0, json.loads(DATA.read_text()))
            names = [str(DATA), str(a.spread[0])]
        else:
            names = [str(p) for p in a.spread]
        for n, d in zip(names, docs, strict=True):
            print(f"{n}: {json.dumps(d.get('environment', 'no environment recorded'))}")
        print(f"{'class':<16}{'max rel diff':>14}{'differ':>8}  key")
        for c, (m, key, n) in spread(docs[0], docs[1]).items():
            print(f"{c:<16}{m:>14.3g}{n:>8}  {key}")
        return 0
    new = compute()
    if a.dump:
        a.dump.write_text(json.dumps({**new, "environment": environment()}, indent=1,
                                     sort_keys=True, allow_nan=True) + "\n")
        print(f"wrote {a.dump} ({len(new['runs'])} runs + frequency results)")
        return 0
    if a.write:
        DATA.parent.mkdir(parents=True, exist_ok=True)
        DATA.write_text(json.dumps({**new, "environment": environment()}, indent=1,
                                   sort_keys=True, allow_nan=True) + "\n")
        print(f"wrote {DATA} ({len(new['runs'])} runs + frequency results)")
        return 0
    stored = json.loads(DATA.read_text())
    exact = compare(stored, new, rtol=0.0)
    same_sha = all(stored["runs"].get(k, {}).get("sha256") == v["sha256"]
                   for k, v in new["runs"].items()) and set(stored["runs"]) == set(new["runs"])
    if a.check:
        if not exact and same_sha:
            print(f"bit-identical: {len(new['runs'])} runs (metrics, series digests, log "
                  "SHA-256) and the frequency results")
            return 0
        print(f"NOT bit-identical: {len(exact)} numbers differ; log SHA-256 "
              f"{'equal' if same_sha else 'differ'}")
        if stored.get("environment") != environment():
            print(f"  (expected only in the environment that wrote the file: stored "
                  f"{stored.get('environment', 'not recorded')}, this one {environment()}; "
                  "across environments the test's tolerances apply)")
        for line in exact[:40]:
            print("  " + line)
        return 1
    for line in exact:
        if ".series." not in line:
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
