"""Every wall time the documentation states, measured by one script on one machine.

Usage::

    python benchmarks/timings.py [--runs N] [--only NAME[,NAME...]] [--json FILE]
    python benchmarks/timings.py --list
    python benchmarks/timings.py --readme README.md   # rewrite its timings block

Each item runs one ``hasctl`` command in a fresh process (as a user would) and prints its
median wall time over ``--runs`` runs, with the machine (CPU model, CPU count, platform)
and the 1-minute load average before and after it: on a shared machine a wall time means
nothing without the load it was measured under. The documentation quotes these figures
and names this script; re-run it to check them on your machine.

Items (the default set is every item not marked *long*):

- ``compile``: ``hasctl fuzzy`` with a fresh ``NUMBA_CACHE_DIR``: the one compilation of
  every compiled entry point after an installation (``hasctl._warmup``);
- ``report-cold``: ``hasctl report`` with a fresh ``NUMBA_CACHE_DIR`` (compilation
  included, as after a fresh install);
- ``report``, ``report-quick``: ``hasctl report`` [``--quick``], warm (before the first warm
  item the script fills the package's numba cache, untimed);
- ``frequency``, ``frequency-quick``: ``hasctl frequency`` [``--quick``], warm;
- ``montecarlo-resume``: ``hasctl montecarlo --resume`` on a copy of the complete study in
  ``reports/montecarlo/`` (returns at once);
- ``tune-all`` (*long*): ``hasctl tune --all`` into a temporary folder (the fair
  protocol's three tunings);
- ``tests`` (*long*): ``python -m pytest -q`` (the whole suite, as ``.ci/run``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _hasctl(*args: str) -> list[str]:
    return [sys.executable, "-m", "hasctl", *args]


def _items(tmp: Path) -> dict:
    """name -> (command, fresh numba cache per run, long, what it measures)."""
    mc = tmp / "mc"
    return {
        "compile": (_hasctl("fuzzy", "position", "--grid", "3", "--json"), True, False,
                    "one compilation of every compiled entry point (fresh cache)"),
        "report-cold": (_hasctl("report", "--out", str(tmp / "r")), True, False,
                        "hasctl report after a fresh install (compilation included)"),
        "report": (_hasctl("report", "--out", str(tmp / "r")), False, False,
                   "hasctl report, warm"),
        "report-quick": (_hasctl("report", "--quick", "--out", str(tmp / "rq")), False,
                         False, "hasctl report --quick, warm"),
        "frequency": (_hasctl("frequency", "--out", str(tmp / "f")), False, False,
                      "hasctl frequency, warm"),
        "frequency-quick": (_hasctl("frequency", "--quick", "--out", str(tmp / "fq")), False,
                            False, "hasctl frequency --quick, warm"),
        "montecarlo-resume": (_hasctl("montecarlo", "--resume", "--out", str(mc)), False,
                              False, "hasctl montecarlo --resume of a complete 500-run study"),
        "tune-all": (_hasctl("tune", "--all", "--out-dir", str(tmp / "tuned")), False, True,
                     "hasctl tune --all (pid, classical, intelligent; fair protocol)"),
        "tests": ([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"], False,
                  True, "the whole test suite (python -m pytest)"),
    }


def machine() -> str:
    """One line naming the machine: CPU model, CPU count, platform, Python."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{model}, {os.cpu_count()} CPUs, {platform.platform()}, "
            f"Python {platform.python_version()}")


def _load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:       # pragma: no cover - not on Windows
        return float("nan")


def measure(name: str, item: tuple, runs: int, tmp: Path) -> dict:
    """Median wall time [s] of ``runs`` runs of one item, and the load around them."""
    cmd, fresh, _long, what = item
    env = {**os.environ, "MPLBACKEND": "Agg"}
    times, loads = [], [_load()]
    for k in range(runs):
        if name == "montecarlo-resume":
            shutil.rmtree(tmp / "mc", ignore_errors=True)
            shutil.copytree(ROOT / "reports" / "montecarlo", tmp / "mc")
        if fresh:
            env["NUMBA_CACHE_DIR"] = str(tmp / f"numba-{name}-{k}")
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, env=env, cwd=ROOT if name == "tests" else tmp,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
        loads.append(_load())
    return {"item": name, "what": what, "median_s": statistics.median(times),
            "runs_s": times, "load_1min": loads}


def block(results: list[dict]) -> str:
    """The README's timings block: the machine, the date, the load, one row per item."""
    lo = min(min(r["load_1min"]) for r in results)
    hi = max(max(r["load_1min"]) for r in results)
    lines = [f"Measured {time.strftime('%Y-%m-%d', time.gmtime())} on {machine()}, "
             f"1-minute load average {lo:.1f}-{hi:.1f} (an idle machine is faster).", "",
             "| item | what | wall time [s] |", "|---|---|---:|"]
    lines += [f"| `{r['item']}` | {r['what']} | {r['median_s']:.1f} |" for r in results]
    return "\n".join(lines)


def write_block(path: Path, results: list[dict]) -> None:
    """Replace the text between ``<!-- timings:start -->`` and ``<!-- timings:end -->``."""
    text = path.read_text(encoding="utf-8")
    start, end = "<!-- timings:start -->\n", "<!-- timings:end -->"
    i, j = text.index(start) + len(start), text.index(end)
    path.write_text(text[:i] + block(results) + "\n" + text[j:], encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    """Print each item's median wall time [s], the machine and the load; return 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1, help="runs per item (median printed)")
    ap.add_argument("--only", default="", help="comma-separated items (default: not long)")
    ap.add_argument("--json", default="", help="also write the figures to this file")
    ap.add_argument("--list", action="store_true", help="list the items and exit")
    ap.add_argument("--readme", default="", help="rewrite the block between the timings "
                    "markers of this file with the figures")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        items = _items(tmp)
        if args.list:
            for name, (_c, _f, long, what) in items.items():
                print(f"{name:18s} {what}{' (long)' if long else ''}")
            return 0
        names = ([n.strip() for n in args.only.split(",") if n.strip()] if args.only
                 else [n for n, it in items.items() if not it[2]])
        unknown = [n for n in names if n not in items]
        if unknown:
            ap.error(f"--only: unknown item(s) {', '.join(unknown)}; allowed: "
                     f"{', '.join(items)}")
        print(f"machine: {machine()}")
        print(f"date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
        out = []
        warm = False
        for name in names:
            if not items[name][1] and not warm:
                # warm items use the package's own cache: fill it first (untimed), so that
                # the first of them does not pay a compilation (a source change drops it)
                subprocess.run(items["compile"][0], check=True, cwd=tmp,
                               env={**os.environ, "MPLBACKEND": "Agg"},
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                warm = True
            r = measure(name, items[name], args.runs, tmp)
            out.append(r)
            print(f"{name:18s} {r['median_s']:8.1f} s  (median of {len(r['runs_s'])}; load "
                  f"{min(r['load_1min']):.1f}-{max(r['load_1min']):.1f})  {r['what']}",
                  flush=True)
    if args.readme:
        write_block(Path(args.readme), out)
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": machine(), "items": out},
                                              indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
