"""The map and trajectory runner of the paper's figures, shared by ``reproduce`` (which draws)
and ``report`` (which reads the same stores and checks the paper's claims).

``Options`` says how a reproduction runs; ``run_map`` runs (or resumes, or reuses) the sweep
behind a map panel in its store ``store_path``; ``run_trajectory`` integrates a trajectory
panel; ``curve`` and ``dip_and_peak`` read Fig. 7's strips.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
from scipy.signal import find_peaks

from ..analysis import Behavior
from ..config import PRESET, T_END
from ..errors import ParameterError, check_range
from ..model import InitialCondition, Params
from ..simulation import simulate
from ..sweep import DEFAULT_CHUNK_SIZE, make_spec, run_sweep_report
from ..sweep.progress import labelled
from .recipes import MapPanel, TrajectoryPanel

STORE_DIR = "stores"


@dataclass
class Options:
    """How `reproduce` runs: resolution and overrides for tests and quick looks."""

    out: Path
    quick: bool = False
    grid: int | None = None          # cap every axis at this many points (tests)
    t_end: float = T_END
    preset: str = PRESET
    early_exit: bool = True           # the default of `reproduce` (docs/architecture.md)
    scheduler: str | None = None
    progress: bool = True
    chunk_size: int | None = None
    timings: dict[str, float] = field(default_factory=dict)
    announced: set[str] = field(default_factory=set)   # stores whose lines were printed

    def __post_init__(self) -> None:
        self.out = Path(self.out)
        self.t_end = check_range("t_end", self.t_end, gt=0.0)
        if self.grid is not None and (isinstance(self.grid, bool) or int(self.grid) < 1):
            raise ParameterError("grid", self.grid, "must be an integer >= 1")

    @property
    def resolution(self) -> str:
        """``quick``, ``full`` or ``gridN`` (every axis capped at N points)."""
        if self.grid is not None:
            return f"grid{self.grid}"
        return "quick" if self.quick else "full"


def store_path(opts: Options, panel: MapPanel) -> Path:
    tag = opts.resolution
    if opts.preset != PRESET:   # stores of another preset live beside, not in the way
        tag += f"-{opts.preset}"
    if opts.t_end != T_END:
        tag += f"-t{opts.t_end:g}"
    if not opts.early_exit:   # the default (early exit on) keeps the plain name
        tag += "-noexit"
    return opts.out / STORE_DIR / f"{panel.store_name}-{tag}.zarr"


def note(opts: Options, text: str) -> None:
    """One progress line on stderr (terminal or not), unless progress is off."""
    if opts.progress:
        sys.stderr.write(f"pilotwave reproduce: {text}\n")
        sys.stderr.flush()


def chunk_size_for(n_points: int) -> int:
    """Points per chunk of a new store: at least ``BAR_STEPS`` chunks, so that a quick store's
    bar moves (one 1024-point chunk jumps from 0 to done), and at most the default 1024. The
    local executor still joins consecutive chunks up to 64 trajectories per thread per kernel
    call (``benchmarks/bench_progress_chunks.py`` times 128- against 1024-point chunks)."""
    return max(MIN_CHUNK, min(DEFAULT_CHUNK_SIZE, math.ceil(n_points / BAR_STEPS)))


BAR_STEPS = 8
MIN_CHUNK = 128


def run_map(panel: MapPanel, opts: Options) -> xr.Dataset:
    """The sweep behind a map panel (resumed from / reused in its store), announced on stderr
    as it starts and ends, with a bar labelled by the store on a terminal."""
    vary = {a.name: (a.start, a.stop, a.count(opts.quick, opts.grid)) for a in panel.axes}
    spec = make_spec(vary, model=panel.model, ic=panel.ic, t_end=opts.t_end, preset=opts.preset,
                     early_exit=opts.early_exit, **panel.fixed)
    path = store_path(opts, panel)
    chunk = opts.chunk_size
    if chunk is None and not path.exists():   # an existing store keeps its own chunking
        chunk = chunk_size_for(spec.size)
    name = panel.store_name
    if name not in opts.announced:
        note(opts, f"{name}: start, {spec.size} trajectories ({path.name})")
    t0 = time.perf_counter()
    with labelled(name):
        rep = run_sweep_report(spec, store=path, scheduler=opts.scheduler,
                               progress=opts.progress, chunk_size=chunk)
    seconds = time.perf_counter() - t0
    opts.timings[name] = opts.timings.get(name, 0.0) + seconds
    if name not in opts.announced:
        done = (f"{rep.computed} computed in {seconds:.1f} s" if rep.computed else
                f"reused from an earlier run ({seconds:.1f} s to open)")
        note(opts, f"{name}: done, {spec.size} trajectories, {done}")
        opts.announced.add(name)
    return rep.dataset


def run_trajectory(panel: TrajectoryPanel, opts: Options, dt_out: float = 0.01) -> xr.Dataset:
    A, B, sigma, r = panel.point
    ic = InitialCondition(panel.ic, X0=panel.X0) if panel.ic == "custom" else panel.ic
    return simulate(Params(sigma, r, A, B), ic, t_end=opts.t_end, dt_out=dt_out,
                    preset=opts.preset)


def clip_range(t_range: tuple[float, float] | None, t_end: float) -> tuple[float, float] | None:
    """A recipe's time range, moved inside [0, t_end] for shortened test runs."""
    if t_range is None:
        return None
    lo, hi = t_range
    if hi <= t_end:
        return t_range
    span = min(hi - lo, t_end)
    return (t_end - span, t_end)


def curve(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fig. 7(c): B, |<X>| / sqrt(r-1) and the classes along a strip store."""
    B = ds["B"].values
    v = np.abs(ds["sample_mean_velocity_run"].values) / math.sqrt(float(ds.attrs["r"]) - 1.0)
    return B, v, ds["behavior"].values


def dip_and_peak(walker: xr.Dataset, rest: xr.Dataset,
                 prominence: float = 0.05) -> tuple[float | None, float | None]:
    """Fig. 7(d, e): B at the deepest dip of the walker curve among runaway walkers, and at
    the first small peak of the rest curve among runaway walkers (None when there is none).

    Extrema are found on each run of consecutive runaway points with ``scipy.signal.find_peaks``
    and must stand out by ``prominence`` (in units of sqrt(r-1)) from the curve around them."""
    def extrema(ds: xr.Dataset, sign: float) -> list[tuple[float, float]]:
        B, v, beh = curve(ds)
        run = beh == Behavior.runaway
        found = []
        start = 0
        for stop in range(1, len(B) + 1):
            if stop == len(B) or run[stop] != run[start]:
                if run[start] and stop - start >= 3:
                    seg = sign * v[start:stop]
                    idx, props = find_peaks(seg, prominence=prominence)
                    found += [(float(B[start + i]), float(pr))
                              for i, pr in zip(idx, props["prominences"])]
                start = stop
        return found

    dips = extrema(walker, -1.0)
    peaks = extrema(rest, +1.0)
    b_dip = max(dips, key=lambda d: d[1])[0] if dips else None
    b_peak = min(peaks)[0] if peaks else None
    return b_dip, b_peak
