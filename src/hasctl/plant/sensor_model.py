"""The sensor model of a scenario (numpy only, no compiler): :class:`SensorModel`, its
presets and :func:`noise_samples`. The compiled side is :mod:`hasctl.plant.sensors`
(whose docstring states the levels)."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, check_int, check_real, shorten, suggest

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["SensorModel", "SENSOR_CHANNELS", "SENSOR_PRESETS", "noise_samples",
           "quantise_array", "POSITION_FULL_SCALE", "FORCE_FULL_SCALE"]

SENSOR_CHANNELS = ("x_s", "x_m", "F_s", "F_m")
"""The noisy channels, in the column order of :func:`noise_samples` (the first four
entries of the measurement vector, :data:`hasctl.plant.layout.MEAS_NAMES`)."""
N_SENSOR = len(SENSOR_CHANNELS)
POSITION_FULL_SCALE = 0.025
"""Position sensor range +- [m] (for the percentages and the 16-bit step)."""
FORCE_FULL_SCALE = 50e3
"""Load-cell range +- [N]."""
_BITS = 16
_SEED_MAX = 2**63 - 1


def quantise_array(v: ArrayLike, q: float) -> np.ndarray:
    """:func:`quantise` of an array (numpy; the same operations, the same doubles).

    Parameters
    ----------
    v : array_like
        Values [channel unit].
    q : float
        Quantisation step [same unit]; 0 for none.

    Returns
    -------
    ndarray
        Quantised values [same unit].
    """
    v = np.asarray(v, dtype=float)
    return np.floor(v / q + 0.5) * q if q > 0.0 else v.copy()


@dataclass(frozen=True)
class SensorModel:
    """Noise and resolution of the four sensors the controllers read (module docstring).

    Attributes
    ----------
    position_noise_rms : float
        White noise of each position channel (x_s, x_m), RMS per sample [m]
        (equivalent density ``rms / sqrt(f_s / 2)`` [m/sqrt(Hz)]); 0 = none.
    force_noise_rms : float
        White noise of each load cell (F_s, F_m), RMS per sample [N]; 0 = none.
    position_resolution : float
        Quantisation step of the positions [m] (round to nearest after the noise);
        0 = none.
    force_resolution : float
        Quantisation step of the forces [N]; 0 = none.
    seed : int
        Seed of the noise (:func:`noise_samples`) [-].

    The default is ideal sensors. Presets: :data:`SENSOR_PRESETS` (``"ideal"``,
    ``"typical"``).
    """

    position_noise_rms: float = 0.0
    force_noise_rms: float = 0.0
    position_resolution: float = 0.0
    force_resolution: float = 0.0
    seed: int = 0

    def __post_init__(self):
        s = object.__setattr__
        for name, unit, full_scale in (("position_noise_rms", "m", POSITION_FULL_SCALE),
                                       ("force_noise_rms", "N", FORCE_FULL_SCALE),
                                       ("position_resolution", "m", POSITION_FULL_SCALE),
                                       ("force_resolution", "N", FORCE_FULL_SCALE)):
            s(self, name, check_real(f"sensors.{name}", getattr(self, name), unit, low=0.0,
                                     low_open=False, high=full_scale))
        s(self, "seed", check_int("sensors.seed", self.seed, low=0, high=_SEED_MAX))

    @classmethod
    def typical(cls, seed: int = 0) -> SensorModel:
        """The protocol's typical sensors (module docstring table).

        Parameters
        ----------
        seed : int
            Seed of the noise [-].

        Returns
        -------
        SensorModel
            2.5e-6 m and 10 N RMS per sample; 16-bit steps 0.763e-6 m and 1.53 N.
        """
        return cls(position_noise_rms=1e-4 * POSITION_FULL_SCALE,
                   force_noise_rms=2e-4 * FORCE_FULL_SCALE,
                   position_resolution=2 * POSITION_FULL_SCALE / 2**_BITS,
                   force_resolution=2 * FORCE_FULL_SCALE / 2**_BITS, seed=seed)

    @classmethod
    def preset(cls, name: str, seed: int = 0) -> SensorModel:
        """A named preset of :data:`SENSOR_PRESETS`.

        Parameters
        ----------
        name : str
            ``"ideal"`` or ``"typical"``.
        seed : int
            Seed of the noise [-].

        Returns
        -------
        SensorModel
            Levels in [m] and [N] (class docstring).
        """
        if not isinstance(name, str) or name not in SENSOR_PRESETS:
            raise ParameterError(f"sensors.preset = {shorten(name)}"
                                 f"{suggest(str(name), SENSOR_PRESETS)} is not allowed; "
                                 f"allowed: {', '.join(SENSOR_PRESETS)}")
        return SENSOR_PRESETS[name](seed)

    @property
    def ideal(self) -> bool:
        """True without noise and without quantisation (the engine then skips the layer)."""
        return not (self.position_noise_rms or self.force_noise_rms
                    or self.position_resolution or self.force_resolution)

    @property
    def rms(self) -> np.ndarray:
        """Noise RMS per sample of each channel of :data:`SENSOR_CHANNELS` [m, m, N, N]."""
        p, f = self.position_noise_rms, self.force_noise_rms
        return np.array([p, p, f, f])

    @property
    def quanta(self) -> np.ndarray:
        """Quantisation step of each channel of :data:`SENSOR_CHANNELS` [m, m, N, N]."""
        p, f = self.position_resolution, self.force_resolution
        return np.array([p, p, f, f])

    def density(self, sample_rate: float) -> tuple:
        """Equivalent one-sided white-noise densities ``rms / sqrt(f_s / 2)``.

        Parameters
        ----------
        sample_rate : float
            Loop rate f_s [Hz].

        Returns
        -------
        (float, float)
            Position [m/sqrt(Hz)] and force [N/sqrt(Hz)] densities.
        """
        r = math.sqrt(0.5 * check_real("sample_rate", sample_rate, "Hz", low=0.0))
        return self.position_noise_rms / r, self.force_noise_rms / r

    def replace(self, **changes: Any) -> SensorModel:
        """Return a copy with fields replaced (validated again)."""
        from ..errors import checked_replace
        return checked_replace(self, changes)

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict (every field; :func:`hasctl.simulation.load_scenario` reads
        it back to an equal model)."""
        return dataclasses.asdict(self)


