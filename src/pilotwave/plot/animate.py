"""Animation: the particle riding its wave field h(x, t) over the sinusoidal potential.

Frame by frame, from a ``simulate`` Dataset of the full model: the wave field
h(x, t) = [(r - Z) cos(x - x_d) - Y sin(x - x_d)] / r (``pilotwave.model.full.wave_field``) in a
window that follows the particle, the potential U(x) = (A/B) cos(Bx) below it, and the particle.
GIF through Pillow (no external binary); MP4 needs ffmpeg on the PATH.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg

from ..analysis.classify import COLORS, Behavior
from ..errors import ParameterError, check_range
from ..model.full import wave_field
from .style import new_figure
from ..sweep.progress import make_progress

WAVE_COLOR = COLORS[Behavior.stationary]
POTENTIAL_COLOR = COLORS[Behavior.back_and_forth]


def frame_times(ds: xr.Dataset, frames: int, t_range: tuple[float, float] | None) -> np.ndarray:
    """Indices of the samples shown, ``frames`` of them evenly over ``t_range``."""
    t = ds["time"].values
    lo, hi = (t[0], t[-1]) if t_range is None else t_range
    if not (t[0] <= lo < hi <= t[-1] + 1e-9):
        raise ParameterError("t_range", (lo, hi), f"must lie inside [{t[0]:g}, {t[-1]:g}] with start < end")
    want = np.linspace(lo, hi, frames)
    return np.clip(np.searchsorted(t, want), 0, t.size - 1)


MAX_FRAMES = 10_000   # 10,000 frames of 7 x 3.6 in at 100 dpi: minutes to draw, ~100 MB of GIF
MAX_FPS = 120


def check_frames(frames: object, fps: object) -> tuple[int, int]:
    """``frames`` in [2, MAX_FRAMES] and ``fps`` in (0, MAX_FPS], as ints (checked before the
    trajectory is integrated)."""
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) \
            or not 2 <= frames <= MAX_FRAMES:
        raise ParameterError("frames", frames, f"must be an integer from 2 to {MAX_FRAMES}")
    if isinstance(fps, bool):
        raise ParameterError("fps", fps, f"must be a number in (0, {MAX_FPS}]")
    return int(frames), int(check_range("fps", fps, gt=0.0, le=float(MAX_FPS)))


def animate(ds: xr.Dataset, out: str | Path, *, frames: int = 200, fps: int = 20,
            t_range: tuple[float, float] | None = None, half_width: float | None = None,
            progress: bool = False) -> Path:
    """Write the animation of a full-model trajectory to ``out`` (.gif or .mp4);
    ``progress``: a bar of the frames written, on stderr when it is a terminal."""
    out = Path(out)
    if out.suffix not in (".gif", ".mp4"):
        raise ParameterError("out", str(out), "must end in .gif or .mp4")
    if not all(v in ds for v in ("x", "X", "Y", "Z")):
        raise ParameterError("model", ds.attrs.get("model"), "animation needs the full model (x, X, Y, Z)")
    frames, fps = check_frames(frames, fps)
    if out.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ParameterError("out", str(out), "MP4 needs ffmpeg on the PATH; write a .gif instead")
    A, B, r = float(ds.attrs["A"]), float(ds.attrs["B"]), float(ds.attrs["r"])
    idx = frame_times(ds, int(frames), t_range)
    if half_width is None:
        half_width = max(3.0 * math.pi, 2.0 * math.pi / B if B > 0 else 0.0)
    state = np.stack([ds[v].values for v in ("x", "X", "Y", "Z")], axis=1)

    fig = new_figure(7.0, 3.6)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    xs = np.linspace(-half_width, half_width, 600)
    amp = max(1.0, float(np.max(np.abs((r - state[idx, 3]))) + np.max(np.abs(state[idx, 2]))) / max(r, 1e-300))
    band = -1.6 * amp
    ax.set_ylim(band - 0.6 * amp, 1.25 * amp)
    ax.set_xlabel(r"$x$")
    ax.set_yticks([])
    (wave,) = ax.plot([], [], color=WAVE_COLOR, lw=1.2)
    (pot,) = ax.plot([], [], color=POTENTIAL_COLOR, lw=1.4)
    (dot,) = ax.plot([], [], "o", color=WAVE_COLOR, ms=8, mec="black")
    fill = [ax.fill_between(xs, 0, 0, color=WAVE_COLOR, alpha=0.3, lw=0)]
    title = ax.set_title("")
    ax.axhline(0.0, color="0.7", lw=0.5)
    ax.text(0.01, 0.97, r"wave field $h(x,t)$", transform=ax.transAxes, color=WAVE_COLOR,
            va="top", fontsize=9)
    ax.text(0.01, 0.03, r"potential $U(x)=(A/B)\cos(Bx)$", transform=ax.transAxes,
            color=POTENTIAL_COLOR, va="bottom", fontsize=9)

    def draw(k: int):
        i = idx[k]
        s = state[i]
        x = s[0] + xs
        h = wave_field(x, s, r)
        wave.set_data(x, h)
        U = (A / B) * np.cos(B * x) if B > 0 else np.zeros_like(x)
        scale = 0.5 * amp / max(abs(A / B) if B > 0 else 0.0, 1e-300) if A > 0 else 0.0
        pot.set_data(x, band + scale * U)
        dot.set_data([s[0]], [float(wave_field(np.array([s[0]]), s, r)[0])])
        fill[0].remove()
        fill[0] = ax.fill_between(x, 0.0, h, color=WAVE_COLOR, alpha=0.3, lw=0)
        ax.set_xlim(x[0], x[-1])
        title.set_text(f"t = {float(ds['time'][i]):.1f}   X = {s[1]:+.3f}")
        return wave, pot, dot, fill[0], title

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    writer = PillowWriter(fps=fps) if out.suffix == ".gif" else FFMpegWriter(fps=fps)
    out.parent.mkdir(parents=True, exist_ok=True)

    with make_progress(progress, len(idx), 0, f"animate {out.name}", unit="frames") as bar:
        anim.save(out, writer=writer, dpi=90, progress_callback=lambda i, n: bar.advance(1))
    return out
