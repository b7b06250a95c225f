"""Solo gains: each survivor's PID for the degraded configuration, with the other lane passive.

Method (docs/model.md, section 'Degraded modes (linear)'): the stored PID's shape is
moved in gain and along the frequency axis,

    C_ab(s) = a C(s/b):   kp' = a kp,  ki' = a b ki,  kd' = a kd / b,  omega_d' = b omega_d

(``a`` scales the loop gain, ``b`` moves the integral corner, the derivative lead and its
filter together, so the controller's shape relative to the crossover is kept). On a
log grid of ``(a, b)`` (:data:`A_GRID` x :data:`B_GRID`, then a finer grid around the
best point, inside the same bounds) the design keeps the candidates whose loop with the
other lane passive (:data:`hasctl.analysis.interconnect.PASSIVE`) is closed-loop stable
and meets the margin requirement plus a cushion (:data:`CUSHION`), and picks the one with
the highest gain crossover frequency (the bandwidth). :func:`write_solo_gains` stores the result in
``src/hasctl/data/solo_gains.toml`` (its one home); :func:`solo_gains` reads it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from .._toml import dumps
from ..controllers.gains import GainSet, PIDGains, pid_matrices
from ..controllers.tuned import DEFAULT_GAINS
from ..controllers.tuned_files import solo_gains, solo_path  # noqa: F401  (their old path)
from ..fs import atomic_write_text
from ..plant import Plant
from .frequency import response_function
from .interconnect import PASSIVE, is_stable, loop_label
from .margins import LoopMargins, loop_margins, margins_from_response
from .requirements import DEFAULT_REQUIREMENTS, Requirements

__all__ = ["A_GRID", "B_GRID", "CUSHION", "SoloDesign", "shaped_gains", "design_solo_gains",
           "write_solo_gains", "solo_gains", "solo_path"]

A_GRID = np.logspace(-2.0, 1.0, 31)
"""Gain factors ``a`` [-] of the coarse grid (0.01 .. 10, 10 per decade)."""

B_GRID = np.logspace(-1.0, 1.0, 21)
"""Frequency factors ``b`` [-] (0.1 .. 10, 10 per decade). The bound is a design choice:
the integral corner, derivative lead and filter stay within a decade of the stored ones
(unbounded, the bandwidth objective pushes ``b`` to 0.01-0.02 and the integral corner
ki/kp to 0.07-0.16 rad/s: a near-proportional loop that removes a steady error only
over tens of seconds)."""

CUSHION = (0.5, 2.0)
"""Design cushion above the requirement: (gain margin [dB], phase margin [deg]), so that
the stored gains meet the requirement also through a second numerical path."""


def shaped_gains(g: PIDGains, a: float, b: float) -> PIDGains:
    """The PID ``a C(s/b)`` of a stored PID ``C`` (gain factor a, frequency factor b).

    Parameters
    ----------
    g : PIDGains
        Stored gains (kp [A/m or V/m], ki [A/(m s) or V/(m s)], kd [A s/m or V s/m],
        omega_d [rad/s]).
    a : float
        Gain factor [-].
    b : float
        Frequency factor [-].

    Returns
    -------
    PIDGains
        ``kp a, ki a b, kd a / b, omega_d b``.
    """
    return PIDGains(g.kp * a, g.ki * a * b, g.kd * a / b, g.omega_d * b, g.actuator)


@dataclasses.dataclass(frozen=True, eq=False)
class SoloDesign:
    """One survivor's solo gains (result of :func:`design_solo_gains`).

    Attributes
    ----------
    loop : str
        ``"sha"`` (EMA free-wheeling) or ``"ema"`` (SHA in damping mode).
    gains : PIDGains
        Solo gains (units of :class:`PIDGains`).
    a, b : float
        Gain and frequency factors [-] applied to ``base``.
    base : PIDGains
        The stored gains the design starts from.
    margins : LoopMargins
        Margins of the solo loop (full grid, :func:`loop_margins`).
    before : LoopMargins
        Margins of the same loop with the stored gains.
    n_feasible : int
        Grid candidates that met the requirement plus cushion.
    """

    loop: str
    gains: PIDGains
    a: float
    b: float
    base: PIDGains
    margins: LoopMargins
    before: LoopMargins
    n_feasible: int


def _candidate(pfun, Ap, bp, cx, g: PIDGains, need_gm, need_pm):
    Ak, Bk, Ck, Dk = pid_matrices(g.kp, g.ki, g.kd, g.omega_d)
    n = Ap.shape[0]
    A = np.zeros((n + 2, n + 2))  # e = -x, u = C z + D e
    A[:n, :n] = Ap - float(Dk[0, 0]) * np.outer(bp, cx)
    A[:n, n:] = np.outer(bp, Ck[0])
    A[n:, :n] = -np.outer(Bk[:, 0], cx)
    A[n:, n:] = Ak
    if not is_stable(np.linalg.eigvals(A)):
        return None
    m = margins_from_response(lambda w: g.freqresp(w) * pfun(w), quick=True)
    if m.gain_margin_db >= need_gm and m.phase_margin_deg >= need_pm \
            and np.isfinite(m.gain_crossover_rad_s):
        return m.gain_crossover_rad_s
    return None


def design_solo_gains(loop: str, plant: Plant | None = None, base: GainSet = DEFAULT_GAINS,
                      requirements: Requirements = DEFAULT_REQUIREMENTS,
                      cushion: tuple = CUSHION, bypass_damping: float | None = None
                      ) -> SoloDesign:
    """Solo gains of one survivor by the grid search of the module docstring.

    Parameters
    ----------
    loop : {"sha", "ema"}
        The survivor (the other lane passive: EMA free-wheeling / SHA in damping mode).
    plant : Plant, optional
        Default ``Plant()`` (Table 5).
    base : GainSet
        Stored gains whose shape is kept (default the package's).
    requirements : Requirements
        Gain margin [dB] and phase margin [deg] to meet.
    cushion : tuple of float
        Extra (gain margin [dB], phase margin [deg]) asked of the design.
    bypass_damping : float, optional
        Damping c_b of the SHA's damping mode [N s/m] (survivor ``"ema"``).

    Returns
    -------
    SoloDesign

    Raises
    ------
    RuntimeError
        If no grid point meets the requirement.
    """
    from ..plant.degraded import SHA_BYPASS_DAMPING
    plant = Plant() if plant is None else plant
    c_b = SHA_BYPASS_DAMPING if bypass_damping is None else bypass_damping
    sm, em = PASSIVE[loop]
    P = plant.degraded_linear(sm, em, bypass_damping=c_b)
    u, x = ("u_sv", "x_s") if loop == "sha" else ("u_m", "x_m")
    pfun = response_function(P, u, x)
    Ap = np.asarray(P.A, dtype=float)
    bp = np.asarray(P.B, dtype=float)[:, list(P.input_labels).index(u)]
    cx = np.asarray(P.C, dtype=float)[list(P.output_labels).index(x)]
    g0 = getattr(base, loop)
    need_gm = requirements.gain_margin_db + cushion[0]
    need_pm = requirements.phase_margin_deg + cushion[1]

    def search(a_grid, b_grid):
        best, n = None, 0
        for a in a_grid:
            for b in b_grid:
                wc = _candidate(pfun, Ap, bp, cx, shaped_gains(g0, a, b), need_gm, need_pm)
                if wc is not None:
                    n += 1
                    if best is None or wc > best[0]:
                        best = (wc, float(a), float(b))
        return best, n

    best, n = search(A_GRID, B_GRID)
    if best is None:
        raise RuntimeError(f"no solo gains for {loop} on the grid meet GM >= {need_gm} dB, "
                           f"PM >= {need_pm} deg")
    da = (A_GRID[1] / A_GRID[0]) ** np.linspace(-1, 1, 11)
    db = (B_GRID[1] / B_GRID[0]) ** np.linspace(-1, 1, 11)
    fine, n2 = search(np.clip(best[1] * da, A_GRID[0], A_GRID[-1]),
                      np.unique(np.clip(best[2] * db, B_GRID[0], B_GRID[-1])))
    best = fine if fine is not None and fine[0] >= best[0] else best
    g = shaped_gains(g0, best[1], best[2])
    gs = dataclasses.replace(base, **{loop: g})  # type: ignore[arg-type]  # loop: sha/ema
    kw: dict[str, Any] = {"bypass_damping": c_b}
    return SoloDesign(loop=loop, gains=g, a=best[1], b=best[2], base=g0,
                      margins=loop_margins(plant, gs, loop, "passive", **kw),
                      before=loop_margins(plant, base, loop, "passive", **kw),
                      n_feasible=n + n2)


def write_solo_gains(path: str | Path | None = None, base: GainSet = DEFAULT_GAINS,
                     requirements: Requirements = DEFAULT_REQUIREMENTS) -> dict:
    """Design both survivors' solo gains and write them as a gain file with its derivation.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        Output TOML (default :func:`solo_path`).
    base : GainSet
        Stored gains whose shape is kept.
    requirements : Requirements
        Gain margin [dB] and phase margin [deg] to meet (plus :data:`CUSHION`).

    Returns
    -------
    dict
        What was written: ``sha``, ``ema`` (gains), ``name``, ``source``, ``tuning``
        (per loop: case, a, b, margins before and after).
    """
    path = solo_path() if path is None else Path(path)
    data: dict[str, Any] = {"name": "solo", "source": "hasctl.analysis.solo.write_solo_gains"}
    meta = {"command": "python -c 'from hasctl.analysis.solo import write_solo_gains; "
                       "write_solo_gains()'",
            "method": "C_ab(s) = a C(s/b) of the stored gains; grid a in 1e-2..1e1 (31), "
                      "b in 1e-1..1e1 (21), refined 11 x 11 around the best within those "
                      "bounds; keep stable loops with GM >= req + 0.5 dB, PM >= req + 2 deg; "
                      "maximise w_gc",
            "base": base.name, "requirement_gm_db": requirements.gain_margin_db,
            "requirement_pm_deg": requirements.phase_margin_deg,
            "cushion_gm_db": CUSHION[0], "cushion_pm_deg": CUSHION[1]}
    for loop in ("sha", "ema"):
        d = design_solo_gains(loop, base=base, requirements=requirements)
        data[loop] = d.gains.to_dict()

        def brief(m):
            return {"gain_margin_db": float(m.gain_margin_db),
                    "phase_margin_deg": float(m.phase_margin_deg),
                    "gain_crossover_rad_s": float(m.gain_crossover_rad_s),
                    "sensitivity_peak": float(m.sensitivity_peak)}
        meta[loop] = {"case": loop_label(loop, "passive"), "a": d.a, "b": d.b,
                      "n_feasible": d.n_feasible, "stored_gains": brief(d.before),
                      "solo_gains": brief(d.margins)}
    data["tuning"] = meta
    header = ("Solo gains of each survivor with the other lane passive (hasctl.analysis.solo):\n"
              "[sha] for the SHA with the EMA free-wheeling, [ema] for the EMA with the SHA\n"
              "in damping mode. Units: hasctl.controllers.gains. Regenerate with the command\n"
              "in [tuning].")
    atomic_write_text(path, dumps(data, header))
    return data
