"""The sweep specification: swept axes, fixed values, the initial-condition rule and run settings.

A specification is validated completely when it is built (``make_spec``), before any store is
touched or any trajectory integrated: every problem is a ``ParameterError`` naming the bad part.

Axes are given as ``NAME=START:STOP:N`` (``numpy.linspace(START, STOP, N)``; N = 1 means START)
or ``NAME=v1,v2,...`` (explicit values, in the order given). ``canonical()`` is the JSON-able form
stored in the ``spec`` attribute of a sweep store; two specifications are the same sweep exactly
when their canonical forms are equal.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..errors import NOT_NUMBERS, ParameterError, check_finite
from ..model import Params, get_model
from ..model.disorder import check_seed
from ..config import DT_OUT as DEFAULT_DT_OUT, T_END as DEFAULT_T_END, WINDOW as DEFAULT_WINDOW
from ..config import RunConfig, Thresholds, point_ic, refuse_beside_config
from ..points import SWEEPABLE, prepare
from ..budget import check_step_budget, with_budget
from ..solvers.presets import SolverSettings, resolve_settings

SPEC_FORMAT = "pilotwave.sweep/1"
MAX_AXES = 3
MAX_AXIS_LENGTH = 10_000_000
REQUIRED = ("sigma", "r", "A", "B")
VARY_SYNTAX = "expected NAME=START:STOP:N or NAME=v1,v2,... with NAME one of " + ", ".join(SWEEPABLE)

LONG_NAMES = {
    "A": "amplitude A of the sinusoidal force A sin(B x)",
    "B": "wavelength ratio B (potential wavenumber)",
    "sigma": "inverse dimensionless mass sigma",
    "r": "wave-memory force coefficient r",
    "x0": "initial particle position x0",
    "X0": "initial particle velocity X0",
    "seed": "disorder realisation seed (integer; with a disordered model)",
    "strength": "disorder strength S (with a disordered model)",
}


@dataclass(frozen=True, eq=False)
class Axis:
    """One swept quantity: its name and its float64 values (``linspace`` records START:STOP:N)."""

    name: str
    values: np.ndarray
    linspace: tuple[float, float, int] | None = None

    def __post_init__(self) -> None:
        v = np.array(self.values, dtype=np.float64).reshape(-1)
        v.setflags(write=False)
        object.__setattr__(self, "values", v)

    def __len__(self) -> int:
        return int(self.values.size)

    def to_json(self) -> dict[str, object]:
        if self.linspace is not None:
            start, stop, n = self.linspace
            return {"name": self.name, "start": start, "stop": stop, "n": n}
        return {"name": self.name, "values": [float(v) for v in self.values]}

    def describe(self) -> str:
        """The axis in ``--vary`` syntax."""
        if self.linspace is not None:
            start, stop, n = self.linspace
            return f"{self.name}={start!r}:{stop!r}:{n}"
        return f"{self.name}=" + ",".join(repr(float(v)) for v in self.values)


def linspace_axis(name: str, start: float, stop: float, n: int, *, text: str | None = None) -> Axis:
    """``numpy.linspace(start, stop, n)`` as an axis (n = 1 gives [start])."""
    what = text if text is not None else f"{name}={start}:{stop}:{n}"
    check_name(name, what)
    start = _finite("START", start, what)
    stop = _finite("STOP", stop, what)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise ParameterError("--vary", what, f"N = {n!r} must be an integer >= 1")
    n = int(n)
    if n < 1:
        raise ParameterError("--vary", what, f"N = {n} must be >= 1")
    if n > MAX_AXIS_LENGTH:
        raise ParameterError("--vary", what, f"N = {n} must be <= {MAX_AXIS_LENGTH}")
    values = np.linspace(start, stop, n)
    if n > 1 and np.unique(values).size < n:
        raise ParameterError("--vary", what, f"{n} points between START and STOP are not all "
                             "distinct doubles (use fewer points or a wider range)")
    return Axis(name, values, linspace=(start, stop, n))


def values_axis(name: str, values: Sequence[float] | np.ndarray, *, text: str | None = None) -> Axis:
    """Explicit values, in the order given."""
    what = text if text is not None else f"{name}={values!r}"
    check_name(name, what)
    arr = np.asarray(values, dtype=object).reshape(-1)
    if arr.size == 0:
        raise ParameterError("--vary", what, "no values given")
    if arr.size > MAX_AXIS_LENGTH:
        raise ParameterError("--vary", what, f"more than {MAX_AXIS_LENGTH} values")
    out = np.array([_finite("value", v, what) for v in arr], dtype=np.float64)
    if np.unique(out).size < out.size:
        raise ParameterError("--vary", what, "a value is given twice (each grid point once)")
    return Axis(name, out)


def parse_vary(text: str) -> Axis:
    """Parse one ``--vary`` string: ``NAME=START:STOP:N`` or ``NAME=v1,v2,...``."""
    if not isinstance(text, str):
        raise ParameterError("--vary", text, VARY_SYNTAX)
    if "=" not in text:
        raise ParameterError("--vary", text, VARY_SYNTAX + " (no '=')")
    name, _, rhs = text.partition("=")
    name, rhs = name.strip(), rhs.strip()
    if not name:
        raise ParameterError("--vary", text, VARY_SYNTAX + " (no NAME before '=')")
    check_name(name, text)
    if not rhs:
        raise ParameterError("--vary", text, f"no values after '{name}='")
    if ":" in rhs:
        parts = [p.strip() for p in rhs.split(":")]
        if len(parts) != 3:
            raise ParameterError("--vary", text, f"a range needs exactly START:STOP:N, got {len(parts)} "
                                 "part(s) separated by ':'")
        labels = ("START", "STOP", "N")
        for label, p in zip(labels, parts):
            if not p:
                raise ParameterError("--vary", text, f"{label} is missing")
        start = _number("START", parts[0], text)
        stop = _number("STOP", parts[1], text)
        if not re.fullmatch(r"[+]?\d+", parts[2]):
            raise ParameterError("--vary", text, f"N = {parts[2]!r} must be an integer >= 1")
        return linspace_axis(name, start, stop, int(parts[2]), text=text)
    items = [p.strip() for p in rhs.split(",")]
    for i, p in enumerate(items):
        if not p:
            raise ParameterError("--vary", text, f"value {i + 1} is empty")
    return values_axis(name, [_number("value", p, text) for p in items], text=text)


def as_axis(name_or_text: str | Axis, value: object = None) -> Axis:
    """An ``Axis`` from an ``Axis``, a ``--vary`` string, or a name plus one of: a string
    ``"START:STOP:N"`` / ``"v1,v2"``, a tuple ``(start, stop, n)``, a list/array of values."""
    if isinstance(name_or_text, Axis):
        return name_or_text
    if value is None:
        return parse_vary(name_or_text)
    name = name_or_text
    if isinstance(value, Axis):
        if value.name != name:
            raise ParameterError("vary", name, f"the axis given is named {value.name!r}")
        return value
    if isinstance(value, str):
        return parse_vary(f"{name}={value}")
    if isinstance(value, tuple):
        if len(value) != 3:
            raise ParameterError("vary", f"{name}={value!r}", "a tuple must be (start, stop, n); "
                                 "give explicit values as a list or array")
        return linspace_axis(name, value[0], value[1], value[2], text=f"{name}={value!r}")
    return values_axis(name, np.atleast_1d(np.asarray(value, dtype=object)), text=f"{name}={value!r}")


def check_name(name: str, text: str) -> str:
    if name in SWEEPABLE:
        return name
    hint = [s for s in SWEEPABLE if s.lower() == str(name).lower()]
    extra = f" (names are case-sensitive: did you mean {' or '.join(hint)}?)" if hint else ""
    raise ParameterError("--vary", text, f"unknown quantity {name!r}: must be one of "
                         f"{', '.join(SWEEPABLE)}{extra}")


def _number(label: str, s: str, text: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise ParameterError("--vary", text, f"{label} = {s!r} is not a number") from None
    return _finite(label, v, text)


def _finite(label: str, v: object, text: str) -> float:
    if isinstance(v, NOT_NUMBERS):
        raise ParameterError("--vary", text, f"{label} = {v!r} is not a number")
    try:
        f = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError("--vary", text, f"{label} = {v!r} is not a number") from None
    if not math.isfinite(f):
        raise ParameterError("--vary", text, f"{label} = {v!r} must be a finite number")
    return f


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A complete sweep: 1 to 3 axes (the dimensions, in this order), fixed values for every
    other quantity the model needs, and the run configuration (model, IC rule, t_end, solver
    settings, window, Lyapunov on/off, dt_out, thresholds). Build it with ``make_spec``."""

    axes: tuple[Axis, ...]
    fixed: Mapping[str, float]
    config: RunConfig = field(default_factory=RunConfig)

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @property
    def size(self) -> int:
        return int(math.prod(self.shape))

    def coords(self) -> dict[str, np.ndarray]:
        return {a.name: a.values for a in self.axes}

    def points(self, region: Sequence[slice]) -> dict[str, np.ndarray]:
        """The parameter points of a box of the grid, flattened in C order (``evaluate_points``
        input: every quantity as a 1-D array of the box's size)."""
        sub = [a.values[s] for a, s in zip(self.axes, region)]
        mesh = np.meshgrid(*sub, indexing="ij")
        n = mesh[0].size
        pts = {a.name: np.ascontiguousarray(m.reshape(-1)) for a, m in zip(self.axes, mesh)}
        for k, v in self.fixed.items():
            pts[k] = np.full(n, v, dtype=np.float64)
        return pts

    def canonical(self) -> dict[str, object]:
        """JSON-able description of everything that determines the results."""
        cfg = asdict(self.config)
        cfg["model"] = get_model(self.config.model).name   # a Model object, by its name
        return {
            "format": SPEC_FORMAT,
            "axes": [a.to_json() for a in self.axes],
            "fixed": {k: float(self.fixed[k]) for k in sorted(self.fixed)},
            "x0_rule": x0_rule(self),
            "config": cfg,
        }

    def to_json(self) -> str:
        """The canonical JSON string (sorted keys, no spaces; floats round-trip exactly)."""
        return canonical_json(self.canonical())

    def describe(self) -> str:
        grid = " x ".join(f"{a.name}: {len(a)}" for a in self.axes)
        return f"{self.size} trajectories ({grid})"


