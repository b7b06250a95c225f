"""Parameter uncertainty as data: one distribution per plant parameter, read from TOML.

An uncertainty file names, per parameter (the names of ``--params``: ``[sha.bulk_modulus]``
is the field ``bulk_modulus`` of section ``sha``), a distribution and its numbers in the
parameter's SI unit::

    [sha.bulk_modulus]
    distribution = "normal"   # normal (optionally truncated), uniform, lognormal, fixed
    unit = "Pa"               # required: must be the parameter's unit (a check, not a
                              # conversion: every number is in that unit)
    mean = 8e8                # default: the nominal (Table 5) value
    std = 8e7                 # > 0
    low = 5.6e8               # optional truncation; must keep the mean inside
    high = 1.04e9
    reason = "entrained air and oil temperature"   # optional text

    [ema.resistance]
    distribution = "lognormal"
    unit = "ohm"
    median = 0.54             # default: the nominal value; > 0
    sigma = 0.1               # standard deviation of ln(x) [-], > 0

    [sha.damping]
    distribution = "uniform"
    unit = "N*s/m"
    low = 5e3
    high = 2e4                # low < high

    [surface.radius]
    distribution = "fixed"
    unit = "m"
    value = 0.1

Each distribution's support must lie inside the parameter's allowed range (a normal on a
positive quantity needs ``low >= 0``; an efficiency's ``high <= 1``), so that no sample is
clipped or refused later. Every draw goes through the inverse distribution function of one
uniform number ``u`` in (0, 1) (:meth:`Distribution.ppf`): the Monte Carlo study draws the
``u`` from ``numpy.random.SeedSequence(study_seed, spawn_key=(k,))`` (:func:`run_uniforms`),
the Sobol' study takes them from SALib's sample of the unit cube; both are the same code.
The packaged default is :data:`DEFAULT_UNCERTAINTY_PATH` (docs/montecarlo.md gives the
reason for each tolerance).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._toml import read_toml
from ..errors import ParameterError, check_real, check_text, shorten, suggest, with_source
from ..parameters import _SECTIONS, TABLE5, HASParameters, parameter_keyword, split_parameter_path

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Distribution", "Uncertainty", "DISTRIBUTIONS", "load_uncertainty",
           "uncertainty_from_dict", "default_uncertainty", "DEFAULT_UNCERTAINTY_PATH",
           "run_uniforms", "run_seed_sequence", "parameter_names"]

DISTRIBUTIONS = ("normal", "uniform", "lognormal", "fixed")
"""The distribution kinds of an uncertainty file."""

_KEYS = {"normal": ("mean", "std", "low", "high"), "uniform": ("low", "high"),
         "lognormal": ("median", "sigma"), "fixed": ("value",)}
_COMMON = ("distribution", "unit", "reason")

DEFAULT_UNCERTAINTY_PATH = Path(__file__).resolve().parent.parent / "data" / \
    "uncertainty_default.toml"
"""The packaged default tolerances (``hasctl/data/uncertainty_default.toml``)."""

_U_OFFSET = 2.0 ** -54
_U_SCALE = 1.0 - 2.0 ** -53


def parameter_names() -> list[str]:
    """Every parameter an uncertainty file may name, ``section.field`` [-].

    Returns
    -------
    list of str
        E.g. ``"sha.bulk_modulus"`` (unit [Pa]).
    """
    return [f"{s}.{f.name}" for s, cls in _SECTIONS.items() for f in dataclasses.fields(cls)]


def _field(name: str):
    sec, fname = split_parameter_path(name)
    cls = _SECTIONS[sec]
    return {f.name: f for f in dataclasses.fields(cls)}[fname]


def _allowed(rule):
    """(low, high, low_open, high_open) of a parameter's validation rule."""
    return {"positive": (0.0, None, True, False), "nonneg": (0.0, None, False, False),
            "efficiency": (0.0, 1.0, True, False)}[rule]


