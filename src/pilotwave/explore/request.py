"""What the page asks for: the form's text fields, checked and turned into a sweep specification.

The page sends every field as text (a bad number must reach us to be named, not be dropped by
the browser). ``parse_form`` returns either a ``MapRequest`` or one message per bad field; the
checks beyond the form's own (ranges of the physical parameters, the initial-condition rules)
are those of ``pilotwave.sweep.make_spec``, so the page accepts exactly what `pilotwave sweep`
accepts, and a ``MapRequest`` *is* a sweep (``spec()``, ``sweep_command()``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from ..config import T_END
from ..errors import ParameterError
from ..sweep import SweepSpec, make_spec
from .command import sweep_command
from .command import classify_command

AXES = ("A", "B", "sigma", "r", "x0", "X0")        # what a map can have on its axes
PARAMETERS = ("A", "B", "sigma", "r")              # always needed (swept or fixed)
MODELS = ("full", "lowmemory", "multimode")
WAVES = ("sin", "bessel", "bessel-gauss")
ICS = ("stationary", "walker", "custom")
PRESETS = ("paper", "default", "reference")
COLOURS = ("behavior", "speed", "lyapunov", "period")
MAX_RESOLUTION = 256                               # points per axis (256 x 256 = 65,536 cells)
MAX_T_END = 1e5                                    # a page request, not a batch run
MAX_MODES = 256                                    # multimode: 2M + 2 state variables

# the page's starting point: Fig. 3(d)'s (sigma, r) = (8, 15) on an (A, B) map, ode45 settings
DEFAULTS: dict[str, str] = {
    "model": "full", "wave": "", "modes": "", "decay": "", "ic": "stationary",
    "x_axis": "B", "x_min": "0.05", "x_max": "10", "y_axis": "A", "y_min": "0", "y_max": "2",
    "resolution": "64", "A": "1", "B": "5", "sigma": "8", "r": "15", "x0": "", "X0": "0",
    "t_end": f"{T_END:g}", "preset": "paper", "colour": "behavior",
}


@dataclass(frozen=True)
class AxisRange:
    """One axis of the map: ``n`` points from ``lo`` to ``hi`` (``numpy.linspace``)."""

    name: str
    lo: float
    hi: float
    n: int

    def vary(self) -> str:
        """The axis in ``--vary`` syntax (the exact doubles: ``repr`` round-trips)."""
        return f"{self.name}={self.lo!r}:{self.hi!r}:{self.n}"


@dataclass(frozen=True)
class MapRequest:
    """A checked map request: everything that determines the map's numbers (not its colours)."""

    model: str                      # a model spec, e.g. ``full`` or ``multimode[wave=bessel]``
    ic: str
    x: AxisRange                    # horizontal
    y: AxisRange                    # vertical
    fixed: Mapping[str, float] = field(default_factory=dict)
    t_end: float = T_END
    preset: str = "paper"

    def spec(self) -> SweepSpec:
        """The sweep of this map (dimensions (x, y); raises ``ParameterError``)."""
        return make_spec([self.x.vary(), self.y.vary()], model=self.model, ic=self.ic,
                         t_end=self.t_end, preset=self.preset, early_exit=True,
                         **dict(self.fixed))   # as `pilotwave sweep` does by default

    def sweep_command(self, store: str = "explore.zarr") -> str:
        """The `pilotwave sweep` command that computes this map into ``store``."""
        return sweep_command(self.spec(), store)

    def classify_command(self, point: Mapping[str, float]) -> str:
        """The `pilotwave classify` command of one cell (``point``: the two axis values)."""
        return classify_command(self.spec().config, dict(self.fixed) | dict(point))


def _number(form: Mapping[str, str], name: str, errors: dict[str, str]) -> float | None:
    text = str(form.get(name, "")).strip()
    if not text:
        errors[name] = "empty: a number is needed"
        return None
    try:
        v = float(text)
    except ValueError:
        errors[name] = f"{text!r} is not a number"
        return None
    if not math.isfinite(v):
        errors[name] = f"{text} is not a finite number"
        return None
    return v


