"""Plant models: the pure right-hand side, the analytic linear model, the coupled Plant."""

from .coupled import Mode, Plant, PlantOptions, modes, pack_parameters
from .tf import ss_to_tf

__all__ = ["Plant", "PlantOptions", "Mode", "modes", "pack_parameters", "ss_to_tf"]
