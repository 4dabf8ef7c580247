"""The `pilotwave sweep` / `pilotwave classify` command lines of a view (what the page shows
under "reproduce this view"): built from the sweep specification itself, so a store opened in
the page gets its command as exactly as a live map."""

from __future__ import annotations

import shlex
from typing import Mapping

from ..analysis import RunConfig, Thresholds
from ..model import get_model
from ..config import DT_OUT as DEFAULT_DT_OUT, WINDOW as DEFAULT_WINDOW
from ..solvers.presets import resolve_settings
from ..sweep import SweepSpec

POINT_ORDER = ("sigma", "r", "A", "B", "x0", "X0")


def model_options(name: str) -> list[str]:
    """``--model ...`` (with ``--wave/--modes/--decay`` and ``--disorder/--seed``) of a model
    name such as ``multimode[wave=bessel,modes=8]+disorder[kind=phase,strength=0.3,seed=7]``."""
    base, _, dis = name.partition("+disorder")
    kind, _, extra = base.partition("[")
    args = ["--model", kind]
    for item in filter(None, extra.rstrip("]").split(",")):
        k, _, v = item.partition("=")
        args += [f"--{k}", v]
    if dis:
        kw = dict(item.partition("=")[::2] for item in dis.strip("[]").split(","))
        args += ["--disorder", f"{kw['kind']}:{kw['strength']}", "--seed", kw["seed"]]
    return args


def run_options(config: RunConfig, *, sweep: bool) -> list[str]:
    """The options of everything in ``config`` that differs from the commands' defaults."""
    args = model_options(get_model(config.model).name) + ["--ic", config.ic]
    if config.perturbation:
        args += ["--perturbation", repr(config.perturbation)]
    args += ["--t-end", repr(config.t_end)]
    if config.dt_out != DEFAULT_DT_OUT:
        args += ["--dt-out", repr(config.dt_out)]
    if config.window != DEFAULT_WINDOW:
        args += ["--window", repr(config.window)]
    s = config.settings
    args += ["--preset", s.preset]
    base = resolve_settings(s.preset)
    if s.rtol != base.rtol:
        args += ["--rtol", repr(s.rtol)]
    if s.atol != base.atol:
        args += ["--atol", repr(s.atol)]
    if s.max_step is not None:
        args += ["--max-step", repr(s.max_step)]
    if not config.lyapunov:
        args.append("--no-lyapunov")
    if sweep and not config.early_exit:   # `pilotwave sweep` stops settled orbits by default
        args.append("--no-early-exit")
    return args


def _values(q: Mapping[str, float]) -> list[str]:
    return [a for k in POINT_ORDER if k in q for a in (f"--{k}", repr(float(q[k])))]


def sweep_command(spec: SweepSpec, store: str = "explore.zarr") -> str:
    """The `pilotwave sweep` command of ``spec`` writing ``store``."""
    args = ["pilotwave", "sweep"] + [a for ax in spec.axes for a in ("--vary", ax.describe())]
    args += _values(spec.fixed) + run_options(spec.config, sweep=True) + ["--store", store]
    return shlex.join(args) + _thresholds_note(spec.config)


def classify_command(config: RunConfig, point: Mapping[str, float]) -> str:
    """The `pilotwave classify --json` command of one parameter point under ``config``."""
    args = ["pilotwave", "classify"] + _values(point) + run_options(config, sweep=False)
    return shlex.join(args + ["--json"]) + _thresholds_note(config)


def _thresholds_note(config: RunConfig) -> str:
    return "" if config.thresholds == Thresholds() else \
        "  # with classifier thresholds other than the defaults (the store's attributes)"
