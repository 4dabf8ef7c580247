"""Figures: trajectories, behaviour and |<X>| maps, 1-D sweeps, stability summary, schematic.

Every function takes data and returns a ``matplotlib.figure.Figure`` (built without pyplot, so
no screen or GUI backend is needed); ``save(fig, path)`` writes PNG/PDF at 150 dpi and closes
it. Colours are the paper's (``pilotwave.analysis.classify.COLORS``).

Trajectories (a ``pilotwave.simulation.simulate`` Dataset):
    space_time, velocity_series, phase_space, trajectory_panel, intricate_panel
Sweeps (a sweep Dataset or store):
    behavior_map, velocity_map, behavior_strip, bifurcation, map_figure
Theory:
    stability_summary (Fig. 2), schematic (Fig. 1)
"""

from .maps import (behavior_map, behavior_strip, bifurcation, map_figure, open_sweep,
                   velocity_map)
from .style import behavior_cmap, save
from .theory import schematic, stability_summary
from .trajectory import (decimate, intricate_panel, phase_space, space_time, trajectory_panel,
                         velocity_series)

__all__ = ["behavior_cmap", "behavior_map", "behavior_strip", "bifurcation", "decimate",
           "intricate_panel", "map_figure", "open_sweep", "phase_space", "save", "schematic",
           "space_time", "stability_summary", "trajectory_panel", "velocity_map",
           "velocity_series"]
