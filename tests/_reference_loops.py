"""Independent ``control.interconnect`` assemblies of the package's loops (test references).

The package assembles every loop with :func:`hasctl.analysis.loop.frozen_loop`; these
build the same loops from named python-control blocks (the plant, each controller's
``ss()``, summing junctions), slow but independent of that assembler. Moved here from
``hasctl.analysis.interconnect.broken_loop`` when it became a call of the assembler.
"""

from __future__ import annotations

import control
import numpy as np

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


def _pid_block(g, act, dt):
    """The position PID of actuator ``act`` ("s" or "m") as a named block: ``g.ss()``, or
    the kernel's difference equation as a discrete transfer function at ``dt``."""
    from _discrete_loop import pid_z
    c = f"c_{'sv' if act == 's' else 'm'}"
    if dt is None:
        sys = control.ss(g.ss())
    else:
        sys = control.ss(pid_z(g.kp, g.ki, g.kd, g.omega_d, dt))
    return control.ss(sys.A, sys.B, sys.C, sys.D, sys.dt, inputs=[f"e_{act}"], outputs=[c],
                      name=f"pid_{act}")


def reference_pid_loops(params, gains, dt=None, loop=None):
    """The two pid position loops by ``control.interconnect``: the plant (sampled by
    ``control.c2d``, zero-order hold, with ``dt``), each PID a block (:func:`_pid_block`).

    ``loop`` None: every loop closed, input ``r`` [m] to both position errors, output
    ``x_c`` [m]; ``loop`` "sha"/"ema": broken at that plant input, output ``L`` (minus the
    controller output) and the other loop closed."""
    lin = Plant(params).linear()
    outs = [list(lin.output_labels).index(n) for n in ("x_s", "x_m", "x_c")]
    P = control.ss(lin.A, np.asarray(lin.B)[:, :2], np.asarray(lin.C)[outs, :],
                   np.zeros((3, 2)))
    if dt is not None:
        P = control.c2d(P, dt, "zoh")
    P = control.ss(P.A, P.B, P.C, P.D, P.dt, inputs=["u_sv", "u_m"],
                   outputs=["x_s", "x_m", "x_c"], name="plant")
    blocks = [P, _pid_block(gains.sha, "s", dt), _pid_block(gains.ema, "m", dt)]
    if loop is None:
        for act, u, c in (("s", "u_sv", "c_sv"), ("m", "u_m", "c_m")):
            blocks += [control.summing_junction(["r", f"-x_{act}"], f"e_{act}", dt=P.dt),
                       control.summing_junction([c], u, dt=P.dt)]
        return control.interconnect(blocks, inplist=["r"], outlist=["x_c"], inputs=["r"],
                                    outputs=["x_c"], check_unused=False)
    x, u, _e, c = _SIG[loop]
    xo, uo, eo, co = _SIG["ema" if loop == "sha" else "sha"]
    blocks += [control.summing_junction([f"-{x}"], f"e_{x[-1]}", dt=P.dt),
               control.summing_junction([f"-{xo}"], eo, dt=P.dt),
               control.summing_junction([co], uo, dt=P.dt),
               control.summing_junction([f"-{c}"], "L", dt=P.dt)]
    return control.interconnect(blocks, inplist=[u], outlist=["L"], inputs=[u],
                                outputs=["L"], check_unused=False)
