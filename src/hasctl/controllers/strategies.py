"""Control strategies as data: which components are on, and their gains.

A :class:`Strategy` is a small frozen object. :data:`STRATEGIES` holds

- ``"pid"`` - the PID baseline: parallel PID with filtered derivative per
  actuator on the raw command (no trajectory, feed-forward or force loop),
  with the stored PSO-tuned gains (``hasctl/data/pid_gains.toml``);
- ``"intelligent"`` - the paper's nested-loop controller (Figure 2): trajectory
  generator, feed-forward, fuzzy-scheduled PID position loops, fuzzy force loops,
  with the stored PSO-tuned ranges (``hasctl/data/intelligent_tuning.toml``);
- every ablation in between, named ``"pid+" + "+".join(components)`` with the
  components in the order ``traj, ff, fuzzy, force`` (e.g. ``"pid+traj+ff"``),
  plus the aliases ``"intelligent-no-<component>"`` for removing one component
  (removing ``traj`` also removes ``ff``: the feed-forward needs the trajectory's
  derivatives); all of them carry the tuned intelligent strategy's gains, ranges
  and scalings, so each differs from ``intelligent`` only in its components;
- ``"classical"`` - the ``pid+traj+ff`` structure (trajectory generator,
  feed-forward, fixed PIDs) as tuned by the fair-comparison protocol
  (``hasctl/data/classical_tuning.toml``); until that file exists, the
  ``pid+traj+ff`` ablation above, renamed;
- ``"pid-hand-tuned"`` and ``"intelligent-hand-tuned"`` - the same structures with
  the hand-tuned gains (:data:`~hasctl.controllers.gains.HAND_TUNED`) and the
  default ranges around them;
- ``"pid-step-only"``, ``"classical-step-only"`` and ``"intelligent-step-only"`` -
  the sets tuned on the step alone before the fair protocol
  (``hasctl/data/*_step_only.toml``; classical = ``pid+traj+ff`` with the stored
  step-only PID gains and the step-only intelligent file's other settings).

Strategies are read from TOML with :func:`load_strategy`::

    base = "intelligent"        # optional: start from a named strategy
    name = "my-run"
    trajectory = true
    feedforward = true
    fuzzy = true
    force_loop = false
    ff_load = "predicted"       # or "measured"
    [trajectory_params]  omega = 40.0 ...
    [gains.sha] kp = 80.0 ...   (as hasctl.controllers.gains)
    [ranges]    sha_kp = [40.0, 120.0] ...
    [scaling]   g_e = 1e4, g_de = 500
    [force]     d_f1 = 2e-3 ...

A file written by ``hasctl tune`` is a strategy file too: its ``[tuning]`` table (the
record of how it was made) is read past, and a tuned PID gain file (``name``, ``source``,
``[sha]``, ``[ema]``, as ``pid_gains.toml``) is the ``pid`` strategy with those gains
(:func:`tuned_file_as_strategy`).

Instead of a ``[gains]`` table, ``gains = "file.toml"`` (a gain file in its own layout,
``[sha]``/``[ema]`` as ``hasctl tune`` writes it; relative to the strategy file); and a
loop's own LTI position controller (:mod:`hasctl.controllers.lti`, docs/controllers.md)::

    [controllers.sha]
    num = [0.05, 40.0, 2000.0]     # descending powers of s: error [m] -> [A]
    den = [0.001, 1.0, 0.0]        # dt = 1e-4 for a discrete controller (powers of z)
    [controllers.ema]
    ss = "ema.npz"                 # arrays A, B, C, D (relative to the strategy file)

and an actuator's own LTI force controller (needs ``force_loop = true``; error-only: the
force error e_fs or e_fm [N] -> u_11 [A] or u_21 [V])::

    [controllers.sha_force]
    num = [2e-4, 0.05]             # descending powers of s: force error [N] -> [A]
    den = [1.0, 0.0]
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping
from pathlib import Path

from .._toml import read_toml
from ..errors import ParameterError, shorten, suggest, with_source
from .gains import with_file_source
from .strategy import COMPONENTS, STRUCTURES, Strategy, structure  # noqa: F401  (old path)
from .strategy_tables import (  # noqa: F401
    KEYS,
    design_from_dict,
    strategy_from_table,
    tuned_file_as_strategy,
)
from .tuned import read_strategy_tuning, read_tuned_gains, tuned_classical, tuned_pid_gains
from .tuned_files import data_path

__all__ = ["Strategy", "STRATEGIES", "COMPONENTS", "get_strategy", "load_strategy",
           "strategy_from_dict", "design_from_dict", "structure", "tuned_file_as_strategy"]

_STRUCTURES = STRUCTURES  # its old private name, for the branches that still read it

# The registry: each named strategy -> (its structure, the stored set its values come from,
# the tuning protocol of that set). Stored sets: "pid" (a tuned PID gain file: the
# structure with those gains), "intelligent" (the tuned intelligent file: its gains and
# parameters with the structure's components), "classical" (the tuned classical file, or
# before its first tuning the intelligent file's values as "pid+traj+ff"), "classical+pid"
# (the intelligent file's values as the structure, with the PID file's gains),
# "intelligent file" (that file's strategy as it stands, renamed), None (the
# structure itself: hand-tuned gains). Every file is read when first asked for.
REGISTRY: dict[str, tuple[str, str | None, str]] = {
    **{name: (name, "pid" if name == "pid" else "intelligent", "fair") for name in STRUCTURES},
    "classical": ("pid+traj+ff", "classical", "fair"),
    "pid-hand-tuned": ("pid", None, "fair"),
    "intelligent-hand-tuned": ("intelligent", None, "fair"),
    "pid-step-only": ("pid", "pid", "step-only"),
    "classical-step-only": ("pid+traj+ff", "classical+pid", "step-only"),
    "intelligent-step-only": ("intelligent", "intelligent file", "step-only"),
}
"""Named strategy -> (structure in :data:`~hasctl.controllers.strategy.STRUCTURES`, the
stored set its tuned values come from, the tuning protocol of that set)."""


def _as_structure(tuned: Strategy, name: str, st: Strategy) -> Strategy:
    """``tuned``'s gains and parameters with the component flags of structure ``st``."""
    return tuned.replace(name=name, trajectory=st.trajectory, feedforward=st.feedforward,
                         fuzzy=st.fuzzy, force_loop=st.force_loop, ff_load=st.ff_load)


