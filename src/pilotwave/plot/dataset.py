"""A sweep Dataset, read for plotting: its swept dimensions, one slice of it, the orientation
of a map, the fixed parameters, cell edges, class codes and speeds (``plot.maps`` draws them).

The layout of a sweep Dataset is described in ``plot.maps``; orientation rules there too.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ..analysis.classify import Behavior
from .style import ic_kind, not_computed_handle, param_text

SWEPT = ("A", "B", "sigma", "r", "x0", "X0")
PARAMS = ("A", "B", "sigma", "r")
# the higher the rank, the more a quantity belongs on the vertical axis (see plot.maps)
VERTICAL_RANK = {"X0": 5, "r": 4, "A": 3, "sigma": 2, "B": 1, "x0": 0}
EXTRA_DIMS = ("maximum",)
VELOCITY_VARIABLE = "sample_mean_velocity_run"


def clean(ds: xr.Dataset) -> xr.Dataset:
    """Drop the store's bookkeeping (anything along a ``chunk`` dimension)."""
    if "chunk" in ds.dims:
        ds = ds.drop_dims("chunk")
    return ds


def swept_dims(ds: xr.Dataset) -> list[str]:
    """The swept dimensions, in storage order."""
    if "behavior" in ds:
        dims = list(ds["behavior"].dims)
    elif isinstance(ds.attrs.get("swept"), str):
        dims = ds.attrs["swept"].split()
    else:
        dims = [d for d in ds.dims if d not in EXTRA_DIMS and d != "chunk"]
    return [d for d in dims if d not in EXTRA_DIMS and d != "chunk"]


def reduce(ds: xr.Dataset, ndim: int, select: Mapping[str, float] | None = None,
           keep: tuple[str | None, ...] = ()) -> tuple[xr.Dataset, list[str]]:
    """Cut ``ds`` down to ``ndim`` swept dimensions.

    ``select`` picks the nearest coordinate value along the given dims; remaining surplus dims
    (not in ``keep``) take their first value. Returns the cut dataset and its swept dims.
    """
    ds = clean(ds)
    dims = swept_dims(ds)
    if select:
        for name, value in select.items():
            if name not in dims:
                raise ValueError(f"select: {name!r} is not a swept dimension ({', '.join(dims)})")
            if name in keep:
                raise ValueError(f"select: {name!r} is plotted on an axis, it cannot be selected")
            ds = ds.sel({name: value}, method="nearest")
        dims = [d for d in dims if d not in select]
    wanted = [k for k in keep if k is not None]
    for k in wanted:
        if k not in dims:
            raise ValueError(f"{k!r} is not a swept dimension of this dataset "
                             f"(swept: {', '.join(dims) or 'none'})")
    if len(dims) < ndim:
        raise ValueError(f"this figure needs {ndim} swept dimension(s), the dataset has "
                         f"{len(dims)} ({', '.join(dims) or 'none'})")
    if len(wanted) > ndim:
        raise ValueError(f"this figure has {ndim} axis/axes, got {', '.join(wanted)}")
    remaining = [d for d in dims if d not in wanted]
    surplus = remaining[ndim - len(wanted):]      # the trailing dims: their first slice
    for d in surplus:
        ds = ds.isel({d: 0})
    return ds, [d for d in dims if d not in surplus]


def orient(dims: list[str], x: str | None, y: str | None) -> tuple[str, str]:
    """(horizontal, vertical) dims of a 2-D map, the paper's orientation unless given."""
    if x is not None and y is not None:
        if x == y:
            raise ValueError("x and y must be different dimensions")
        return x, y
    if x is not None:
        return x, next(d for d in dims if d != x)
    if y is not None:
        return next(d for d in dims if d != y), y
    a, b = dims[:2]
    return (a, b) if VERTICAL_RANK.get(b, -1) >= VERTICAL_RANK.get(a, -1) else (b, a)


def value(ds: xr.Dataset, name: str) -> float | None:
    """A fixed quantity: a scalar coordinate (after ``select``) or an attribute; else None."""
    if name in ds.coords and ds[name].ndim == 0:
        return float(ds[name])
    v = ds.attrs.get(name)
    if v is None:
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


NONNEGATIVE = ("A", "B", "sigma", "r")


def edges(c: np.ndarray, name: str | None = None) -> np.ndarray:
    """Cell edges around coordinate values (midpoints; the ends mirrored; any spacing).

    For a quantity that cannot be negative (A, B, sigma, r) the outer edges stop at 0.
    """
    c = np.asarray(c, dtype=float)
    if c.size == 1:
        half = 0.5 if c[0] == 0 else 0.05 * abs(c[0])
        e = np.array([c[0] - half, c[0] + half])
    else:
        mid = 0.5 * (c[:-1] + c[1:])
        e = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    if name in NONNEGATIVE and np.all(c >= 0):
        e = np.maximum(e, 0.0)
    return e


