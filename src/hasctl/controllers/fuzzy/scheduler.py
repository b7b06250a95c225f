"""Fuzzy gain schedulers of the position and force controllers (paper Tables 1-4, Eq. 20-22).

A :class:`FuzzyScheduler` is frozen data: the input partitions, the 5x5 rule
table and one output partition per scheduled gain. Inference is Mamdani (min
AND, min implication, max aggregation, exact centroid) in the compiled
functions :func:`infer` and :func:`limit` (from :mod:`.core`), which
the simulation loop calls directly::

    (e_lo, e_hi), (de_lo, de_hi) = POSITION.limits()
    e_mf, de_mf, rules, out_mf = POSITION.core_args("Kp")
    # inside numba code:
    e, lim_e = limit(e_raw, e_lo, e_hi)
    de, lim_de = limit(de_raw, de_lo, de_hi)
    kp_prime = infer(e, de, e_mf, de_mf, rules, out_mf)

Outputs that share one output set (K'_p, K'_i, K'_d; the five standard force
gains) give identical K': :meth:`FuzzyScheduler.output_groups` lists the groups so
that a loop infers once per group; :meth:`FuzzyScheduler.stacked_outputs` packs
output sets as one (n, 5, 3) array whose ``[k]`` views ``infer`` accepts.

The Python-level methods (:meth:`FuzzyScheduler.evaluate`,
:meth:`~FuzzyScheduler.firing`, :meth:`~FuzzyScheduler.surface`) are
vectorised conveniences on top of the same core; none holds state.

Inputs are in the tables' own universe units (the paper's input scaling gains
are the caller's business). The inputs are limited to the span between the
outermost peaks, where the input memberships sum to one and the rule base is
complete; every limited input is counted (see ``docs/assumptions.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from ...errors import ParameterError, shorten
from . import tables as _t
from .core import infer, infer_array, limit, tri
from .results import ControlSurface, Evaluation, FiredRule, Firing

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike

__all__ = [
    "FuzzyScheduler", "POSITION", "FORCE", "SCHEDULERS", "infer", "limit", "tri",
    "Evaluation", "FiredRule", "Firing", "ControlSurface",
]


def _mf_array(name, value, n):
    arr = np.array(value, dtype=np.float64, order="C")
    if arr.shape != (n, 3):
        raise ParameterError(f"{name} has shape {arr.shape}; expected ({n}, 3) rows (a, b, c)")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} = {arr.tolist()} contains non-finite values; "
                             "allowed finite (a, b, c) with a < b < c")
    bad = np.nonzero(~((arr[:, 0] < arr[:, 1]) & (arr[:, 1] < arr[:, 2])))[0]
    if bad.size:
        k = int(bad[0])
        raise ParameterError(f"{name}[{k}] = {tuple(arr[k])} is not a triangle; "
                             "allowed (a, b, c) with a < b < c (paper Eq. 22)")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class FuzzyScheduler:
    """One 5x5 Mamdani gain scheduler (paper Tables 1-4, Eq. 22).

    Parameters
    ----------
    name : str
        ``"position"`` or ``"force"`` for the paper's two.
    e_name, de_name : str
        Names of the inputs (e.g. ``"e_p"``, ``"de_p"``).
    e_mf, de_mf : array_like, shape (5, 3)
        Input sets ``(a, b, c)`` [universe units] for NB, NS, ZE, PS, PB.
    rules : array_like of int, shape (5, 5)
        ``rules[i_de, j_e]`` = output label index (0 = S .. 4 = B).
    outputs : mapping of str to array_like, shape (5, 3)
        Output sets ``(a, b, c)`` [-] for S .. B, one entry per scheduled gain.
    universe : ((float, float), (float, float))
        Display range ``((e_lo, e_hi), (de_lo, de_hi))`` of control-surface
        grids [universe units].
    output_sources : mapping of str to str
        Where each output's sets come from (documentation).
    """

    name: str
    e_name: str
    de_name: str
    e_mf: np.ndarray
    de_mf: np.ndarray
    rules: np.ndarray
    outputs: dict
    universe: tuple
    output_sources: dict = field(default_factory=dict)
    input_labels: tuple = _t.INPUT_LABELS
    output_labels: tuple = _t.OUTPUT_LABELS

    def __post_init__(self):
        n_in, n_out = len(self.input_labels), len(self.output_labels)
        if n_in != 5 or n_out != 5:
            raise ParameterError(f"scheduler {shorten(self.name)} has {n_in} input and {n_out} "
                                 "output "
                                 "labels; the compiled core supports exactly 5 of each")
        set_ = object.__setattr__
        set_(self, "e_mf", _mf_array(f"{self.name}.e_mf", self.e_mf, n_in))
        set_(self, "de_mf", _mf_array(f"{self.name}.de_mf", self.de_mf, n_in))
        rules = np.array(self.rules, dtype=np.int64, order="C")
        if rules.shape != (n_in, n_in) or rules.min() < 0 or rules.max() >= n_out:
            raise ParameterError(f"{self.name}.rules must be a ({n_in}, {n_in}) table of "
                                 f"output label indices 0..{n_out - 1}; got {rules.tolist()}")
        rules.setflags(write=False)
        set_(self, "rules", rules)
        if not self.outputs:
            raise ParameterError(f"scheduler {shorten(self.name)} has no outputs")
        set_(self, "outputs", MappingProxyType(
            {k: _mf_array(f"{self.name}.outputs[{shorten(k)}]", v, n_out)
             for k, v in self.outputs.items()}))
        set_(self, "output_sources", MappingProxyType(dict(self.output_sources)))
        (a, b), (c, d) = self.universe
        set_(self, "universe", ((float(a), float(b)), (float(c), float(d))))

    @property
    def output_names(self) -> tuple:
        """Names of the scheduled outputs, e.g. ``("Kp", "Ki", "Kd")``."""
        return tuple(self.outputs)

    def limits(self) -> tuple:
        """Complete range of the rule base: the span between the outermost peaks.

        Returns
        -------
        ((e_lo, e_hi), (de_lo, de_hi)) : tuple of float
            Inside this range the input memberships sum to one (Ruspini
            partition) and at most two sets per input fire [universe units].

        Notes
        -----
        Peaks b_r of the outermost sets NB, PB of Table 2 (position) or Table 4
        (force), paper Eq. 22.
        """
        return ((float(self.e_mf[0, 1]), float(self.e_mf[-1, 1])),
                (float(self.de_mf[0, 1]), float(self.de_mf[-1, 1])))

    def out_mf(self, output: str) -> np.ndarray:
        """Output sets of one scheduled gain, shape (5, 3) ``(a, b, c)`` [-] for S .. B.

        Notes
        -----
        Table 2 (K'_p, K'_i, K'_d) or Table 4 (force gains; K'_pm separate), Eq. 22.
        """
        try:
            return self.outputs[output]
        except KeyError:
            raise ParameterError(
                f"output {shorten(output)} is not an output of the {self.name} scheduler; "
                f"allowed {', '.join(self.outputs)}") from None

    def core_args(self, output: str) -> tuple:
        """The arrays :func:`infer` takes for one output: ``(e_mf, de_mf, rules, out_mf)``.

        Parameters
        ----------
        output : str
            Output name, e.g. ``"Kp"``.

        Returns
        -------
        tuple of ndarray
            float64 (5, 3), float64 (5, 3), int64 (5, 5), float64 (5, 3); read-only.
            Input sets in universe units, output sets in [-] (Tables 1-4, Eq. 22).
        """
        return self.e_mf, self.de_mf, self.rules, self.out_mf(output)

    def output_groups(self) -> tuple:
        """Outputs that share one output set, so that a loop can infer once per group.

        Returns
        -------
        tuple of (tuple of str, ndarray)
            ``((names, out_mf), ...)`` in first-appearance order; e.g. position:
            ``((("Kp", "Ki", "Kd"), table2_out),)``; force: the five standard-set
            gains, then ``(("Kpm",), kpm_out)``.
        """
        groups: list = []
        for name, mf in self.outputs.items():
            for names, gmf in groups:
                if np.array_equal(gmf, mf):
                    names.append(name)
                    break
            else:
                groups.append(([name], mf))
        return tuple((tuple(n), m) for n, m in groups)

    def stacked_outputs(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Output sets of several outputs as one float64 C-contiguous (n, 5, 3) array.

        ``stack[k]`` is a C-contiguous (5, 3) view that :func:`infer` accepts as
        ``out_mf`` (handy inside numba code).

        Parameters
        ----------
        names : sequence of str, optional
            Output names in the wanted order (default :attr:`output_names`).
        """
        names = self.output_names if names is None else tuple(names)
        stack = np.ascontiguousarray(np.stack([self.out_mf(n) for n in names]))
        stack.setflags(write=False)
        return stack

    # --- Python-level, vectorised API ------------------------------------------------

    def _check_inputs(self, e, de):
        try:
            e_arr, de_arr = np.broadcast_arrays(np.asarray(e, dtype=np.float64),
                                                np.asarray(de, dtype=np.float64))
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{self.e_name}, {self.de_name}: inputs must be real "
                                 f"numbers or broadcastable arrays ({exc})") from None
        for name, arr in ((self.e_name, e_arr), (self.de_name, de_arr)):
            bad = ~np.isfinite(arr)
            if bad.any():
                (lo, hi) = self.limits()[0 if name == self.e_name else 1]
                raise ParameterError(
                    f"{name} = {arr[bad].flat[0]} is not finite ({int(bad.sum())} such values); "
                    f"allowed finite numbers in universe units (values outside [{lo:g}, {hi:g}] "
                    "are limited and counted)")
        return e_arr, de_arr

    def evaluate(self, e: float | ArrayLike, de: float | ArrayLike, output: str = "Kp",
                 limit: bool = True) -> Evaluation:
        """Crisp scheduler output for arrays of inputs (broadcasting), no hidden state.

        Parameters
        ----------
        e : float or array_like
            Error input [universe units, before any scaling gain: Table 2/4].
        de : float or array_like
            Change-of-error input [universe units]; broadcast against ``e``.
        output : str
            Scheduled gain, e.g. ``"Kp"`` (position) or ``"Kpm"`` (force).
        limit : bool
            Limit the inputs to :meth:`limits` first (default). With False the
            raw Mamdani inference is evaluated; where no rule fires it is NaN.

        Returns
        -------
        Evaluation
            ``(values, n_limited_e, n_limited_de)``: the outputs K' [-] (shape of
            the broadcast inputs; a float for scalar inputs) and how many ``e`` /
            ``de`` values were outside the complete range.

        Notes
        -----
        Mamdani inference (min, min, max, centroid) on Tables 1-4, Eq. 22.
        """
        e_arr, de_arr = self._check_inputs(e, de)
        e_mf, de_mf, rules, out_mf = self.core_args(output)
        (e_lo, e_hi), (de_lo, de_hi) = self.limits()
        shape = e_arr.shape
        ef = np.ascontiguousarray(e_arr.ravel())
        df = np.ascontiguousarray(de_arr.ravel())
        out = np.empty(ef.size)
        n_e, n_de = infer_array(ef, df, e_mf, de_mf, rules, out_mf, e_lo, e_hi, de_lo, de_hi,
                                bool(limit), out)
        values = float(out[0]) if shape == () else out.reshape(shape)
        return Evaluation(values, int(n_e), int(n_de))

    def memberships(self, e: float, de: float) -> tuple:
        """Membership degrees of one input pair (paper Eq. 22), no limiting.

        Parameters
        ----------
        e, de : float
            Inputs [universe units, Table 2/4].

        Returns
        -------
        (dict, dict)
            ``{label: mu}`` for ``e`` and for ``de``, labels NB .. PB.
        """
        mu_e = {lab: float(tri(e, *self.e_mf[k])) for k, lab in enumerate(self.input_labels)}
        mu_de = {lab: float(tri(de, *self.de_mf[k])) for k, lab in enumerate(self.input_labels)}
        return mu_e, mu_de

    def firing(self, e: float, de: float, limit: bool = True) -> Firing:
        """Which rules fire for one input pair, with what strength, and the outputs.

        Parameters
        ----------
        e, de : float
            Inputs [universe units, Table 2/4].
        limit : bool
            Limit the inputs to :meth:`limits` first (default).

        Returns
        -------
        Firing
            Fired rules sorted by strength (strongest first), memberships,
            aggregated strength per output label and every output's value.
        """
        e_arr, de_arr = self._check_inputs(e, de)
        if e_arr.shape != ():
            raise ParameterError(f"firing() takes one ({self.e_name}, {self.de_name}) pair; "
                                 f"got arrays of shape {e_arr.shape}")
        e_raw, de_raw = float(e_arr), float(de_arr)
        (e_lo, e_hi), (de_lo, de_hi) = self.limits()
        e_used, lim_e = _limit_py(e_raw, e_lo, e_hi)
        de_used, lim_de = _limit_py(de_raw, de_lo, de_hi)
        if not limit:
            e_used, de_used = e_raw, de_raw
        mu_e, mu_de = self.memberships(e_used, de_used)
        fired = []
        for i, lab_de in enumerate(self.input_labels):
            for j, lab_e in enumerate(self.input_labels):
                s = min(mu_de[lab_de], mu_e[lab_e])
                if s > 0.0:
                    fired.append(FiredRule(lab_e, lab_de,
                                           self.output_labels[self.rules[i, j]], s))
        fired.sort(key=lambda r: -r.strength)
        agg = dict.fromkeys(self.output_labels, 0.0)
        for r in fired:
            agg[r.consequent] = max(agg[r.consequent], r.strength)
        outputs = {name: float(infer(e_used, de_used, *self.core_args(name)))
                   for name in self.outputs}
        return Firing(self.name, self.e_name, self.de_name, e_raw, de_raw, e_used, de_used,
                      lim_e, lim_de, mu_e, mu_de, tuple(fired), agg, outputs)

    def surface(self, n: int = 41, e_range: tuple[float, float] | None = None,
                de_range: tuple[float, float] | None = None, limit: bool = True) -> ControlSurface:
        """Control surface of every output on an ``n`` x ``n`` grid.

        Parameters
        ----------
        n : int
            Grid points per input, >= 2.
        e_range, de_range : (float, float), optional
            Grid ranges [universe units]; default :attr:`universe`.
        limit : bool
            Limit the inputs to :meth:`limits` (default; counted in the result).

        Returns
        -------
        ControlSurface
            ``values[name][i_de, j_e]`` = output at ``(e[j_e], de[i_de])``.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise ParameterError(f"grid size n = {shorten(n)} is invalid; allowed an integer >= 2")
        ranges = []
        for name, rng, default in ((self.e_name, e_range, self.universe[0]),
                                   (self.de_name, de_range, self.universe[1])):
            lo, hi = default if rng is None else rng
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterError(f"{name} grid range = ({lo}, {hi}) is invalid; allowed "
                                     "finite (lo, hi) with lo < hi [universe units]")
            ranges.append(np.linspace(float(lo), float(hi), int(n)))
        e_ax, de_ax = ranges
        E, DE = np.meshgrid(e_ax, de_ax)
        values = {}
        for name in self.outputs:
            ev = self.evaluate(E, DE, name, limit=limit)
            values[name] = ev.values
        (e_lo, e_hi), (de_lo, de_hi) = self.limits()
        lim_e = (E < e_lo) | (E > e_hi)
        lim_de = (DE < de_lo) | (DE > de_hi)
        return ControlSurface(self.name, self.e_name, self.de_name, e_ax, de_ax, values,
                              self.limits(), bool(limit), int(lim_e.sum()), int(lim_de.sum()),
                              int((lim_e | lim_de).sum()), dict(self.output_sources))


def _limit_py(x, lo, hi):
    return (lo, True) if x < lo else (hi, True) if x > hi else (x, False)


def _rules_from(table):
    index = {lab: k for k, lab in enumerate(_t.OUTPUT_LABELS)}
    return [[index[lab] for lab in row] for row in table]


#: Position scheduler (Tables 1, 2): inputs e_p, de_p; one output set for K'_p, K'_i, K'_d.
POSITION = FuzzyScheduler(
    name="position", e_name="e_p", de_name="de_p",
    e_mf=np.array(_t.TABLE2_E), de_mf=np.array(_t.TABLE2_DE), rules=_rules_from(_t.TABLE1_RULES),
    outputs={"Kp": _t.TABLE2_OUT, "Ki": _t.TABLE2_OUT, "Kd": _t.TABLE2_OUT},
    universe=((-15.0, 15.0), (-75.0, 75.0)),
    output_sources={k: "Table 2, K'_p/K'_i/K'_d set" for k in ("Kp", "Ki", "Kd")},
)

#: Force scheduler (Tables 3, 4): inputs e_f, de_f; K'_pm has Table 4's separate set.
FORCE = FuzzyScheduler(
    name="force", e_name="e_f", de_name="de_f",
    e_mf=np.array(_t.TABLE4_E), de_mf=np.array(_t.TABLE4_DE), rules=_rules_from(_t.TABLE3_RULES),
    outputs={"Kph": _t.TABLE4_OUT, "Kih": _t.TABLE4_OUT, "Kdh": _t.TABLE4_OUT,
             "Kpm": _t.TABLE4_KPM, "Kim": _t.TABLE4_OUT, "Kdm": _t.TABLE4_OUT},
    universe=((-15.0, 15.0), (-12.0, 12.0)),
    output_sources={**{k: "Table 4, standard output set" for k in ("Kph", "Kih", "Kdh",
                                                                     "Kim", "Kdm")},
                    "Kpm": "Table 4, separate K'_pm set"},
)

#: The paper's schedulers by name.
SCHEDULERS = MappingProxyType({"position": POSITION, "force": FORCE})
