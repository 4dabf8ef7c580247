"""pilotwave: dynamics of a walking-droplet wave-particle entity in a sinusoidal potential.

The Lorenz-like model and the low-memory model of Perks & Valani, their linear stability, a
Dormand-Prince 5(4) integrator in numba, behaviour classification and parameter sweeps.
"""

__version__ = "0.1.0"

from . import solvers  # noqa: E402,F401  (solvers.cache: numba's cache stamps before any kernel)
