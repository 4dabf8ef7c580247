"""Integration: one Dormand-Prince 5(4) method, for one trajectory or for a batch in SIMD lanes."""

from .cache import install

install()   # pilotwave's cache stamps, before any kernel is defined (see solvers.cache)

from .layout import FEATURE_NAMES  # noqa: E402
from .presets import PRESETS, SolverSettings, max_step_for, resolve_settings  # noqa: E402

__all__ = ["FEATURE_NAMES", "PRESETS", "SolverSettings", "max_step_for", "resolve_settings"]
