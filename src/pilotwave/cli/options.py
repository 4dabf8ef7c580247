"""Option declarations shared by the commands (one definition each, docs/cli.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ParameterError

_PARAM_HELP = {"sigma": "inverse dimensionless mass sigma (> 0)",
               "r": "wave-memory force coefficient r (>= 0)",
               "A": "sinusoidal force amplitude A (>= 0)",
               "B": "wavelength ratio B (> 0 where pi/B is used)"}
# optional where a sweep may vary them instead (``sweep``)
Sigma = Annotated[Optional[float], typer.Option("--sigma", help=_PARAM_HELP["sigma"])]
R = Annotated[Optional[float], typer.Option("--r", help=_PARAM_HELP["r"])]
A = Annotated[Optional[float], typer.Option("--A", help=_PARAM_HELP["A"])]
B = Annotated[Optional[float], typer.Option("--B", help=_PARAM_HELP["B"])]
# required (marked so in --help) for the commands that run one point (simulate, classify, animate)
SigmaRequired = Annotated[float, typer.Option("--sigma", help=_PARAM_HELP["sigma"])]
RRequired = Annotated[float, typer.Option("--r", help=_PARAM_HELP["r"])]
ARequired = Annotated[float, typer.Option("--A", help=_PARAM_HELP["A"])]
BRequired = Annotated[float, typer.Option("--B", help=_PARAM_HELP["B"])]
Model = Annotated[str, typer.Option("--model", help="full (eq. 3), lowmemory (eqs. 7-8) or multimode (eq. 2, --wave)")]
IC = Annotated[str, typer.Option("--ic", help="stationary | walker | custom")]
X0pos = Annotated[Optional[float], typer.Option("--x0", help="initial position (custom IC; default pi/B)")]
X0vel = Annotated[Optional[float], typer.Option("--X0", help="initial velocity (custom IC: (x0, X0, X0, X0^2))")]
Perturbation = Annotated[float, typer.Option("--perturbation", help="offset added to the initial X")]
TEnd = Annotated[float, typer.Option("--t-end", help="end time of the integration")]
DtOut = Annotated[float, typer.Option("--dt-out", help="spacing of the uniform output grid")]
Preset = Annotated[str, typer.Option("--preset", help="paper (ode45 defaults) | default | reference")]
Rtol = Annotated[Optional[float], typer.Option("--rtol", help="relative tolerance (overrides the preset)")]
Atol = Annotated[Optional[float], typer.Option("--atol", help="absolute tolerance (overrides the preset)")]
MaxStep = Annotated[Optional[float], typer.Option("--max-step", help="largest step size")]
MaxSteps = Annotated[Optional[int], typer.Option("--max-steps", help="step budget per trajectory (default 5e7); a run that spends it is 'failed'")]
Window = Annotated[float, typer.Option("--window", help="fraction of the run before the analysis window")]
Json = Annotated[bool, typer.Option("--json", help="print one JSON object on stdout")]
Lyapunov = Annotated[str, typer.Option("--lyapunov", help="where to compute the largest Lyapunov exponent: needed (only for trajectories whose class rests on it; lyapunov_computed says which) | all (every trajectory: a full exponent map; the classes are the same)")]
NoLyapunov = Annotated[bool, typer.Option("--no-lyapunov", hidden=True, help="the same as --lyapunov needed (the default)")]


def lyapunov_everywhere(lyapunov: str, no_lyapunov: bool = False) -> bool:
    """``--lyapunov needed|all`` as ``RunConfig.lyapunov`` (True: all)."""
    if lyapunov not in ("needed", "all"):
        raise ParameterError("--lyapunov", lyapunov, "must be needed or all")
    if no_lyapunov and lyapunov == "all":
        raise ParameterError("--no-lyapunov", True, "contradicts --lyapunov all")
    return lyapunov == "all"
EarlyExit = Annotated[Optional[bool], typer.Option("--early-exit/--no-early-exit", show_default=False, help="stop trajectories settled on a periodic orbit and complete their features from the orbit (the default, except with --lyapunov all: no class changed in 14,000 cells sampled from the full-resolution maps, docs/architecture.md); --no-early-exit integrates every trajectory to t_end")]


def early_exit_choice(early_exit: Optional[bool], lyapunov_all: bool = False) -> bool:
    """``--early-exit/--no-early-exit`` as ``RunConfig.early_exit``: on unless the run asks for
    every trajectory's exponent (an orbit stopped early carries none)."""
    if early_exit is None:
        return not lyapunov_all
    if early_exit and lyapunov_all:
        raise ParameterError("--early-exit", True, "contradicts --lyapunov all (an orbit "
                             "stopped early has no Lyapunov exponent); give one of them")
    return early_exit
SamplesOut = Annotated[Optional[Path], typer.Option("--out", help="write the samples: .nc, .csv or .zarr")]
OverwriteOut = Annotated[bool, typer.Option("--overwrite", help="replace an existing --out file (never a sweep store)")]
TrajectoryPlot = Annotated[Optional[Path], typer.Option("--plot", help="write a space-time + velocity figure (.png, .pdf, .svg)")]


def params_from(sigma: float | None, r: float | None, A: float | None, B: float | None):
    """Params from the four options; a missing one is a named error."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..model import Params

    for name, value in (("sigma", sigma), ("r", r), ("A", A), ("B", B)):
        if value is None:
            raise ParameterError(name, None, f"is required (--{name})")
    return Params(sigma, r, A, B)


Wave = Annotated[Optional[str], typer.Option("--wave", help="multimode wave form: sin | bessel | bessel-gauss")]
Modes = Annotated[Optional[int], typer.Option("--modes", help="multimode: number of wavenumbers M")]
Decay = Annotated[Optional[float], typer.Option("--decay", help="bessel-gauss: spatial decay length delta")]
Disorder = Annotated[Optional[str], typer.Option("--disorder", help="disordered potential: phase:S or depth:S")]
Seed = Annotated[Optional[int], typer.Option("--seed", help="disorder realisation (with --disorder)")]


MODEL_NAMES = ("full", "lowmemory", "multimode")


def model_spec(model: str, wave: str | None = None, modes: int | None = None,
               decay: float | None = None, disorder: str | None = None,
               seed: int | None = None) -> str:
    """The model name that ``pilotwave.model.get_model`` resolves, from the CLI options.

    ``--model multimode --wave bessel --modes 32`` becomes ``multimode[wave=bessel,modes=32]``;
    ``--disorder phase:0.3 --seed 7`` appends ``+disorder[kind=phase,strength=0.3,seed=7]``.
    The model is built once here so that bad values fail before any work starts.
    """
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..model import get_model

    if model not in MODEL_NAMES:
        raise ParameterError("model", model, f"must be one of {', '.join(MODEL_NAMES)} "
                             "(multimode takes --wave, --modes, --decay; any of them --disorder)")
    if model != "multimode":
        for name, value in (("wave", wave), ("modes", modes), ("decay", decay)):
            if value is not None:
                raise ParameterError(name, value, "is only used with --model multimode")
        spec = model
    else:
        items = [f"{k}={v}" for k, v in (("wave", wave), ("modes", modes), ("decay", decay))
                 if v is not None]
        spec = "multimode" + (f"[{','.join(items)}]" if items else "")
    if disorder is not None:
        from ..model.disorder import parse_disorder

        kind, strength = parse_disorder(disorder)
        spec += f"+disorder[kind={kind},strength={strength!r},seed={0 if seed is None else seed}]"
    elif seed is not None:
        raise ParameterError("seed", seed, "is only used with --disorder")
    get_model(spec)
    return spec
