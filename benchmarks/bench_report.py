"""Wall time of a full default ``hasctl report``: cold (fresh numba cache) and warm.

Usage::

    python benchmarks/bench_report.py [--quick] [--runs N]

The cold run sets ``NUMBA_CACHE_DIR`` to a fresh temporary folder, so every
compiled function (plant right-hand side, fuzzy engine, controller loop) is
compiled again, as after a fresh install. The warm runs reuse that cache.
Target (issue 5): cold <= 180 s on the 2-core reference machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def _run(out, cache, quick):
    env = {**os.environ, "MPLBACKEND": "Agg", "NUMBA_CACHE_DIR": cache}
    cmd = [sys.executable, "-m", "hasctl", "report", "--out", out] + (["--quick"] if quick
                                                                      else [])
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    """Print cold and warm wall times [s]; return 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--runs", type=int, default=2, help="warm runs (median printed)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        cache = os.path.join(d, "numba-cache")
        out = os.path.join(d, "reports")
        cold = _run(out, cache, args.quick)
        warm = [_run(out, cache, args.quick) for _ in range(args.runs)]
    mode = "quick" if args.quick else "full default"
    print(f"hasctl report ({mode}), {os.cpu_count()} CPUs")
    print(f"  cold (fresh NUMBA_CACHE_DIR): {cold:7.1f} s")
    print(f"  warm (median of {len(warm)}):       {statistics.median(warm):7.1f} s  "
          f"(runs: {', '.join(f'{w:.1f}' for w in warm)})")
    print(f"  target: cold <= 180 s -> {'met' if cold <= 180 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
