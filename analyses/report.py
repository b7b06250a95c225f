"""The full report: model summary, linear analyses, the paper's comparison (``hasctl report``).
============================================================================================

Writes ``reports/README.md``, ``frequency_response.md``, ``time_domain.md``, the figures,
``results.json`` and ``manifest.json`` atomically, and prints the verdict on each of the
paper's claims. ``python analyses/report.py [OUT] [--quick]``.
"""

import sys

from hasctl.report import write_report

out = next((a for a in sys.argv[1:] if not a.startswith("--")), "reports")
results = write_report(out, quick="--quick" in sys.argv,
                       argv=["python", "analyses/report.py", *sys.argv[1:]])
for claim in results["claims"]:
    verdict = "holds" if claim["holds"] else "FAILS"
    print(f"{verdict}: {claim['statement']} (ratio {claim['ours_ratio']:.2f})")