@functools.cache
def _stored_intelligent(protocol: str) -> Strategy:
    return read_strategy_tuning(data_path("intelligent", protocol=protocol),
                                bases=STRUCTURES)[0]


def _build(name: str) -> Strategy:
    """The named strategy of :data:`REGISTRY`, read from its stored set."""
    struct, stored, protocol = REGISTRY[name]
    st = STRUCTURES[struct]
    if stored is None:
        return st.replace(name=name)
    if stored == "pid":
        gains = (tuned_pid_gains() if protocol == "fair"
                 else read_tuned_gains(data_path("pid", protocol=protocol))[0])
        return st.replace(name=name, gains=gains)
    if stored == "classical":
        classical = tuned_classical()
        if classical is not None:
            return classical
    if stored == "intelligent file":
        return _stored_intelligent(protocol).replace(name=name)
    out = _as_structure(_stored_intelligent(protocol), name, st)
    if stored == "classical+pid":
        out = out.replace(gains=read_tuned_gains(data_path("pid", protocol=protocol))[0])
    return out


class _Registry(Mapping):
    """:data:`STRATEGIES`: the names of :data:`REGISTRY`, each strategy built (and its
    stored file read) when first looked up, then kept."""

    def __init__(self) -> None:
        self._built: dict[str, Strategy] = {}

    def __getitem__(self, name: str) -> Strategy:
        if name not in self._built:
            if name not in REGISTRY:
                raise KeyError(name)
            self._built[name] = _build(name)
        return self._built[name]

    def __iter__(self) -> Iterator[str]:
        return iter(REGISTRY)

    def __len__(self) -> int:
        return len(REGISTRY)

    def __contains__(self, name: object) -> bool:
        return name in REGISTRY

    def __repr__(self) -> str:
        return f"STRATEGIES({', '.join(REGISTRY)})"


STRATEGIES: Mapping[str, Strategy] = _Registry()
"""Named strategies: ``pid``, ``classical``, ``intelligent`` (PSO-tuned), every ablation, the
hand-tuned variants and the step-only sets (module docstring); a read-only mapping whose
strategies are read from their stored files when first looked up (:data:`REGISTRY`)."""


def get_strategy(name: str) -> Strategy:
    """Return the named strategy, or raise ParameterError with the close match.

    Parameters
    ----------
    name : str
        A key of :data:`STRATEGIES`.

    Returns
    -------
    Strategy
        With its gains in [A/m, V/m, ...] (:mod:`hasctl.controllers.gains`).
    """
    if not isinstance(name, str) or name not in STRATEGIES:
        raise ParameterError(f"strategy {shorten(name)} is unknown{suggest(name, STRATEGIES)}; "
                             f"allowed: {', '.join(STRATEGIES)}")
    return STRATEGIES[name]


def strategy_from_dict(data: dict, source: str = "strategy", bases: dict | None = None,
                       base_dir: str | Path | None = None) -> Strategy:
    """Build a strategy from a dict (the TOML layout of the module docstring).

    Parameters
    ----------
    data, source, base_dir
        As :func:`hasctl.controllers.strategy_tables.strategy_from_table` (``data`` in SI
        units, gains in [A/m], [V/m], ...).
    bases : dict, optional
        Where ``base`` names are looked up (default :data:`STRATEGIES`).

    Returns
    -------
    Strategy
    """
    return strategy_from_table(data, source, bases, base_dir, registry=get_strategy)


def load_strategy(path: str | Path) -> Strategy:
    """Read a strategy from a TOML file (layout in the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file: the strategy layout, or a file written by ``hasctl tune``
        (:func:`tuned_file_as_strategy`).

    Returns
    -------
    Strategy
        Values in SI units (gains in [A/m], [V/m], ...).
    """
    p = Path(path)
    data = read_toml(p, "strategy", f"is empty; expected at least one of {', '.join(KEYS)} "
                                    "(an empty or truncated file is rejected)")
    # a tuned file is read onto the bare structures (hand-tuned values), as the tuned
    # readers of hasctl.controllers.tuned do: the file alone defines the tuned values
    tuned = isinstance(data.get("tuning"), dict)
    try:
        st = strategy_from_dict(tuned_file_as_strategy(data), source=str(p),
                                base_dir=p.parent, bases=STRUCTURES if tuned else None)
        if tuned:     # the gains name their file, as the tuned readers' do
            st = st.replace(gains=with_file_source(st.gains, p))
        return st
    except ParameterError as exc:
        raise with_source(exc, p) from None
