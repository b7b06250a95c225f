"""Frequency-response report of the PID loops (the library function behind ``hasctl frequency``).
==============================================================================================

Computes every linear analysis of the stored PSO-tuned gains on Table 5 and writes
``frequency_report/frequency_response.md``, its figures and ``results.json``.
``python analyses/frequency_response.py [OUT] [--quick]``.
"""

import sys

from hasctl.report import write_frequency_report

out = next((a for a in sys.argv[1:] if not a.startswith("--")), "frequency_report")
results = write_frequency_report(out, quick="--quick" in sys.argv)  # Table 5, tuned gains
for loop in ("sha", "ema"):
    m = results["loops"][loop]
    print(f"{loop}: GM {m['gain_margin_db']:.2f} dB, PM {m['phase_margin_deg']:.1f} deg, "
          f"Ms {m['sensitivity_peak']:.3f}")
print(f"written: {out}/frequency_response.md")
