"""Independent ``control.interconnect`` assemblies of the package's loops (test references).

The package assembles every loop with :func:`hasctl.analysis.loop.frozen_loop`; these
build the same loops from named python-control blocks (the plant, each controller's
``ss()``, summing junctions), slow but independent of that assembler. Moved here from
``hasctl.analysis.interconnect.broken_loop`` when it became a call of the assembler.
"""

from __future__ import annotations

import control

from hasctl.analysis.interconnect import PASSIVE
from hasctl.plant import Plant

_SIG = {"sha": ("x_s", "u_sv", "e_s", "c_sv"), "ema": ("x_m", "u_m", "e_m", "c_m")}


def reference_broken_loop(plant, gains, loop="sha", other="closed", load_pressure=0.0,
                          bypass_damping=None):
    """``broken_loop`` by ``control.interconnect``: input the broken plant input, outputs
    the actuator position and ``L`` (minus the controller output)."""
    plant = Plant() if plant is None else plant
    x, u, e, c = _SIG[loop]
    g = getattr(gains, loop)
    if other == "closed":
        P = plant.linear(load_pressure=load_pressure)
        ok = "ema" if loop == "sha" else "sha"
        xo, uo, eo, co = _SIG[ok]
        systems = [P, g.ss(), getattr(gains, ok).ss(),
                   control.summing_junction([f"-{xo}"], eo, name=f"sum_{eo}"),
                   control.summing_junction([co], uo, name=f"sum_{uo}")]
    elif other == "passive":
        from hasctl.plant.degraded import SHA_BYPASS_DAMPING
        sm, em = PASSIVE[loop]
        P = plant.degraded_linear(sm, em, load_pressure=load_pressure,
                                  bypass_damping=(SHA_BYPASS_DAMPING if bypass_damping is None
                                                  else bypass_damping))
        systems = [P, g.ss()]
    elif loop == "sha":
        systems = [plant.sha_linear("free", load_pressure=load_pressure), g.ss()]
    else:
        systems = [plant.ema_linear("free"), g.ss()]
    systems += [control.summing_junction([f"-{x}"], e, name=f"sum_{e}"),
                control.summing_junction([f"-{c}"], "L", name="neg_c")]
    return control.interconnect(systems, inplist=[u], outlist=[x, "L"], inputs=[u],
                                outputs=[x, "L"], check_unused=False)
