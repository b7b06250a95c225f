"""The full hasctl report: model summary, linear analyses, PID vs intelligent comparison.

Runs the same library function as ``hasctl report``
(:func:`hasctl.report.write_report`) and writes ``OUT/README.md``,
``OUT/frequency_response.md``, ``OUT/time_domain.md``, PNG figures,
``OUT/results.json`` and ``OUT/manifest.json``, atomically.

Usage::

    python analyses/report.py [--out DIR] [--quick] [--retune] [--params FILE]
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    """Parse arguments and write the report; return the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="reports", help="output directory")
    ap.add_argument("--quick", action="store_true", help="short horizons (test mode)")
    ap.add_argument("--retune", action="store_true", help="re-run the PSO")
    ap.add_argument("--params", help="TOML parameter file overriding Table 5")
    args = ap.parse_args(argv)
    from hasctl.parameters import TABLE5, load_parameters
    from hasctl.report import write_report
    params = load_parameters(args.params) if args.params else TABLE5
    res = write_report(args.out, params, quick=args.quick, retune=args.retune,
                       argv=["python", "analyses/report.py"] + list(argv or sys.argv[1:]))
    for c in res["claims"]:
        print(f"{'holds' if c['holds'] else 'FAILS'}: {c['statement']} "
              f"(ratio {c['ours_ratio']:.2f})")
    print(f"written: {args.out}/README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