@dataclass(frozen=True)
class Distribution:
    """The distribution of one parameter (module docstring).

    Attributes
    ----------
    name : str
        ``section.field``, e.g. ``"sha.bulk_modulus"``.
    kind : str
        ``"normal"``, ``"uniform"``, ``"lognormal"`` or ``"fixed"``.
    unit : str
        The parameter's SI unit (e.g. ``"Pa"``); every number below is in it.
    mean, std : float
        Normal: mean and standard deviation of the parent (untruncated) normal [unit].
    low, high : float
        Normal: truncation bounds (``-inf``/``inf``: none); uniform: the bounds [unit].
    median, sigma : float
        Lognormal: median [unit] and standard deviation of ``ln x`` [-].
    value : float
        Fixed: the value [unit].
    reason : str
        Why this tolerance (documentation).
    """

    name: str
    kind: str
    unit: str
    mean: float = math.nan
    std: float = math.nan
    low: float = -math.inf
    high: float = math.inf
    median: float = math.nan
    sigma: float = math.nan
    value: float = math.nan
    reason: str = ""

    @property
    def random(self) -> bool:
        """Whether the parameter is drawn (all kinds but ``fixed``) [-]."""
        return self.kind != "fixed"

    def ppf(self, u: float | np.ndarray) -> float | np.ndarray:
        """Inverse distribution function: the value at probability ``u`` [unit].

        Parameters
        ----------
        u : float or ndarray
            Probabilities in (0, 1) [-].

        Returns
        -------
        float or ndarray
            The parameter value(s) [unit] (truncated normal: inside ``[low, high]``).
        """
        from scipy.special import ndtr, ndtri
        u = np.asarray(u, dtype=float)
        if self.kind == "normal":
            a = ndtr((self.low - self.mean) / self.std)
            b = ndtr((self.high - self.mean) / self.std)
            x = self.mean + self.std * ndtri(a + u * (b - a))
            return np.minimum(np.maximum(x, self.low), self.high)   # rounding only
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        if self.kind == "lognormal":
            return self.median * np.exp(self.sigma * ndtri(u))
        return np.full_like(u, self.value)

    def moments(self) -> tuple[float, float]:
        """Mean and standard deviation of the distribution [unit] (truncation included).

        Returns
        -------
        tuple of float
            ``(mean, std)`` [unit].
        """
        if self.kind == "normal":
            from scipy.stats import truncnorm
            a, b = (self.low - self.mean) / self.std, (self.high - self.mean) / self.std
            m, v = truncnorm.stats(a, b, loc=self.mean, scale=self.std, moments="mv")
            return float(m), float(math.sqrt(v))
        if self.kind == "uniform":
            return 0.5 * (self.low + self.high), (self.high - self.low) / math.sqrt(12.0)
        if self.kind == "lognormal":
            s2 = self.sigma ** 2
            return (self.median * math.exp(0.5 * s2),
                    self.median * math.sqrt(math.expm1(s2) * math.exp(s2)))
        return self.value, 0.0

    def describe(self) -> str:
        """One line: the distribution and its numbers with the unit."""
        u = self.unit
        if self.kind == "normal":
            trunc = ("" if not (math.isfinite(self.low) or math.isfinite(self.high)) else
                     f", truncated to [{self.low:g}, {self.high:g}] {u}")
            return f"normal(mean {self.mean:g} {u}, std {self.std:g} {u}{trunc})"
        if self.kind == "uniform":
            return f"uniform[{self.low:g}, {self.high:g}] {u}"
        if self.kind == "lognormal":
            return f"lognormal(median {self.median:g} {u}, sigma of ln {self.sigma:g})"
        return f"fixed {self.value:g} {u}"

    def to_dict(self) -> dict:
        """TOML/JSON-ready table of the module docstring's layout."""
        d = {"distribution": self.kind, "unit": self.unit}
        for k in _KEYS[self.kind]:
            v = getattr(self, k)
            if math.isfinite(v):
                d[k] = v
        if self.reason:
            d["reason"] = self.reason
        return d


