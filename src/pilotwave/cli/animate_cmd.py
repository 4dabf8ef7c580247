"""`pilotwave animate`: the particle riding its wave field over the potential."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..config import PRESET, T_END
from . import options as o
from .app import app


@app.command()
def animate(
    out: Annotated[Path, typer.Option("--out", help="animation file: .gif (Pillow) or .mp4 (ffmpeg)")],
    sigma: o.SigmaRequired, r: o.RRequired, A: o.ARequired, B: o.BRequired,
    ic: o.IC = "stationary", x0: o.X0pos = None, X0: o.X0vel = None,
    perturbation: o.Perturbation = 0.0, t_end: o.TEnd = T_END,
    t_start: Annotated[Optional[float], typer.Option("--t-start", help="first frame time (default t_end - 50)")] = None,
    frames: Annotated[int, typer.Option("--frames", help="number of frames")] = 200,
    fps: Annotated[int, typer.Option("--fps", help="frames per second")] = 20,
    preset: o.Preset = PRESET,
    model: Annotated[str, typer.Option("--model", help="full (eq. 3): the only model whose state holds the wave field")] = "full",
) -> None:
    """Animate x_d(t) and the wave field h(x, t) (full model, W = cos)."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..errors import ParameterError
    from ..model import get_model
    from ..plot.animate import animate as run
    from ..plot.animate import check_frames
    from ..simulation import as_ic, simulate
    from ..sweep.progress import COMPILING, on_compile

    if get_model(model).name != "full":
        raise ParameterError("model", model, "animate draws the wave field h(x, t), which only the "
                             "full model's state (x, X, Y, Z) determines")
    check_frames(frames, fps)
    params = o.params_from(sigma, r, A, B)
    with on_compile(lambda: _say(f"{COMPILING}; later runs load them from the disk cache"),
                    lambda s: _say(f"kernels compiled in {s:.0f} s")):
        ds = simulate(params, as_ic(ic, x0, X0, perturbation), t_end=t_end,
                      dt_out=min(0.05, t_end / 10), preset=preset)
    lo = max(0.0, t_end - 50.0) if t_start is None else t_start
    typer.echo(str(run(ds, out, frames=frames, fps=fps, t_range=(lo, t_end), progress=True)))


def _say(text: str) -> None:
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    import sys

    sys.stderr.write(f"pilotwave animate: {text}\n")
    sys.stderr.flush()
