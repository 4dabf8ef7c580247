"""The paper's figures: declarative recipes (``recipes``) and the runner (``reproduce``)."""

from .recipes import FIGURES, Axis, Figure, MapPanel, TrajectoryPanel, named_points
from .reproduce import reproduce

__all__ = ["FIGURES", "Axis", "Figure", "MapPanel", "TrajectoryPanel", "named_points", "reproduce"]
