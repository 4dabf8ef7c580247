"""Periodic orbits, their Floquet multipliers and their continuation in a parameter
(docs/continuation.md)."""

from .floquet import Floquet, floquet
from .flow import flow
from .orbit import OrbitGuess, PeriodicOrbit, find_periodic, seed_from_trajectory

__all__ = ["Floquet", "OrbitGuess", "PeriodicOrbit", "find_periodic", "floquet", "flow",
           "seed_from_trajectory"]
