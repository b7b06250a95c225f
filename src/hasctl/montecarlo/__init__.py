"""Monte Carlo and global sensitivity studies over the plant's parameter uncertainty.

- :mod:`.uncertainty`: the distributions as data (TOML), the packaged default;
- :mod:`.runs`: one run (a sampled plant) with every strategy, and chunks of runs;
- :mod:`.study`: :func:`monte_carlo` (streaming, resumable, local pool or Dask),
  :class:`MonteCarloResult`;
- :mod:`.stats`: the summary's statistics; :mod:`.readme`: the folder's README and figures;
- :mod:`.sobol`: Sobol' indices through SALib (``hasctl[sensitivity]``);
- :mod:`.dask`: the Dask executor (``hasctl[dask]``).

See docs/montecarlo.md.
"""

from .study import MonteCarloResult, monte_carlo
from .uncertainty import Uncertainty, default_uncertainty, load_uncertainty

__all__ = ["monte_carlo", "MonteCarloResult", "Uncertainty", "load_uncertainty",
           "default_uncertainty"]