def canonical_json(obj: object) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def x0_rule(spec: SweepSpec) -> str:
    if spec.config.ic != "custom":
        return "pi/B"
    if "x0" in spec.dims:
        return "swept"
    if "x0" in spec.fixed:
        return "fixed"
    return "pi/B"


def _axes_of(vary) -> list[Axis]:
    """The swept axes of ``make_spec``'s ``vary`` (at least one, at most MAX_AXES, each once)."""
    if isinstance(vary, (str, Axis)):
        vary = [vary]
    if isinstance(vary, Mapping):
        axes = [as_axis(k, v) for k, v in vary.items()]
    else:
        axes = [as_axis(v) for v in vary]
    if not axes:
        raise ParameterError("--vary", None, "at least one swept quantity is required "
                             "(--vary NAME=START:STOP:N)")
    if len(axes) > MAX_AXES:
        raise ParameterError("--vary", " ".join(a.describe() for a in axes),
                             f"at most {MAX_AXES} swept quantities, got {len(axes)}")
    seen: set[str] = set()
    for a in axes:
        if a.name in seen:
            raise ParameterError("--vary", a.name, f"{a.name} is swept more than once")
        seen.add(a.name)
    return axes


def _fixed_values(seen: set[str], given: dict[str, float | None], ic: str) -> dict[str, float]:
    """The fixed values of ``make_spec`` (sigma, r, A, B required unless swept; x0/X0 only with
    the custom initial condition, which needs X0 fixed or swept)."""
    fixed: dict[str, float] = {}
    for name, value in given.items():
        if value is None:
            continue
        if name in seen:
            raise ParameterError(name, value, f"{name} is both swept (--vary {name}=...) and fixed "
                                 f"(--{name}); give one of them")
        fixed[name] = check_finite(name, value)
    for name in REQUIRED:
        if name not in seen and name not in fixed:
            raise ParameterError(name, None, f"is required: give --{name} VALUE or --vary {name}=...")
    uses_ic = [n for n in ("x0", "X0") if n in seen or n in fixed]
    if ic != "custom" and uses_ic:
        raise ParameterError("ic", ic, f"{uses_ic[0]} can only be set or swept with --ic custom")
    if ic == "custom" and "X0" not in seen and "X0" not in fixed:
        raise ParameterError("X0", None, "is required with --ic custom: give --X0 VALUE or --vary X0=...")
    return fixed


