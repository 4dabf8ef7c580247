"""The map on the page as a sweep-like Dataset, for the paper-style PNG (``pilotwave.plot``)."""

from __future__ import annotations

from typing import Mapping

import numpy as np
import xarray as xr

from ..analysis import cf_attrs


def map_dataset(x: str, y: str, xc: np.ndarray, yc: np.ndarray,
                values: Mapping[str, np.ndarray], attrs: Mapping[str, object]) -> xr.Dataset:
    """Dims (x, y); ``values`` are the page's arrays (behavior, speed = |<X>|, lyapunov, period)
    of shape (n_x, n_y), NaN where not computed; ``attrs``: model, initial_condition and the
    fixed parameters (the figure's title and overlays read them)."""
    beh = xr.Variable((x, y), np.asarray(values["behavior"], dtype=float),
                      {k: v for k, v in cf_attrs().items() if k == "flag_values"})
    data = {"behavior": beh,
            "sample_mean_velocity_run": ((x, y), np.asarray(values["speed"], dtype=float)),
            "lyapunov": ((x, y), np.asarray(values["lyapunov"], dtype=float)),
            "period": ((x, y), np.asarray(values["period"], dtype=float))}
    return xr.Dataset(data, coords={x: np.asarray(xc, dtype=float), y: np.asarray(yc, dtype=float)},
                      attrs=dict(attrs))