@dataclass(frozen=True)
class Uncertainty:
    """The uncertain plant: distributions over a nominal parameter set.

    Attributes
    ----------
    distributions : tuple of Distribution
        In file order; the random ones are drawn in that order.
    base : HASParameters
        The nominal set (Table 5) that every unnamed parameter keeps (SI units).
    source : str
        Where it came from (a file name), for outputs.
    """

    distributions: tuple
    base: HASParameters = TABLE5
    source: str = "uncertainty"

    @property
    def random(self) -> tuple:
        """The drawn distributions, in order (the dimension D of the study) [-]."""
        return tuple(d for d in self.distributions if d.random)

    @property
    def names(self) -> list[str]:
        """Names of the drawn parameters, ``section.field`` [-]."""
        return [d.name for d in self.random]

    def values(self, u: ArrayLike) -> dict:
        """Parameter values at the unit-cube point ``u`` (one entry per drawn parameter).

        Parameters
        ----------
        u : array_like, shape (D,)
            Probabilities in [0, 1] [-] (mapped into the open interval (0, 1) by
            ``2^-54 + u (1 - 2^-53)`` so that unbounded tails stay finite).

        Returns
        -------
        dict
            ``section.field -> value`` [SI unit of the field] for every distribution
            (the fixed ones included).
        """
        u = np.asarray(u, dtype=float)
        if u.shape != (len(self.random),):
            raise ParameterError(f"uncertainty point has shape {u.shape}; allowed "
                                 f"({len(self.random)},), one value per drawn parameter")
        out, i = {}, 0
        for d in self.distributions:
            if d.random:
                out[d.name] = float(d.ppf(_U_OFFSET + u[i] * _U_SCALE))
                i += 1
            else:
                out[d.name] = d.value
        return out

    def params(self, values: dict) -> HASParameters:
        """The parameter set with ``values`` applied to :attr:`base` (validated again).

        Parameters
        ----------
        values : dict
            ``section.field -> value`` [SI].

        Returns
        -------
        HASParameters
            :attr:`base` with the values, named ``"<base> (sampled)"``.

        Raises
        ------
        ParameterError
            The set is not valid (e.g. a return pressure above the supply pressure).
        """
        return self.base.replace(**{parameter_keyword(k): v for k, v in values.items()},
                                 name=f"{self.base.name} (sampled)")

    def to_dict(self) -> dict:
        """TOML-ready nested table (``{"sha": {"bulk_modulus": {...}}}``)."""
        out: dict = {}
        for d in self.distributions:
            sec, f = split_parameter_path(d.name)
            out.setdefault(sec, {})[f] = d.to_dict()
        return out

    def to_toml(self) -> str:
        """The uncertainty as TOML text (reads back to an equal object)."""
        from .._toml import dumps
        return dumps(self.to_dict())


def _key(k) -> str:
    """A key as written in messages (long or odd ones shortened)."""
    return k if isinstance(k, str) and len(k) <= 60 else shorten(k, 60)


def _number(name, key, table, unit, default=None):
    if key not in table:
        if default is None:
            raise ParameterError(f"{name}.{key} is missing; allowed a real number in {unit}")
        return default
    return check_real(f"{name}.{key}", table[key], unit)


def _check_support(d: Distribution, rule: str) -> None:
    """The distribution's support must lie inside the parameter's allowed range."""
    lo, hi, lo_open, hi_open = _allowed(rule)
    allowed = (f"{'(' if lo_open else '['}{lo:g}, "
               f"{'inf)' if hi is None else f'{hi:g}]'}")
    if d.kind == "lognormal":
        if hi is not None:
            raise ParameterError(f"{d.name}: a lognormal is unbounded above; allowed for "
                                 f"{d.name} in {allowed} {d.unit}: normal with high <= {hi:g}, "
                                 "uniform or fixed")
        return
    if d.kind == "fixed":
        a = b = d.value
    else:
        a, b = d.low, d.high
    bad_lo = a < lo or (lo_open and a <= lo)
    bad_hi = hi is not None and (b > hi or (hi_open and b >= hi))
    if bad_lo or bad_hi:
        what = "value" if d.kind == "fixed" else "support"
        hint = ""
        if d.kind == "normal" and bad_lo and not math.isfinite(a):
            hint = f" (add a truncation low >= {lo:g} {d.unit})"
        elif d.kind == "normal" and bad_hi and not math.isfinite(b):
            hint = f" (add a truncation high <= {hi:g} {d.unit})"
        raise ParameterError(f"{d.name}: the {d.kind} {what} [{a:g}, {b:g}] {d.unit} leaves "
                             f"the allowed range {allowed} {d.unit}{hint}")


