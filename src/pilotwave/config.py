"""Every setting of a run, in one place: the defaults, the solver settings, the classifier's
thresholds, the run configuration and the initial-condition rules.

The CLI, the paper's recipes, the sweep specification and the store read them from here; the
Python API takes one ``RunConfig`` (its keyword arguments are a convenience that builds one).
Layer (docs/architecture.md): above ``model`` (a configuration is validated against its model
names and initial conditions), below ``solvers`` and everything that runs or stores.

``SolverSettings``, the tolerance presets and ``resolve_settings`` are here; the step-size cap
that the presets switch on (``max_step_for``) is the integrator's, in ``solvers.presets``.
"""

from __future__ import annotations

import inspect
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from .errors import ParameterError, check_range
from .model import IC_KINDS, InitialCondition, Model, get_model

T_END = 2000.0           # end time of a run: the paper's
DT_OUT = 0.1             # spacing of the uniform output samples
WINDOW = 0.5             # the analysis window is the second half of the run
RING = 64                # local maxima of X kept per trajectory for the period test
N_MAXIMA_STORED = 16     # of which the last ones kept per point in a sweep (bifurcation diagrams)
PRESET = "default"       # tolerance preset (PRESETS below)
# the analysis window must span at least this many output intervals (the sample means, the
# x range and the period test need a few samples and maxima; with one sample every trajectory
# would look stationary)
MIN_WINDOW_SAMPLES = 10


PRESETS: dict[str, tuple[float, float, bool]] = {
    # name: (rtol, atol, cap the step from the linearisation?)
    "paper": (1e-3, 1e-6, False),
    "default": (1e-6, 1e-9, True),
    "reference": (1e-10, 1e-12, True),
}
DEFAULT_MAX_STEPS = 50_000_000


@dataclass(frozen=True)
class SolverSettings:
    """Resolved integrator settings. ``max_step`` None means: the preset's rule."""

    preset: str = "default"
    rtol: float = 1e-6
    atol: float = 1e-9
    linear_step_cap: bool = True
    max_step: float | None = None
    max_steps: int = DEFAULT_MAX_STEPS

    def as_attrs(self) -> dict[str, object]:
        d = asdict(self)
        d["max_step"] = "auto" if self.max_step is None else self.max_step
        d["linear_step_cap"] = int(self.linear_step_cap)
        d["method"] = "Dormand-Prince 5(4), FSAL, dense output, Kahan-compensated update"
        return {f"solver_{k}": v for k, v in d.items()}


def resolve_settings(preset: str = "default", rtol: float | None = None, atol: float | None = None,
                     max_step: float | None = None) -> SolverSettings:
    """The settings of ``preset``, with ``rtol``/``atol``/``max_step`` overriding it."""
    if isinstance(preset, SolverSettings):
        return preset
    if preset not in PRESETS:
        raise ParameterError("preset", preset, f"must be one of {', '.join(PRESETS)}")
    p_rtol, p_atol, cap = PRESETS[preset]
    rtol = p_rtol if rtol is None else check_range("rtol", rtol, gt=0.0, le=0.1)
    atol = p_atol if atol is None else check_range("atol", atol, gt=0.0)
    if rtol < 1e-14:
        raise ParameterError("rtol", rtol, "must be >= 1e-14 (below that round-off dominates)")
    if max_step is not None:
        max_step = check_range("max_step", max_step, gt=0.0)
    return SolverSettings(preset=preset, rtol=rtol, atol=atol, linear_step_cap=cap,
                          max_step=max_step)


def check_times(t_end: float, dt_out: float | None, window: float) -> tuple[float, float, float]:
    """Validate the time grid; returns (t_end, dt_out, t_window)."""
    t_end = check_range("t_end", t_end, gt=0.0)
    if dt_out is not None:
        dt_out = check_range("dt_out", dt_out, gt=0.0)
        if dt_out > t_end:
            raise ParameterError("dt_out", dt_out, f"must be <= t_end = {t_end:g}")
        if t_end / dt_out > 5e7:  # 5e7 samples of a 4-D state are 1.6 GB, allocated up front
            raise ParameterError("dt_out", dt_out, f"gives more than 5e7 samples up to t_end = "
                                 f"{t_end:g}; use a larger --dt-out")
    window = check_range("window", window, ge=0.0)
    if not window < 1.0:
        raise ParameterError("window", window, "must be in [0, 1): the fraction of the run "
                             "skipped before the analysis window starts")
    return t_end, (0.0 if dt_out is None else dt_out), window * t_end


