"""Features, classification, periodicity and Lyapunov exponents (paper Sec. IV)."""

from .classify import COLORS, Behavior, Flag, Thresholds, classify, cf_attrs, flag_names
from ..points import SWEEPABLE
from .evaluate import OUTPUTS, RunConfig, classify_point, evaluate_points, reclassify

__all__ = ["COLORS", "Behavior", "Flag", "OUTPUTS", "SWEEPABLE", "RunConfig", "Thresholds",
           "cf_attrs", "classify", "classify_point", "evaluate_points", "flag_names", "reclassify"]