def fixed_text(ds: xr.Dataset, axes: tuple[str, ...], model: bool = True) -> str:
    """Title: the fixed parameters, the initial condition and (``model``) the model."""
    vals = {n: value(ds, n) for n in SWEPT if n not in axes}
    text = param_text({k: v for k, v in vals.items() if v is not None},
                      names=("A", "B", "sigma", "r", "x0", "X0"))
    ic = ic_kind(ds.attrs)
    parts = [text] if text else []
    if ic:
        parts.append(f"IC {ic}")
    label = model_label(str(ds.attrs.get("model", "full"))) if model else ""
    if label:
        parts.append(label)
    return "; ".join(parts)


def model_label(name: str) -> str:
    """A short title for a model name: '' for eq. (3) (the default), 'low-memory model', the
    wave form of a multi-mode model in mathtext, plus the disorder if any (read from the model
    the name rebuilds, not from the string)."""
    model = model_of(name)
    base = getattr(model, "base", None) or model    # a DisorderedModel carries its clean model
    spec = getattr(base, "spectrum", None)
    wave = getattr(spec, "wave", "")
    if base.name == "full":
        text = ""
    elif base.name == "lowmemory":
        text = "low-memory model"
    elif wave == "sin":
        text = r"$W = \cos x$"
    elif wave == "bessel":
        text = rf"$W = J_0(x)$, {spec.modes} modes"
    elif wave == "bessel-gauss":
        text = (rf"$W = J_0(x)\,e^{{-(x/\delta)^2}}$, $\delta = {spec.decay / math.pi:.3g}\pi$"
                f", {spec.modes} modes")
    else:
        text = base.name
    if base is not model:
        extra = f"{model.kind} disorder S = {model.strength:g}, seed {model.seed}"
        text = f"{text}, {extra}" if text else extra
    return text


def behavior_codes(da: xr.DataArray) -> np.ma.MaskedArray:
    """Class codes as a float masked array; unknown codes (uncomputed cells) masked."""
    vals = np.asarray(da.values, dtype=float)
    flags = da.attrs.get("flag_values")
    allowed = np.asarray(flags if flags is not None else [b.value for b in Behavior], dtype=float)
    return np.ma.masked_array(vals, mask=~np.isin(vals, allowed))


def missing_handles(codes: np.ma.MaskedArray) -> list[Any]:
    """The "not computed" legend entry when some cells have no class yet."""
    return [not_computed_handle()] if np.ma.getmaskarray(codes).any() else []


@functools.lru_cache(maxsize=32)
def model_of(name: str) -> Any:
    """The model a stored name rebuilds (``model.get_model``), cached: a multi-mode spectrum
    takes a quadrature to build."""
    from ..model import get_model   # here: plotting a store needs no model until asked

    return get_model(name)


def free_speed(ds: xr.Dataset, r: Any) -> np.ndarray:
    """The free walker's speed u*(r) of the dataset's model, elementwise (NaN where there is
    none): sqrt(r - 1) for eq. (3); for another model the velocity of its ``walker``
    initial condition (the low-memory root of v = (r/e) sin v, a wave form's own walker)."""
    r = np.asarray(r, dtype=float)
    name = str(ds.attrs.get("model", "full"))
    if name == "full":
        return np.sqrt(np.where(r > 1.0, r - 1.0, np.nan))
    from ..errors import ParameterError
    from ..model import InitialCondition, Params

    model, walker = model_of(name), InitialCondition("walker")
    B = value(ds, "B") or 1.0

    def one(rv: float) -> float:
        try:
            return abs(float(model.initial_state(Params(1.0, rv, 0.0, B), walker)[1]))
        except (ParameterError, ValueError, ArithmeticError):
            return math.nan

    return np.vectorize(one, otypes=[float])(r)


def speed_symbol(ds: xr.Dataset) -> str:
    """TeX of the free walking speed: sqrt(r-1) for eq. (3), u^* for another model."""
    return r"\sqrt{r-1}" if str(ds.attrs.get("model", "full")) == "full" else "u^*"


def speed(ds: xr.Dataset, variable: str, normalise: bool) -> xr.DataArray:
    """|variable|, divided by the free-walking speed u* (sqrt(r-1) for eq. 3) when
    ``normalise``."""
    if variable not in ds:
        raise ValueError(f"the dataset has no variable {variable!r}")
    out = abs(ds[variable].astype(float))
    if normalise:
        if "r" in out.dims:
            free = xr.DataArray(free_speed(ds, ds["r"].values), coords={"r": ds["r"]},
                                dims=("r",))
        else:
            r = value(ds, "r")
            if r is None:
                raise ValueError("normalise=True needs r (a fixed attribute or a swept dim)")
            free = float(free_speed(ds, r))
            if not math.isfinite(free):
                raise ValueError(f"normalise=True needs a free walker (for eq. 3 r > 1, "
                                 f"speed sqrt(r-1)); r = {r:g}")
        out = out / free
    return out


def speed_label(variable: str, normalise: bool, ds: xr.Dataset | None = None) -> str:
    if variable.startswith("sample_mean_velocity"):
        base = r"|\langle X \rangle|"
    else:
        escaped = variable.replace("_", r"\_")
        base = rf"|\mathrm{{{escaped}}}|"
    symbol = speed_symbol(ds) if ds is not None else r"\sqrt{r-1}"
    return f"${base}/{symbol}$" if normalise else f"${base}$"
