"""Golden master: every published number of the package against the stored file.

The stored file ``tests/data/golden_master.json`` is made by
``python tests/golden/golden_master.py --write`` (see that module). Within one
environment a refactor must leave it bit-identical: that is the developer's check,
``python tests/golden/golden_master.py --check``, not this test. This test allows per
quantity class (``golden_master.CLASSES``) what the numbers move between supported
environments (library versions, CPU code paths), measured with ``--dump`` in each
environment and ``--spread`` between them (docs/installation.md, "Checking two
environments"), times a safety factor. Regenerating the file is a commit of its own
that lists the changes.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent

# Relative tolerances per quantity class (on the scale of golden_master._scale), each the
# largest spread measured between any two of four result sets, times a safety factor of
# 28-55. Measured 2026-12-24 on the one CPU model available here (AMD EPYC under KVM,
# LLVM "znver3", AVX2 + FMA, no AVX-512), with the golden master's --dump / --spread:
#   old: Python 3.11.7, numpy 1.26.4, scipy 1.11.4, numba 0.59.1 / llvmlite 0.42.0,
#        python-control 0.10.1 (the oldest versions pyproject.toml allows)
#   new: Python 3.11.7, numpy 2.4.6, scipy 1.17.1, numba 0.68.1 / llvmlite 0.50.0,
#        python-control 0.10.2 (the newest releases that day)
#   cpu: "new" with the CPU code paths of an older x86-64 forced where a library lets
#        them be chosen: OPENBLAS_CORETYPE=Prescott (SSE3 BLAS/LAPACK kernels, no FMA),
#        NUMBA_CPU_NAME=generic (the loop compiled for baseline x86-64),
#        NPY_DISABLE_CPU_FEATURES=X86_V3 (numpy's AVX2/FMA3 loops off),
#        GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA (libm's non-FMA variants).
#   stored: tests/data/golden_master.json as written before this measurement, on the
#        authors' machine (its environment was not recorded; its runs are bit-identical
#        to "new", its frequency results are not, so its CPU or libraries differed).
# No second CPU model could be measured; the "cpu" run stands in for one. A CPU that
# takes another branch somewhere (a threshold, a saturation, a fuzzy rule edge at a
# different sample) can move a number by more: such a failure is a finding, to be measured
# with --spread on that machine, not a reason to loosen these blindly.
TOLERANCES = {
    # measured 1.9e-10 (new vs cpu: load_extra_deviation_mrad of dynamic/intelligent-
    # measured-ff, -2.4e-3 mrad, a difference of two deviations); 0 between old and new
    # and between either and the stored file; x50
    "metrics": 1e-8,
    # measured 4.8e-12 (new vs cpu, u_11 of dynamic/intelligent-measured-ff); 4.2e-16 old
    # vs new (numpy's summation); x40
    "series.l2": 2e-10,
    # measured 4.2e-12 (new vs cpu, the same column); 0 old vs new; x50
    "series.max_abs": 2e-10,
    # measured 7.1e-12 of the column's max_abs (new vs cpu, u_m of dynamic/intelligent-
    # measured-ff); 0 old vs new; x28
    "series.points": 2e-10,
    # measured 3.0e-9 (new vs cpu: envelope.with_force_loops.sha.phase_margin_deg, a worst
    # case over 145 gain sets); 1.1e-10 old vs new (validation.ema.linear.phase_deg at
    # -102 dB); x33
    "frequency": 1e-7,
    # measured 1.8e-8 (new vs cpu), 1.3e-8 (old vs new): loops.ema.discrete.
    # sensitivity_peak_rad_s; the location of a smooth maximum is fixed only to about
    # sqrt(eps) = 1.5e-8 relative, so this is its conditioning, not noise; x55
    "frequency.peak_location": 1e-6,
    # measured 3.4e-8 (the stored file vs old: validation.ema.difference.deg[11], the
    # simulated-vs-linear phase difference at the highest validation frequency, 2.2e-4
    # deg, compared in deg), 3.2e-8 old vs new, 2.6e-8 new vs cpu; x29
    "frequency.residual": 1e-6,
}


def _module():
    spec = importlib.util.spec_from_file_location("golden_master",
                                                  HERE.parent / "golden" / "golden_master.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow  # 46 runs and the frequency report: ~60 s on a loaded 2-core machine
def test_golden_master_within_the_cross_environment_spread():
    gm = _module()
    stored = json.loads(gm.DATA.read_text())
    new = gm.compute()
    bad = gm.compare(stored, new, rtol=TOLERANCES)
    assert not bad, (f"{len(bad)} numbers moved beyond the cross-environment tolerances "
                     f"{TOLERANCES}:\n" + "\n".join(bad[:30]))


def test_every_class_has_a_tolerance_and_every_number_a_class():
    gm = _module()
    assert set(TOLERANCES) == set(gm.CLASSES)
    assert all(isinstance(v, float) and 0 < v < 1e-3 for v in TOLERANCES.values())
    stored = json.loads(gm.DATA.read_text())
    classes = {gm.quantity_class(k) for k, *_ in gm._pairs(stored, stored)}
    assert classes == set(gm.CLASSES)  # no class is empty, none unknown


def test_compare_detects_a_change():
    # the comparison itself must be able to fail: in every class, a change of 10x the
    # class's tolerance (on the scale it is measured against) is reported, half of it not
    gm = _module()
    stored = json.loads(gm.DATA.read_text())
    a = gm.flat(stored)
    seen = set()
    for key, value in a.items():
        c = gm.quantity_class(key)
        if c in seen or isinstance(value, bool) or not isinstance(value, float) \
                or value == 0.0 or not math.isfinite(value) or "_attenuation_db" in key:
            continue
        _, _, scale = gm._scale(key, value, value, a)
        for factor, found in ((10.0, True), (0.5, False)):
            b = dict(a)
            b[key] = value + factor * TOLERANCES[c] * scale
            bad = gm.compare_flat(a, b, rtol=TOLERANCES)
            assert (len(bad) == 1) is found, (key, factor, bad)
        seen.add(c)
    assert seen == set(gm.CLASSES)
    # structure: a run missing on one side, or a longer list, is a difference
    new = json.loads(gm.DATA.read_text())
    del new["runs"][next(iter(new["runs"]))]
    assert any("only in stored" in s for s in gm.compare(stored, new, rtol=TOLERANCES))
    new = json.loads(gm.DATA.read_text())
    new["frequency"]["loops"]["ema_alone"]["phase_crossovers_rad_s"].append(408.0)
    assert any("only in new" in s for s in gm.compare(stored, new, rtol=TOLERANCES))


def test_pole_order_is_not_a_difference():
    # a conjugate pair listed the other way round (numpy 1.26 vs 2.4) is the same result
    gm = _module()
    stored = json.loads(gm.DATA.read_text())
    new = json.loads(gm.DATA.read_text())
    poles = new["frequency"]["closed_loop"]["poles_rad_s"]
    k = next(i for i, p in enumerate(poles) if p[1] != 0.0)
    poles[k], poles[k + 1] = poles[k + 1], poles[k]
    assert gm.compare(stored, new, rtol=0.0) == []
    poles[k][1] *= 1 + 1e-6
    assert gm.compare(stored, new, rtol=TOLERANCES) != []
