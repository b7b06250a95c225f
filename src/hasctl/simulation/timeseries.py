"""A light time-series object: named signals with units, sampled at common times.

:class:`TimeSeries` is what a run's log is once it leaves the engine: the columns of
:data:`hasctl.simulation.results.SIGNALS` (names, display units) and a few facts of the
run (:data:`META_FIELDS`). :meth:`SimulationResult.series
<hasctl.simulation.results.SimulationResult.series>` builds one;
:func:`hasctl.simulation.export.load_result` reads one back from a ``.npz``, ``.mat`` or
``.csv`` file. It imports neither numba nor python-control.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, shorten, suggest

if TYPE_CHECKING:
    from collections.abc import Iterable

    import pandas as pd
    from numpy.typing import ArrayLike

__all__ = ["TimeSeries", "META_FIELDS", "TIME_NAME"]

TIME_NAME = "t"
"""Name of the time signal [s], the first signal of every series."""

META_FIELDS = (
    ("scenario", str),         # scenario name
    ("strategy", str),         # strategy name
    ("loop_rate_hz", float),   # controller and plant sample rate [Hz]
    ("log_every", int),        # logging decimation [-]
    ("log_rate_hz", float),    # rate of the logged samples, loop_rate_hz / log_every [Hz]
    ("provenance", str),       # what was run (SimulationResult.provenance_line)
)
"""(field, type) of :attr:`TimeSeries.meta`, in order."""


class TimeSeries:
    """Named signals with units sampled at the times of the signal ``t`` [s].

    Parameters
    ----------
    names : sequence of str
        Signal names, ``"t"`` first (e.g. ``("t", "theta_ref", "theta_c", ...)``).
    units : sequence of str
        Unit of each signal (e.g. ``"s"``, ``"mrad"``, ``"kN"``).
    data : array_like, shape (len(names), n)
        One row per signal, float64.
    meta : dict, optional
        Facts of the run (:data:`META_FIELDS`; a CSV file keeps only ``provenance``).

    Raises
    ------
    ParameterError
        Names not unique, ``t`` not first, sizes that do not match.
    """

    def __init__(self, names: Iterable[str], units: Iterable[str], data: ArrayLike,
                 meta: dict | None = None) -> None:
        names, units = tuple(str(n) for n in names), tuple(str(u) for u in units)
        data = np.asarray(data, dtype=float)
        if not names or names[0] != TIME_NAME:
            raise ParameterError(f"time series: the first signal must be '{TIME_NAME}' [s], "
                                 f"got {shorten(names[:1])}")
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ParameterError(f"time series: signal names must be unique; repeated: "
                                 f"{', '.join(dup)}")
        if len(units) != len(names) or data.ndim != 2 or data.shape[0] != len(names):
            raise ParameterError(f"time series: {len(names)} names, {len(units)} units and "
                                 f"data of shape {data.shape} do not match; allowed one unit "
                                 "and one data row per name")
        self.names = names
        self.units = dict(zip(names, units, strict=True))
        self.data = data
        self.meta = dict(meta or {})

    @property
    def time(self) -> np.ndarray:
        """Sample times [s]."""
        return self.data[0]

    @property
    def labels(self) -> tuple:
        """The signal names other than ``t``."""
        return self.names[1:]

    def __len__(self) -> int:
        """Number of samples."""
        return self.data.shape[1]

    def __contains__(self, name) -> bool:
        return name in self.units

    def __getitem__(self, name: str) -> np.ndarray:
        """The signal ``name`` in its unit (:attr:`units`), e.g. ``ts["theta_c"]`` [mrad].

        Raises
        ------
        ParameterError
            An unknown name (one line, with the closest name and the allowed ones).
        """
        if not isinstance(name, str) or name not in self.units:
            raise ParameterError(unknown_signal_message(name, self.names))
        return self.data[self.names.index(name)]

    def to_pandas(self) -> pd.DataFrame:
        """The series as a :class:`pandas.DataFrame`: one column per signal (``t`` first),
        the units in ``df.attrs["units"]`` and :attr:`meta` in ``df.attrs["meta"]``.

        Raises
        ------
        ParameterError
            pandas is not installed (``pip install pandas``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ParameterError("to_pandas() needs pandas, which is not installed; "
                                 "pip install pandas (or hasctl[sensitivity])") from None
        df = pd.DataFrame({n: self.data[k] for k, n in enumerate(self.names)})
        df.attrs["units"] = dict(self.units)
        df.attrs["meta"] = dict(self.meta)
        return df

    def _repr_html_(self) -> str:
        from ..display import series_html
        return series_html(self)

    def __repr__(self) -> str:
        return (f"TimeSeries({len(self.names) - 1} signals x {len(self)} samples"
                + (f", {self.meta['scenario']}/{self.meta['strategy']}"
                   if "scenario" in self.meta and "strategy" in self.meta else "") + ")")


def unknown_signal_message(name, names) -> str:
    """The one-line message for an unknown signal name (closest match, allowed names)."""
    return (f"unknown signal {shorten(name)}{suggest(name, names)}; allowed: "
            f"{', '.join(names)}")