def make_spec(vary: Sequence[str | Axis] | Mapping[str, object], *, sigma: float | None = None,
              r: float | None = None, A: float | None = None, B: float | None = None,
              x0: float | None = None, X0: float | None = None, model: str = "full",
              ic: str = "stationary", perturbation: float = 0.0, t_end: float = DEFAULT_T_END,
              window: float = DEFAULT_WINDOW, dt_out: float = DEFAULT_DT_OUT,
              preset: str = "default", rtol: float | None = None, atol: float | None = None,
              lyapunov: bool = False, thresholds: Thresholds | None = None,
              early_exit: bool = False, max_step: float | None = None,
              max_steps: int | None = None, config: RunConfig | None = None) -> SweepSpec:
    """Build and fully validate a sweep specification.

    ``vary``: a list of ``--vary`` strings (``"A=0:2:201"``, ``"B=1,2,3"``) or ``Axis`` objects,
    or a mapping name -> ``"START:STOP:N"`` | ``"v1,v2"`` | ``(start, stop, n)`` | list/array of
    values. The other keywords are the fixed values (sigma, r, A, B required unless swept; x0, X0
    only with ``ic="custom"``, which needs X0 fixed or swept; x0 defaults to pi/B per point) and
    the run settings (``preset``, overridden by ``rtol``/``atol``/``max_step``; ``early_exit`` stops settled
    periodic orbits, see ``RunConfig``). ``config``: a ``RunConfig`` instead of those run
    keywords (model, ic, perturbation, t_end, window, dt_out, preset/rtol/atol/max_step/max_steps,
    lyapunov, thresholds, early_exit; giving one of them too is refused).
    """
    if config is not None:
        run_keywords = dict(model=model, ic=ic, perturbation=perturbation, t_end=t_end,
                            window=window, dt_out=dt_out, preset=preset, rtol=rtol, atol=atol,
                            lyapunov=lyapunov, thresholds=thresholds, early_exit=early_exit,
                            max_step=max_step, max_steps=max_steps)
        refuse_beside_config(config, make_spec, run_keywords)
        ic = config.ic
    axes = _axes_of(vary)
    seen = {a.name for a in axes}
    fixed = _fixed_values(seen, {"sigma": sigma, "r": r, "A": A, "B": B, "x0": x0, "X0": X0},
                          ic)
    # floats throughout, so that the canonical JSON does not depend on 300 vs 300.0
    if config is None:
        settings = with_budget(resolve_settings(preset, rtol, atol, max_step), max_steps)
        config = RunConfig(model=model, ic=ic,
                           perturbation=check_finite("perturbation", perturbation),
                           t_end=check_finite("t_end", t_end), window=check_finite("window", window),
                           dt_out=check_finite("dt_out", dt_out), settings=settings,
                           lyapunov=lyapunov,
                           thresholds=Thresholds() if thresholds is None else thresholds,
                           early_exit=early_exit)
    else:
        config = replace(config, perturbation=check_finite("perturbation", config.perturbation),
                         t_end=check_finite("t_end", config.t_end),
                         window=check_finite("window", config.window),
                         dt_out=check_finite("dt_out", config.dt_out))
    spec = SweepSpec(axes=tuple(axes), fixed=dict(sorted(fixed.items())), config=config)
    check_points(spec)
    return spec


