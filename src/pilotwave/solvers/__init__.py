"""Integration: one Dormand-Prince 5(4) kernel, for one trajectory or for a batch."""

from .layout import FEATURE_NAMES
from .presets import PRESETS, SolverSettings, max_step_for, resolve_settings

__all__ = ["FEATURE_NAMES", "PRESETS", "SolverSettings", "max_step_for", "resolve_settings"]