def _choice(form: Mapping[str, str], name: str, allowed: tuple[str, ...],
            errors: dict[str, str]) -> str:
    v = str(form.get(name, DEFAULTS.get(name, ""))).strip()
    if v not in allowed:
        errors[name] = f"must be one of {', '.join(allowed)}"
    return v


def parse_form(form: Mapping[str, str]) -> tuple[MapRequest | None, dict[str, str]]:
    """The request of the page's fields, or None and a message per bad field."""
    errors: dict[str, str] = {}
    model = _choice(form, "model", MODELS, errors)
    ic = _choice(form, "ic", ICS, errors)
    preset = _choice(form, "preset", PRESETS, errors)
    names = [_choice(form, f"{a}_axis", AXES, errors) for a in "xy"]
    if not errors.get("x_axis") and names[0] == names[1]:
        errors["y_axis"] = "must differ from the horizontal axis"
    n = None
    text = str(form.get("resolution", "")).strip()
    if not text.isdigit() or not 1 <= int(text) <= MAX_RESOLUTION:
        errors["resolution"] = f"must be a whole number from 1 to {MAX_RESOLUTION}"
    else:
        n = int(text)
    ranges = []
    for a, name in zip("xy", names):
        lo, hi = _number(form, f"{a}_min", errors), _number(form, f"{a}_max", errors)
        if lo is not None and hi is not None and not lo < hi:
            errors[f"{a}_max"] = f"must be above the minimum {lo:g} (an empty range)"
        ranges.append((lo, hi))
    fixed: dict[str, float] = {}
    needed = [p for p in PARAMETERS if p not in names]
    if ic == "custom":
        needed += [p for p in ("X0",) if p not in names]
        if "x0" not in names and str(form.get("x0", "")).strip():   # blank x0: pi/B per point
            needed.append("x0")
    for p in needed:
        v = _number(form, p, errors)
        if v is not None:
            fixed[p] = v
    t_end = _number(form, "t_end", errors)
    if t_end is not None and not 0 < t_end <= MAX_T_END:
        errors["t_end"] = f"must be in (0, {MAX_T_END:g}]"
    wave_opts = _model_options(form, model, errors)
    if errors:
        return None, errors
    axes = [AxisRange(name, lo, hi, n) for name, (lo, hi) in zip(names, ranges)]
    req = MapRequest(model + wave_opts, ic, axes[0], axes[1], fixed, t_end, preset)
    try:
        req.spec()
    except ParameterError as exc:
        return None, {field_of(exc.name, names): str(exc)}
    return req, {}


def _model_options(form: Mapping[str, str], model: str, errors: dict[str, str]) -> str:
    """``[wave=...,modes=...,decay=...]`` of a multimode model ('' for the others)."""
    if model != "multimode":
        return ""
    items = []
    wave = str(form.get("wave", "")).strip()
    if wave:
        if wave not in WAVES:
            errors["wave"] = f"must be one of {', '.join(WAVES)}"
        items.append(f"wave={wave}")
    modes = str(form.get("modes", "")).strip()
    if modes:
        if not modes.isdigit() or not 1 <= int(modes) <= MAX_MODES:
            errors["modes"] = f"must be a whole number from 1 to {MAX_MODES}"
        items.append(f"modes={modes}")
    if str(form.get("decay", "")).strip():
        d = _number(form, "decay", errors)
        items.append(f"decay={d!r}")
    return f"[{','.join(items)}]" if items else ""


def field_of(name: str, axes: list[str]) -> str:
    """The form field a ``ParameterError`` of ``make_spec`` is about."""
    name = name.lstrip("-")
    if name in axes:
        return "xy"[axes.index(name)] + "_min"
    if name in ("vary", "point", "points", "params"):
        return "x_min"
    if name in ("wave", "modes", "decay", "model"):
        return name
    return name if name in DEFAULTS else "model"
