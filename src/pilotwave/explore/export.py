"""Leaving with something: the map on the page as a sweep-like Dataset and a paper-style PNG
(``pilotwave.plot``), and the map saved as a sweep store through the sweep engine."""

from __future__ import annotations

import html
import io
from pathlib import Path
from typing import Mapping

import numpy as np
import xarray as xr

from ..analysis import cf_attrs
from ..errors import ParameterError
from ..plot import behavior_map, velocity_map
from ..sweep import run_sweep_report
from ..sweep.access import check_store_path
from ..sweep.spec import SweepSpec
from .jobs import GATE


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


def map_png(ds: xr.Dataset, colour: str) -> io.BytesIO:
    """``ds`` (``map_dataset``) drawn as the paper's behaviour map, or as a map of |<X>|,
    the Lyapunov exponent or the period (``colour``), in PNG."""
    if colour == "behavior":
        fig = behavior_map(ds)
    else:
        var = {"speed": "sample_mean_velocity_run", "lyapunov": "lyapunov",
               "period": "period"}[colour]
        fig = velocity_map(ds, variable=var)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150)
    buf.seek(0)
    return buf


def save_store(spec: SweepSpec, path: str) -> str:
    """Run ``spec`` into the sweep store ``path`` (resumable, identical to ``pilotwave sweep``);
    the page's message (HTML) of how it went. Never raises: the server lives on."""
    try:
        check_store_path(Path(path))
        with GATE.background():
            rep = run_sweep_report(spec, path, progress=False)
        return (f"saved {html.escape(path)}: {rep.trajectories} trajectories, "
                f"{rep.computed} computed now; open it with <code>pilotwave explore "
                f"{html.escape(path)}</code>")
    except ParameterError as exc:
        return f"<b style='color:#b00020'>not saved</b>: {html.escape(str(exc))}"
    except Exception as exc:  # noqa: BLE001 - shown on the page, the server lives
        return f"<b style='color:#b00020'>not saved</b>: {html.escape(repr(exc))}"
