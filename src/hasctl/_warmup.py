"""Compile every compiled entry point at once, so that one compilation serves every command.

numba compiles a function at its first call with new argument types, and caches it
(``cache=True``) per function. The commands reach the compiled code through different
entry points: the simulation engine (``simulate``, ``report``, ``sweep``, ``tune``,
``montecarlo``), the fuzzy schedulers' Python-side evaluation (``hasctl fuzzy``, the
figures of the fuzzy surfaces), the nonlinear plant for python-control, the trajectory
generator run over a sampled command. Compiling only what the first command needs left
the rest to compile, with the "once per installation" notice again, when another command
first ran (``hasctl fuzzy`` after ``hasctl report``: 13.6 s).

:func:`compile_entry_points` calls each entry point once on tiny inputs of the types the
package uses; the command line runs it after a command during which numba compiled
(:func:`hasctl._numba_cache.compiled_here`), so the notice is true: the first command
compiles everything, later ones load it from the cache.
"""

from __future__ import annotations

__all__ = ["compile_entry_points"]


def compile_entry_points() -> None:
    """Call every Python-facing compiled function once (compiling the ones not cached).

    The calls are tiny (a 1 ms run, one fuzzy inference, one plant derivative) and their
    results are discarded; nothing is written but numba's cache.
    """
    import dataclasses

    import numpy as np

    from .controllers.fuzzy.scheduler import SCHEDULERS
    from .controllers.strategies import STRATEGIES
    from .controllers.trajectory import generate_trajectory
    from .plant import Plant
    from .simulation import SCENARIOS, simulate

    sc = SCENARIOS["step"]
    sc = sc.replace(duration=10.0 / sc.sample_rate,
                    load=dataclasses.replace(sc.load, enabled=False))
    for name in ("pid", "intelligent"):
        simulate(sc, STRATEGIES[name])
    for sched in SCHEDULERS.values():
        out = sched.output_names[0]
        sched.evaluate(np.zeros(2), np.zeros(2), out)
        sched.firing(0.0, 0.0)
        sched.memberships(0.0, 0.0)
    plant = Plant()
    plant.derivative(np.zeros(8), np.zeros(3))
    sys = plant.nonlinear()
    sys.output(0.0, np.zeros(8), np.zeros(3))
    generate_trajectory(np.zeros(4), 1.0 / sc.sample_rate)
