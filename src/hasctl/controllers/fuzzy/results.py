"""Result objects of the fuzzy schedulers: evaluations, rule firing, control surfaces.

Data plus ``.to_dict()`` (JSON-ready) and, for surfaces, ``.plot()`` (matplotlib
is imported lazily inside it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

    import control

__all__ = ["Evaluation", "FiredRule", "Firing", "ControlSurface"]


class Evaluation(NamedTuple):
    """Output of :meth:`FuzzyScheduler.evaluate`.

    Attributes
    ----------
    values : float or ndarray
        Crisp outputs K' [-].
    n_limited_e, n_limited_de : int
        Number of ``e`` / ``de`` inputs outside the complete range (limited when
        ``limit=True``).
    """

    values: object
    n_limited_e: int
    n_limited_de: int


class FiredRule(NamedTuple):
    """One fired rule: ``IF e is e_label AND de is de_label THEN K' is consequent``.

    ``strength`` is the rule's firing strength (min of the two memberships) [-].
    """

    e_label: str
    de_label: str
    consequent: str
    strength: float


@dataclass(frozen=True)
class Firing:
    """Rule firing of one scheduler for one input pair (see :meth:`FuzzyScheduler.firing`).

    Attributes
    ----------
    scheduler, e_name, de_name : str
        Scheduler and input names.
    e_raw, de_raw : float
        Inputs as given [universe units].
    e, de : float
        Inputs used (after limiting, if requested) [universe units].
    e_limited, de_limited : bool
        Whether the inputs were outside the complete range.
    e_membership, de_membership : dict
        ``{label: mu}`` of the inputs used.
    rules : tuple of FiredRule
        Fired rules, strongest first.
    aggregated : dict
        ``{output label: strength}`` after max aggregation.
    outputs : dict
        ``{output name: K'}`` [-].
    """

    scheduler: str
    e_name: str
    de_name: str
    e_raw: float
    de_raw: float
    e: float
    de: float
    e_limited: bool
    de_limited: bool
    e_membership: dict
    de_membership: dict
    rules: tuple
    aggregated: dict
    outputs: dict

    def to_dict(self) -> dict:
        """JSON-ready ``dict`` of the firing."""
        return {
            "scheduler": self.scheduler,
            "inputs": {self.e_name: {"given": self.e_raw, "used": self.e,
                                     "limited": self.e_limited},
                       self.de_name: {"given": self.de_raw, "used": self.de,
                                      "limited": self.de_limited}},
            "memberships": {self.e_name: dict(self.e_membership),
                            self.de_name: dict(self.de_membership)},
            "rules": [r._asdict() for r in self.rules],
            "aggregated": dict(self.aggregated),
            "outputs": dict(self.outputs),
        }

    def format(self) -> str:
        """Human-readable text: inputs, memberships, fired rules, outputs."""
        lines = [f"{self.scheduler} scheduler"]
        for name, raw, used, lim in ((self.e_name, self.e_raw, self.e, self.e_limited),
                                     (self.de_name, self.de_raw, self.de, self.de_limited)):
            note = f" (limited from {raw:g})" if lim else ""
            lines.append(f"  {name} = {used:g}{note}")
        for name, mu in ((self.e_name, self.e_membership), (self.de_name, self.de_membership)):
            nz = ", ".join(f"{k} {v:.4g}" for k, v in mu.items() if v > 0) or "none"
            lines.append(f"  memberships of {name}: {nz}")
        lines.append(f"  fired rules ({len(self.rules)}), strongest first:")
        for r in self.rules:
            lines.append(f"    IF {self.e_name} is {r.e_label:<2} AND {self.de_name} is "
                         f"{r.de_label:<2} THEN {r.consequent:<2}  strength {r.strength:.4f}")
        lines.append("  outputs: " + ", ".join(f"{k}' = {v:.6f}" for k, v in self.outputs.items()))
        return "\n".join(lines)


def _nested(a):
    return [[None if not np.isfinite(x) else float(x) for x in row] for row in np.asarray(a)]


@dataclass(frozen=True, eq=False)
class ControlSurface:
    """Control surfaces of one scheduler (see :meth:`FuzzyScheduler.surface`).

    Attributes
    ----------
    scheduler, e_name, de_name : str
        Scheduler and input names.
    e, de : ndarray
        Grid axes [universe units, Table 2/4, before any scaling gain].
    values : dict of ndarray
        ``values[name][i_de, j_e]`` = K' [-] at ``(e[j_e], de[i_de])``.
    limits : ((float, float), (float, float))
        Complete range of the rule base the inputs were limited to.
    limited : bool
        Whether the inputs were limited.
    n_limited_e, n_limited_de, n_limited_points : int
        Grid points whose ``e`` / ``de`` / either input lay outside the limits.
    output_sources : dict
        Which table's output set serves each output.
    """

    scheduler: str
    e_name: str
    de_name: str
    e: np.ndarray
    de: np.ndarray
    values: dict
    limits: tuple
    limited: bool
    n_limited_e: int
    n_limited_de: int
    n_limited_points: int
    output_sources: dict

    def to_dict(self) -> dict:
        """JSON-ready ``dict``: ``e``, ``de``, one 2-D list per output (rows = de)."""
        d: dict[str, Any] = {"scheduler": self.scheduler, "e_name": self.e_name,
                             "de_name": self.de_name,
             "units": "table universe units (Tables 2/4), before any input scaling gain",
             "layout": "output[i][j] is the value at de[i], e[j]",
             "e": [float(x) for x in self.e], "de": [float(x) for x in self.de]}
        for name, v in self.values.items():
            d[name] = _nested(v)
        (e_lo, e_hi), (de_lo, de_hi) = self.limits
        d["limits"] = {self.e_name: [e_lo, e_hi], self.de_name: [de_lo, de_hi]}
        d["limited"] = self.limited
        d["n_points"] = int(self.e.size * self.de.size)
        d["n_limited_e"] = self.n_limited_e
        d["n_limited_de"] = self.n_limited_de
        d["n_limited_points"] = self.n_limited_points
        # NaN (no rule fired; only without limiting) is written as null and counted
        d["n_non_finite"] = int(sum(int((~np.isfinite(v)).sum()) for v in self.values.values()))
        d["output_sources"] = dict(self.output_sources)
        return d

    def format(self, digits: int = 3) -> str:
        """Text tables, one per output (rows = de, columns = e)."""
        w = digits + 4
        lines = []
        for name, v in self.values.items():
            lines.append(f"{self.scheduler}: {name}' (rows {self.de_name}, columns {self.e_name})")
            corner = f"{self.de_name} / {self.e_name}"
            lines.append(f"{corner:>10} "
                         + " ".join(f"{x:>{w}.4g}" for x in self.e))
            for i, de in enumerate(self.de):
                lines.append(f"{de:>10.4g} " + " ".join(f"{x:>{w}.{digits}f}" for x in v[i]))
            lines.append("")
        (e_lo, e_hi), (de_lo, de_hi) = self.limits
        lines.append(f"inputs limited to {self.e_name} in [{e_lo:g}, {e_hi:g}], {self.de_name} "
                     f"in [{de_lo:g}, {de_hi:g}]: {self.n_limited_points} of "
                     f"{self.e.size * self.de.size} grid points")
        return "\n".join(lines)

    def plot(self, outputs: Sequence[str] | None = None,
             kind: str = "contour") -> control.ControlPlot:
        """Plot the control surfaces.

        Parameters
        ----------
        outputs : sequence of str, optional
            Outputs to plot (default: all).
        kind : {"contour", "3d"}
            Filled contours or 3-D surfaces.

        Returns
        -------
        control.ControlPlot
            ``.figure`` is the matplotlib Figure, ``.axes`` its panels (python-control's
            convention, like :meth:`SimulationResult.plot`).
        """
        from matplotlib.figure import Figure

        from ..._plotting import control_plot

        names = list(self.values) if outputs is None else list(outputs)
        if kind not in ("contour", "3d"):
            raise ValueError(f"kind = {kind!r}; allowed 'contour' or '3d'")
        ncol = min(3, len(names))
        nrow = -(-len(names) // ncol)
        fig = Figure(figsize=(4.2 * ncol, 3.6 * nrow), layout="constrained")
        E, DE = np.meshgrid(self.e, self.de)
        for k, name in enumerate(names):
            if kind == "3d":
                ax = fig.add_subplot(nrow, ncol, k + 1, projection="3d")
                ax.plot_surface(E, DE, self.values[name], cmap="viridis")
                ax.set_zlabel(f"{name}'")
            else:
                ax = fig.add_subplot(nrow, ncol, k + 1)
                cs = ax.contourf(E, DE, self.values[name], levels=20, cmap="viridis")
                fig.colorbar(cs, ax=ax, label=f"{name}' [-]")
            ax.set_xlabel(f"{self.e_name} [-] (table units)")
            ax.set_ylabel(f"{self.de_name} [-] (table units)")
            ax.set_title(f"{self.scheduler}: {name}'")
        return control_plot(fig, [a for a in fig.axes if a.get_label() != "<colorbar>"])
