"""scikit-fuzzy peer of the fuzzy schedulers, built from the same tables (benchmarks only).

scikit-fuzzy is a test/benchmark dependency; the package never imports it.
"""

from __future__ import annotations

import numpy as np

INPUT_LABELS = ("NB", "NS", "ZE", "PS", "PB")
OUTPUT_LABELS = ("S", "MS", "M", "MB", "B")


def skfuzzy_simulation(sched, output, dx=5e-4):
    """scikit-fuzzy simulation of one scheduler output (inputs "e", "de"; output "k").

    Parameters
    ----------
    sched : hasctl.controllers.fuzzy.FuzzyScheduler
        Scheduler whose tables are used.
    output : str
        Output name, e.g. ``"Kp"``.
    dx : float
        Spacing of the consequent universe [-].
    """
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    e0, e1 = sched.e_mf[0, 0], sched.e_mf[-1, 2]
    d0, d1 = sched.de_mf[0, 0], sched.de_mf[-1, 2]
    ant_e = ctrl.Antecedent(np.arange(e0, e1 + 0.5, 1.0), "e")     # vertices are integers
    ant_de = ctrl.Antecedent(np.arange(d0, d1 + 0.5, 1.0), "de")
    out_mf = sched.outputs[output]
    lo, hi = out_mf[0, 0], out_mf[-1, 2]
    uni = np.round(np.linspace(lo, hi, int(round((hi - lo) / dx)) + 1), 12)
    cons = ctrl.Consequent(uni, "k", defuzzify_method="centroid")
    for k, lab in enumerate(INPUT_LABELS):
        ant_e[lab] = fuzz.trimf(ant_e.universe, list(sched.e_mf[k]))
        ant_de[lab] = fuzz.trimf(ant_de.universe, list(sched.de_mf[k]))
    for k, lab in enumerate(OUTPUT_LABELS):
        cons[lab] = fuzz.trimf(uni, list(out_mf[k]))
    rules = [ctrl.Rule(ant_de[INPUT_LABELS[i]] & ant_e[INPUT_LABELS[j]],
                       cons[OUTPUT_LABELS[sched.rules[i, j]]])
             for i in range(5) for j in range(5)]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
