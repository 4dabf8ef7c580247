"""A sweep store opened in the page: its map (sliced along a third axis), what is done, its spec.

Only the store's public reader is used (``pilotwave.sweep.open_store``, through the CLI's
``open_sweep_store`` for the one-line error); nothing is recomputed to show the map. A cell
not computed yet reads -1 in ``behavior`` and is shown empty. Clicking a cell recomputes that
one trajectory with the store's own settings: the spec is rebuilt from the ``spec`` attribute
(the canonical JSON every sweep store carries) and checked to round-trip exactly.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from ..analysis import RunConfig, Thresholds
from ..errors import ParameterError
from ..plot.maps import orient, swept_dims
from ..solvers.presets import SolverSettings
from ..sweep import SweepSpec, linspace_axis, values_axis
from ..sweep.access import open_sweep_store
from .jobs import MAP_FIELDS


def spec_from_store(ds: xr.Dataset) -> SweepSpec:
    """The ``SweepSpec`` a store was written with (from its canonical ``spec`` attribute)."""
    text = ds.attrs.get("spec")
    if not isinstance(text, str):
        raise ParameterError("store", None, "has no 'spec' attribute (not written by `pilotwave "
                             "sweep`?)")
    c = json.loads(text)
    cfg = dict(c["config"])
    cfg["settings"] = SolverSettings(**cfg["settings"])
    cfg["thresholds"] = Thresholds(**cfg["thresholds"])
    axes = tuple(linspace_axis(a["name"], a["start"], a["stop"], int(a["n"])) if "n" in a
                 else values_axis(a["name"], a["values"]) for a in c["axes"])
    spec = SweepSpec(axes=axes, fixed=dict(c["fixed"]), config=RunConfig(**cfg))
    if spec.to_json() != text:
        raise ParameterError("store", None, "has a 'spec' attribute this version cannot rebuild "
                             "exactly (written by another pilotwave?)")
    return spec


@dataclass
class StoredMap:
    """A store's map as the page shows it: two displayed dims (x horizontal, y vertical; a 1-D
    store shows a strip) and the remaining dim, if any, picked by index."""

    path: Path
    ds: xr.Dataset
    spec: SweepSpec
    x: str
    y: str | None
    third: str | None

    @classmethod
    def open(cls, path: Path) -> "StoredMap":
        ds = open_sweep_store(Path(path))
        spec = spec_from_store(ds)
        dims = swept_dims(ds)
        if len(dims) == 1:
            return cls(Path(path), ds, spec, dims[0], None, None)
        x, y = orient(dims[:2], None, None)
        return cls(Path(path), ds, spec, x, y, dims[2] if len(dims) > 2 else None)

    @property
    def third_values(self) -> np.ndarray:
        return np.asarray(self.ds[self.third].values) if self.third else np.array([])

    def slice(self, k: int = 0) -> dict[str, np.ndarray]:
        """The MAP_FIELDS at third-axis index ``k``, as (n_x, n_y) float arrays (NaN where not
        computed; a 1-D store gives n_y = 1)."""
        sub = self.ds.isel({self.third: k}) if self.third else self.ds
        order = [self.x] + ([self.y] if self.y else [])
        out = {}
        for n in MAP_FIELDS:
            a = np.asarray(sub[n].transpose(*order).values, dtype=float)
            out[n] = a if self.y else a[:, None]
        missing = out["behavior"] < 0
        for a in out.values():
            a[missing] = np.nan
        return out

    def coords(self) -> tuple[np.ndarray, np.ndarray | None]:
        return (np.asarray(self.ds[self.x].values),
                np.asarray(self.ds[self.y].values) if self.y else None)

    def point(self, i: int, j: int, k: int = 0) -> dict[str, float]:
        """The parameter point of cell (i, j) at third-axis index ``k``."""
        q = {k_: float(v) for k_, v in self.spec.fixed.items()}
        q[self.x] = float(self.ds[self.x].values[i])
        if self.y:
            q[self.y] = float(self.ds[self.y].values[j])
        if self.third:
            q[self.third] = float(self.ds[self.third].values[k])
        return q

    def progress(self) -> tuple[int, int]:
        """(chunks done, chunks) of the store."""
        done = np.asarray(self.ds["chunk_done"].values) if "chunk_done" in self.ds else None
        if done is None:
            return 1, 1
        return int(np.count_nonzero(done == 1)), int(done.size)