def distribution_from_table(name: str, table, base: HASParameters = TABLE5) -> Distribution:
    """One distribution from its TOML table (module docstring), validated.

    Parameters
    ----------
    name : str
        ``section.field`` (e.g. ``"sha.bulk_modulus"``, unit [Pa]).
    table : dict
        The table.
    base : HASParameters
        Nominal set: the default mean/median is its value.

    Returns
    -------
    Distribution

    Raises
    ------
    ParameterError
        Unknown keys or kinds (with the close match), a wrong unit, a negative or zero
        spread, a truncation that excludes the mean, a support outside the allowed range.
    """
    if not isinstance(table, dict):
        raise ParameterError(f"{name} must be a table (distribution, unit, ...), got "
                             f"{shorten(table)}")
    kind = table.get("distribution")
    if kind is None:
        raise ParameterError(f"{name}.distribution is missing; allowed: "
                             f"{', '.join(DISTRIBUTIONS)}")
    if not isinstance(kind, str) or kind not in DISTRIBUTIONS:
        raise ParameterError(f"{name}.distribution = {shorten(kind)}"
                             f"{suggest(str(kind), DISTRIBUTIONS)} is not allowed; allowed: "
                             f"{', '.join(DISTRIBUTIONS)}")
    allowed_keys = _COMMON + _KEYS[kind]
    for k in table:
        if k not in allowed_keys:
            raise ParameterError(f"{name}: unknown key {shorten(k)}{suggest(str(k), allowed_keys)}"
                                 f" for a {kind} distribution; allowed: {', '.join(allowed_keys)}")
    f = _field(name)
    unit = f.metadata["unit"]
    if "unit" not in table:
        raise ParameterError(f"{name}.unit is missing; allowed: '{unit}' (the parameter's SI "
                             "unit; every number of the table is in it)")
    if table["unit"] != unit:
        raise ParameterError(f"{name}.unit = {shorten(table['unit'])} is not allowed; allowed: "
                             f"'{unit}' (numbers are in the parameter's SI unit, not converted)")
    reason = check_text(f"{name}.reason", table.get("reason", ""))
    nominal = base.value(name)
    kw = {}
    if kind == "normal":
        mean = _number(name, "mean", table, unit, nominal)
        std = _number(name, "std", table, unit)
        if std <= 0.0:
            raise ParameterError(f"{name}.std = {std:g} {unit} is out of range; allowed > 0 "
                                 "(use distribution = 'fixed' for no spread)")
        low = _number(name, "low", table, unit, -math.inf)
        high = _number(name, "high", table, unit, math.inf)
        if not low < mean < high:
            raise ParameterError(f"{name}: the truncation [{low:g}, {high:g}] {unit} excludes "
                                 f"the mean {mean:g} {unit}; allowed low < mean < high")
        kw = {"mean": mean, "std": std, "low": low, "high": high}
    elif kind == "uniform":
        low = _number(name, "low", table, unit)
        high = _number(name, "high", table, unit)
        if not low < high:
            raise ParameterError(f"{name}: uniform low = {low:g} {unit} must be below high = "
                                 f"{high:g} {unit}; allowed low < high")
        kw = {"low": low, "high": high}
    elif kind == "lognormal":
        median = _number(name, "median", table, unit, nominal)
        if median <= 0.0:
            raise ParameterError(f"{name}.median = {median:g} {unit} is out of range; "
                                 "allowed > 0")
        sigma = _number(name, "sigma", table, "-")
        if sigma <= 0.0:
            raise ParameterError(f"{name}.sigma = {sigma:g} - is out of range; allowed > 0 "
                                 "(use distribution = 'fixed' for no spread)")
        kw = {"median": median, "sigma": sigma}
    else:
        kw = {"value": _number(name, "value", table, unit)}
    d = Distribution(name, kind, unit, reason=reason, **kw)
    _check_support(d, f.metadata["rule"])
    return d