def return_tolerance(rtol: float) -> float:
    """Return-map tolerance of the period test, tied to the integrator's rtol.

    A converged periodic orbit repeats to about the global error, a few hundred rtol at worst
    over a window of ~10^3 oscillations; 100 rtol is used, floored at 1e-5 (slowly attracting
    orbits need not converge further within t = 2000) and capped at 0.05 (at rtol 1e-3, the
    ode45 default, returns scatter by ~1e-2).
    """
    return float(min(0.05, max(1e-5, 100.0 * rtol)))


@dataclass(frozen=True)
class Thresholds:
    """Every threshold of the classifier (``analysis.classify``), each with its reason."""

    # max |X| on the window below which the particle is at rest. At rtol 1e-3 (ode45's
    # default) a stable trough sits at |X| ~ 1e-6 to 2e-5 (integrator noise); any unsteady
    # state of this system has |X| of order 0.1 or more. 1e-3 is 50x above the noise floor.
    stationary_velocity: float = 1e-3
    # Lyapunov exponent above which a non-periodic trajectory is chaotic. The window estimate
    # of a periodic or quasi-periodic orbit is |lambda| < ~0.005 (the tangent vector's O(1)
    # oscillation over a window of 1000); the paper's chaotic walkers have lambda >= ~0.05.
    chaos_lyapunov: float = 0.02
    # A non-periodic, non-chaotic (quasi-periodic) orbit that moves more than this many
    # wavelengths on the window is a runaway walker, otherwise a back-and-forth walker.
    runaway_wavelengths: float = 4.0
    # ... or whose time-mean velocity on the window exceeds this fraction of max |X|: the
    # motion is then mostly one way (a back-and-forth walker's mean velocity over a window of
    # several oscillations is ~ 0). This decides short windows, over which even a free walker
    # crosses fewer than runaway_wavelengths wavelengths, and periodic orbits in a nearly flat
    # potential (B -> 0), whose shift per period is below the return tolerance of a wavelength;
    # over the default window such walkers are runaway by the other rules anyway.
    runaway_mean_speed: float = 0.5
    # |mean velocity| of a free (B = 0 or no oscillation) walker that counts as a net drift.
    drift_velocity: float = 1e-3
    # late/early ratio of max |X| below which the motion is still decaying (a long transient).
    decay_ratio: float = 0.5
    # a steady walker has velocity oscillations below this fraction of its speed.
    steady_ripple: float = 1e-3

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            object.__setattr__(self, k, check_range(f"threshold {k}", v, ge=0.0))

    def as_attrs(self) -> dict[str, float]:
        return {f"threshold_{k}": v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class RunConfig:
    """Everything about a run except the swept/fixed physical quantities."""

    model: str | Model = "full"
    ic: str = "stationary"
    perturbation: float = 0.0
    t_end: float = T_END
    window: float = WINDOW
    dt_out: float = DT_OUT
    settings: SolverSettings = field(default_factory=resolve_settings)
    # True: the Lyapunov exponent of every trajectory (a full exponent map, ``--lyapunov all``).
    # False (default, ``--lyapunov needed``): only where the class rests on it (see
    # ``evaluate_points``); the classes are the same, the variational equations double the state
    lyapunov: bool = False
    thresholds: Thresholds = field(default_factory=Thresholds)
    # stop a trajectory once it is on a periodic orbit (return distance below a tenth of the
    # classifier's tolerance over >= 5 periods) and complete its window features from the orbit
    early_exit: bool = False

    def __post_init__(self) -> None:
        get_model(self.model)
        if not isinstance(self.settings, SolverSettings):
            raise ParameterError("settings", self.settings, "must be a SolverSettings "
                                 "(pilotwave.solvers.resolve_settings(preset, rtol, atol))")
        if not isinstance(self.thresholds, Thresholds):
            raise ParameterError("thresholds", self.thresholds, "must be a Thresholds")
        for name in ("lyapunov", "early_exit"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParameterError(name, getattr(self, name), "must be True or False")
            object.__setattr__(self, name, bool(getattr(self, name)))  # np.bool_ -> bool (JSON)
        if self.dt_out is None:
            raise ParameterError("dt_out", None, "must be a number > 0")
        InitialCondition(kind=self.ic, X0=0.0 if self.ic == "custom" else None)
        check_times(self.t_end, self.dt_out, self.window)
        if (1.0 - self.window) * self.t_end < MIN_WINDOW_SAMPLES * self.dt_out:
            raise ParameterError("window", self.window, f"leaves (1 - window) * t_end = "
                                 f"{(1.0 - self.window) * self.t_end:.3g} for the analysis, less "
                                 f"than {MIN_WINDOW_SAMPLES} output intervals dt_out = "
                                 f"{self.dt_out:g}: too short to classify")

    @property
    def t_window(self) -> float:
        return self.window * self.t_end

    def as_attrs(self) -> dict[str, object]:
        attrs: dict[str, object] = {
            "model": get_model(self.model).name, "initial_condition": self.ic,
            "perturbation": self.perturbation,
            "t_end": self.t_end, "window_fraction": self.window, "t_window": self.t_window,
            "dt_out": self.dt_out, "lyapunov_computed": int(self.lyapunov),
            "early_exit": int(self.early_exit),
            "return_tolerance": return_tolerance(self.settings.rtol),
        }
        attrs.update(self.settings.as_attrs())
        attrs.update(self.thresholds.as_attrs())
        return attrs


# ------------------------------------------------------------------ initial-condition rules
# The rules themselves are ``model.InitialCondition`` (docs/models.md); the two functions
# below are the only places a rule is built from loose values (their wording for the
# store's attributes is ``sweep.schema.IC_TEXT``).

def as_ic(ic: str | InitialCondition | None, x0: float | None = None, X0: float | None = None,
          perturbation: float = 0.0) -> InitialCondition:
    """The rule of a keyword call: an ``InitialCondition`` as is, else one built by name."""
    if isinstance(ic, InitialCondition):
        return ic
    return InitialCondition(kind=ic or "stationary", x0=x0, X0=X0, perturbation=perturbation)


def refuse_beside_config(config: object, function: Callable[..., object],
                         given: dict[str, object]) -> RunConfig:
    """``config`` checked to be a ``RunConfig`` given to ``function`` instead of its run
    keywords ``given`` (name -> value), each of which must be left at its default in
    ``function``'s signature: which of the two would win is not obvious, so neither is guessed."""
    if not isinstance(config, RunConfig):
        raise ParameterError("config", config, "must be a pilotwave.config.RunConfig")
    defaults = inspect.signature(function).parameters
    for k, v in given.items():
        default = defaults[k].default
        if not (v is default or v == default):
            raise ParameterError(k, v, "cannot be given with config= (set it in the RunConfig)")
    return config


def point_ic(config: RunConfig, x0: float | None, X0: float | None) -> InitialCondition:
    """The rule of one point of a batch or sweep (``x0``/``X0`` swept or fixed, or None)."""
    if config.ic == "custom":
        return InitialCondition("custom", x0=x0, X0=0.0 if X0 is None else X0,
                                perturbation=config.perturbation)
    if x0 is not None or X0 is not None:
        raise ParameterError("ic", config.ic, "x0/X0 can only be set (or swept) with --ic custom")
    return InitialCondition(config.ic, perturbation=config.perturbation)


__all__ = ["DT_OUT", "IC_KINDS", "MIN_WINDOW_SAMPLES", "N_MAXIMA_STORED", "PRESET",
           "PRESETS", "RING", "RunConfig", "SolverSettings", "T_END", "Thresholds", "WINDOW",
           "as_ic", "check_times", "point_ic", "refuse_beside_config", "resolve_settings",
           "return_tolerance"]