SENSOR_PRESETS = {"ideal": lambda seed=0: SensorModel(seed=seed),
                  "typical": SensorModel.typical}
"""Named sensor models: ``name -> f(seed)``."""


def noise_samples(sensors: SensorModel, n: int) -> np.ndarray:
    """The noise of ``n`` samples, shape ``(n, 4)`` (columns :data:`SENSOR_CHANNELS`),
    read-only; the last few are kept (repeated runs share them).

    Parameters
    ----------
    sensors : SensorModel
        Levels and seed.
    n : int
        Number of samples [-].

    Returns
    -------
    ndarray
        ``rms_c * z`` with ``z`` the standard normal draws of
        ``numpy.random.default_rng([seed, c])`` [m, m, N, N]: sample ``k`` of channel ``c``
        depends only on ``(seed, c, k)`` (and the level).
    """
    if not isinstance(sensors, SensorModel):
        raise ParameterError(f"sensors must be a SensorModel, got {type(sensors).__name__}")
    return _noise_cached(sensors, check_int("n", n, low=1))


@functools.lru_cache(maxsize=4)
def _noise_cached(sensors, n):
    out = np.zeros((n, N_SENSOR))
    for c, rms in enumerate(sensors.rms):
        if rms > 0.0:
            out[:, c] = rms * np.random.default_rng([sensors.seed, c]).standard_normal(n)
    out.setflags(write=False)
    return out
