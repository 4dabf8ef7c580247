"""One cell of a map as an orbit: its samples, its class and the evidence for that class.

The class, period, shift and Lyapunov exponent come from ``evaluate_points`` with the map's
own ``RunConfig`` (so the click reports what the map shows for that cell); the samples come
from ``simulation.trajectory`` with the same model, initial condition, solver settings, t_end
and window. ``reasons`` states which of the classifier's rules (``analysis.classify``, paper
Sec. IV) the features meet; it reports, it does not decide again.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..analysis import Behavior, RunConfig, Thresholds, evaluate_points, flag_names
from ..analysis.periodicity import signed_wavelengths
from ..config import point_ic
from ..model import Params, get_model
from ..model.full import wave_field
from ..plot.trajectory import decimate
from ..simulation import trajectory
from .jobs import GATE, KernelGate

MAX_LINE_POINTS = 4000        # samples per drawn time series (extrema kept)
STATUS_TEXT = {1: "the state became non-finite", 2: "the step size underflowed",
               3: "the step budget ran out"}


@dataclass(frozen=True)
class Orbit:
    point: dict[str, float]              # sigma, r, A, B (and x0, X0 with a custom IC)
    model: str
    behavior: str
    flags: list[str]
    reasons: list[str]
    features: dict[str, float]
    time: np.ndarray
    samples: np.ndarray                  # (n, dim), every sample (the wave field uses them)
    variables: tuple[str, ...]
    t_window: float
    t_end: float
    compute_s: float

    def line_indices(self) -> np.ndarray:
        """Indices of the samples drawn as lines (``MAX_LINE_POINTS``, extrema kept)."""
        return decimate(self.samples[:, 0], self.samples[:, 1], max_points=MAX_LINE_POINTS)

    @property
    def has_wave_field(self) -> bool:
        return self.model == "full"

    def wave(self, k: int, half_width: float | None = None, n: int = 400
             ) -> tuple[np.ndarray, np.ndarray]:
        """(x, h(x, t_k)) around the particle at sample ``k`` (full model; paper Fig. 1)."""
        B = self.point["B"]
        if half_width is None:
            half_width = max(3.0 * math.pi, 2.0 * math.pi / B if B > 0 else 0.0)
        x_d = float(self.samples[k, 0])
        xs = np.linspace(x_d - half_width, x_d + half_width, n)
        return xs, wave_field(xs, self.samples[k], self.point["r"])


def point_params(point: Mapping[str, float]) -> Params:
    return Params(point["sigma"], point["r"], point["A"], point["B"])


def compute_orbit(point: Mapping[str, float], config: RunConfig,
                  gate: KernelGate = GATE) -> Orbit:
    """The orbit of one parameter point under ``config`` (the map's settings)."""
    t0 = time.perf_counter()
    pts = {k: np.array([float(v)]) for k, v in point.items()}
    with gate.urgent():
        out = evaluate_points(pts, config, kernel="auto")
        ic = point_ic(config, point.get("x0"), point.get("X0"))
        tr = trajectory(point_params(point), ic, model=config.model, t_end=config.t_end,
                        dt_out=config.dt_out, preset=config.settings, window=config.window)
    f = {k: float(v[0]) for k, v in out.items() if np.ndim(v) == 1}
    beh = Behavior(int(f["behavior"]))
    flags = flag_names(int(f["flags"]))
    return Orbit(point={k: float(v) for k, v in point.items()},
                 model=get_model(config.model).name, behavior=beh.name, flags=flags,
                 reasons=reasons(f, config, flags, float(point["B"])), features=f, time=tr.time, samples=tr.samples,
                 variables=tuple(tr.model.variables), t_window=config.t_window,
                 t_end=config.t_end, compute_s=time.perf_counter() - t0)


def _g(x: float) -> str:
    return f"{x:.4g}" if math.isfinite(x) else "none"


def reasons(f: Mapping[str, float], config: RunConfig, flags: list[str], B: float) -> list[str]:
    """The classifier's evidence for the class of features ``f`` (``evaluate_points`` output
    of a point with potential wavenumber ``B``)."""
    th: Thresholds = config.thresholds
    beh = Behavior(int(f["behavior"]))
    status = int(f["status"])
    if status != 0:
        return [f"integration stopped at t = {_g(f['t_final'])}: {STATUS_TEXT.get(status, status)}"]
    out: list[str] = []
    if beh is Behavior.stationary:
        return [f"max |X| on the window = {f['max_abs_X']:.3g} < {th.stationary_velocity:g}: at rest"]
    p = int(f["maxima_per_period"])
    wl = 2.0 * math.pi / B if B > 0 else math.inf
    moved = f["mean_velocity"] * (config.t_end - config.t_window)
    if p > 0:
        out.append(f"periodic: the return map closes after T = {_g(f['period'])} ({p} maxima of X "
                   f"per period, return distance {f['return_distance']:.2g})")
        out.append(f"x shifts by {signed_wavelengths(f['wavelengths_per_period'])} wavelengths per period"
                   + (" (trapped)" if beh is Behavior.back_and_forth else ""))
    elif "steady" in flags:
        out.append(f"steady walker: velocity ripple below {th.steady_ripple:g} of the speed, "
                   f"mean velocity {f['mean_velocity']:.4g}")
    else:
        lyap = f["lyapunov"]
        out.append(f"no period found on the window ({int(f['n_maxima'])} maxima of X)")
        if math.isfinite(lyap):
            side = ">" if lyap > th.chaos_lyapunov else "<="
            out.append(f"Lyapunov exponent {lyap:.3g} {side} {th.chaos_lyapunov:g}: "
                       + ("chaotic" if side == ">" else "not chaotic (quasi-periodic)"))
        if beh in (Behavior.back_and_forth, Behavior.runaway) and math.isfinite(wl):
            out.append(f"moved {abs(moved) / wl:.3g} wavelengths on the window (runaway above "
                       f"{th.runaway_wavelengths:g})")
    if beh is Behavior.runaway and abs(f["mean_velocity"]) > th.runaway_mean_speed * f["max_abs_X"]:
        out.append(f"one-way motion: |mean X| = {abs(f['mean_velocity']):.3g} > "
                   f"{th.runaway_mean_speed:g} max |X|")
    qualifiers = [n for n in flags if n not in ("steady", "quasi_periodic")]
    if qualifiers:
        out.append("qualifiers: " + ", ".join(qualifiers))
    return out


__all__ = ["Orbit", "compute_orbit", "reasons"]