def check_points(spec: SweepSpec) -> None:
    """Validate every point of the grid up front, without building the grid.

    Every constraint on a point (sigma > 0, r >= 0, A >= 0, B >= 0, B > 0 where pi/B is the
    initial position, r > 1 (full) or r > e (low-memory) for the walker IC, disorder strength
    >= 0) is a bound on one quantity, so it holds on the whole grid iff it holds at the corners of
    the box spanned by each axis's minimum and maximum. The corners go through the same
    ``points.prepare`` (the model and the configuration) as the integration. A seed axis is also checked value by value (integers).
    """
    extremes = [sorted({float(a.values.min()), float(a.values.max())}) for a in spec.axes]
    corners = list(itertools.product(*extremes))
    model = get_model(spec.config.model)
    for c in corners:  # one point at a time, with Python floats: messages like "B = 0.0 ..."
        q = dict(spec.fixed) | {a.name: c[i] for i, a in enumerate(spec.axes)}
        params = Params(q["sigma"], q["r"], q["A"], q["B"])
        model.initial_state(params, point_ic(spec.config, q.get("x0"), q.get("X0")))
    pts = {a.name: np.array([c[i] for c in corners]) for i, a in enumerate(spec.axes)}
    for k, v in spec.fixed.items():
        pts[k] = np.full(len(corners), v)
    H = prepare(pts, spec.config)[3]
    # the step budget at the corners (an estimate for the grid: the cap varies with the point)
    check_step_budget(spec.config.t_end, float(np.min(H)), spec.config.settings)
    # a seed is an integer: not a bound, so every value of a seed axis is checked (prepare has
    # already refused seed/strength axes on a model without disorder)
    for a in spec.axes:
        if a.name == "seed":
            for v in a.values:
                check_seed(float(v))