def uncertainty_from_dict(data: dict, base: HASParameters = TABLE5,
                          source: str = "uncertainty") -> Uncertainty:
    """An :class:`Uncertainty` from a nested table ``{section: {field: {...}}}``.

    Parameters
    ----------
    data : dict
        The parsed TOML (module docstring); numbers in SI units.
    base : HASParameters
        Nominal set.
    source : str
        Origin for messages.

    Returns
    -------
    Uncertainty

    Raises
    ------
    ParameterError
        Unknown sections or parameters (with the close match), invalid tables, or no
        drawn parameter at all.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: expected a table of sections, got "
                             f"{type(data).__name__}")
    dists = []
    for sec, fields in data.items():
        if sec not in _SECTIONS:
            raise ParameterError(f"{source}: unknown section [{shorten(sec)}]"
                                 f"{suggest(sec, _SECTIONS)}; allowed: {', '.join(_SECTIONS)}")
        if not isinstance(fields, dict):
            raise ParameterError(f"{source}: [{sec}] must be a table of parameters, got "
                                 f"{shorten(fields)}")
        names = [f.name for f in dataclasses.fields(_SECTIONS[sec])]
        for fname, table in fields.items():
            if fname not in names:
                raise ParameterError(f"{source}: unknown parameter {sec}.{_key(fname)}"
                                     f"{suggest(fname, names)}; allowed: {', '.join(names)}")
            dists.append(distribution_from_table(f"{sec}.{fname}", table, base))
    unc = Uncertainty(tuple(dists), base, source)
    if not unc.random:
        raise ParameterError(f"{source}: no parameter is drawn; allowed: at least one normal, "
                             "uniform or lognormal distribution")
    # the nominal point must itself be a valid parameter set (consistency checks)
    unc.params({d.name: float(d.ppf(0.5)) if d.random else d.value for d in dists})
    return unc


def load_uncertainty(path: str | Path | None = None, base: HASParameters = TABLE5) -> Uncertainty:
    """Read an uncertainty file (module docstring); None reads the packaged default.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The TOML file (numbers in each parameter's SI unit, e.g. [Pa]).
    base : HASParameters
        Nominal set.

    Returns
    -------
    Uncertainty
        The file's distributions around ``base`` (its source: the file's path).

    Raises
    ------
    ParameterError
        As :func:`uncertainty_from_dict`, naming the file; a missing or empty file.
    """
    p = DEFAULT_UNCERTAINTY_PATH if path is None else Path(path)
    data = read_toml(p, "uncertainty", "contains no parameters; expected tables such as "
                                       "[sha.bulk_modulus] (an empty or truncated file is "
                                       "rejected)")
    from ..fs import display_path
    try:
        return uncertainty_from_dict(data, base, display_path(p))
    except ParameterError as exc:
        raise with_source(exc, display_path(p)) from None


def default_uncertainty() -> Uncertainty:
    """The packaged default tolerances (:data:`DEFAULT_UNCERTAINTY_PATH`).

    Returns
    -------
    Uncertainty
        Distributions in SI units (e.g. bulk modulus [Pa]).
    """
    return load_uncertainty(None)


def run_seed_sequence(study_seed: int, k: int) -> np.random.SeedSequence:
    """The seed sequence of run ``k``: ``SeedSequence(study_seed, spawn_key=(k,))`` [-].

    Parameters
    ----------
    study_seed : int
        The study's seed (>= 0).
    k : int
        Run index (>= 0).

    Returns
    -------
    numpy.random.SeedSequence
        Independent of every other run's, and of the order in which runs are made.
    """
    return np.random.SeedSequence(study_seed, spawn_key=(k,))


def run_uniforms(study_seed: int, k: int, dim: int) -> tuple[np.ndarray, int]:
    """The uniform numbers of run ``k`` and its sensor-noise seed.

    Parameters
    ----------
    study_seed : int
        The study's seed.
    k : int
        Run index.
    dim : int
        Drawn parameters D.

    Returns
    -------
    tuple
        ``(u, noise_seed)``: ``u`` shape (D,) in [0, 1) [-] (``Generator.random``), then
        ``noise_seed`` an integer in [0, 2^63 - 1) [-] drawn after them from the same
        generator (the run's sensor noise, :class:`hasctl.plant.sensor_model.SensorModel`).
    """
    rng = np.random.default_rng(run_seed_sequence(study_seed, k))
    u = rng.random(dim)
    return u, int(rng.integers(0, 2**63 - 1))