def spec_from_json(text: str) -> SweepSpec:
    """The specification recorded in a store's ``spec`` attribute (the inverse of ``to_json``;
    raises ``ParameterError`` unless it reproduces ``text``'s canonical form exactly)."""
    try:
        d = json.loads(text)
        if d.get("format") != SPEC_FORMAT:
            raise ValueError(f"format {d.get('format')!r}, expected {SPEC_FORMAT!r}")
        axes = tuple(linspace_axis(a["name"], a["start"], a["stop"], a["n"]) if "n" in a
                     else values_axis(a["name"], a["values"]) for a in d["axes"])
        cfg = d["config"]
        config = RunConfig(model=cfg["model"], ic=cfg["ic"], perturbation=cfg["perturbation"],
                           t_end=cfg["t_end"], window=cfg["window"], dt_out=cfg["dt_out"],
                           settings=SolverSettings(**cfg["settings"]), lyapunov=cfg["lyapunov"],
                           thresholds=Thresholds(**cfg["thresholds"]),
                           early_exit=cfg["early_exit"])
        spec = SweepSpec(axes=axes, fixed=dict(sorted(d["fixed"].items())), config=config)
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ParameterError("spec", None, f"attribute is not a readable sweep specification "
                             f"({' '.join(str(exc).split())[:160]})") from None
    if spec.to_json() != canonical_json(d):
        raise ParameterError("spec", None, "attribute does not describe a sweep this version "
                             "reproduces exactly")
    return spec
