"""Disordered potentials: a random phase or a random depth per well, seeded and reproducible.

The clean force A sin(B x) becomes (docs/disorder.md):

``phase``  A sin(B x + phi(x)),        phi(x) = S pi [(1 - w) xi_n + w xi_{n+1}]
``depth``  A (1 + S a(x)) sin(B x),    a(x)  =      (1 - w) xi_n + w xi_{n+1}

Wells are the potential's periods centred on its troughs c_n = (2n + 1) pi / B. With
u = B x / (2 pi) - 1/2, a point x lies between the centres of wells n = floor(u) and n + 1, at
theta = u - n in [0, 1). The blend w(theta) = 1 / (1 + exp(1/theta - 1/(1 - theta))) (w = 0
at theta = 0, 1 at theta = 1) is C-infinity with every derivative zero at the centres, so the
force is as smooth as the clean one and the adaptive Dormand-Prince kernel sees no jumps in
any derivative; at a well's centre the phase (depth factor) is exactly that well's. xi_n is
uniform in [-1, 1): for ``phase`` S = 1 gives phases uniform in [-pi, pi) (fully random well
positions); for ``depth`` S = 1 lets depths range over (0, 2) A (S > 1 inverts some wells).

The random numbers are not a stored table: xi_n is a counter-based hash (splitmix64) of
(seed, n), evaluated inside the right-hand side, so the lattice never repeats (``wells = 0``,
the default), costs no memory and any well index is reproducible from the seed alone;
``wells = W`` wraps the lattice with period W wells (n mod W) when a periodic one is wanted.
``realisation(seed, n)`` gives the same numbers in Python.

Strength 0 reproduces the clean model bit for bit: phi = 0 * (...) is +-0.0, B x +- 0.0 is
B x exactly, so the correction sin(B x + phi) - sin(B x) (and 1 + 0 * a = 1) is exactly zero
and is not added at all.

The wrapper works for every model whose velocity equation contains the additive term
sigma * A sin(B x) with p[0..3] = (sigma, r, A, B): ``full``, ``lowmemory`` and every
``multimode`` model. p is the base model's vector followed by
[S, seed, wells, kind (0 phase, 1 depth), offset of S].
"""

from __future__ import annotations

import functools
import math
import re
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numba as nb
import numpy as np

from ..solvers.jit import inlined
from ..solvers.sincos import cos, sin
from ..errors import NOT_NUMBERS, ParameterError, check_finite
from .base import Model
from . import full as _full
from . import lowmemory as _lowmemory
from . import multimode as _multimode
from .params import InitialCondition, Params

KINDS = ("phase", "depth")
MAX_SEED = 2 ** 53      # seeds are stored in the float64 parameter vector: exact below 2^53
_M64 = 0xFFFFFFFFFFFFFFFF
GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB


# ------------------------------------------------------------------ random numbers per well
@nb.njit(cache=True)
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(MIX1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(MIX2)
    return z ^ (z >> np.uint64(31))


@nb.njit(cache=True)
def well_value(seed, n, wells):
    """xi_n in [-1, 1) of well n for ``seed`` (splitmix64 of the pair); periodic if wells > 0."""
    if wells > 0:
        n = n % wells
    key = _mix(np.uint64(seed) + np.uint64(GOLDEN))
    z = _mix(key ^ (np.uint64(n) * np.uint64(GOLDEN)))
    return (z >> np.uint64(11)) * (2.0 / 9007199254740992.0) - 1.0


def _mix_py(z: int) -> int:
    z = ((z ^ (z >> 30)) * MIX1) & _M64
    z = ((z ^ (z >> 27)) * MIX2) & _M64
    return z ^ (z >> 31)


def realisation(seed: int, n, wells: int = 0) -> np.ndarray:
    """The random numbers xi_n of wells ``n`` (ints, any sign) in pure Python (reference)."""
    key = _mix_py((int(seed) + GOLDEN) & _M64)
    out = []
    for k in np.atleast_1d(n):
        k = int(k)
        if wells > 0:
            k %= wells
        z = _mix_py(key ^ ((k & _M64) * GOLDEN & _M64))
        out.append((z >> 11) * (2.0 / 9007199254740992.0) - 1.0)
    return np.array(out)


@nb.njit(cache=True)
def _blend(theta):
    """C-infinity step w(theta) on [0, 1] and its derivative."""
    if theta <= 0.0:
        return 0.0, 0.0
    if theta >= 1.0:
        return 1.0, 0.0
    s = 1.0 / theta - 1.0 / (1.0 - theta)
    if s > 700.0:
        return 0.0, 0.0
    if s < -700.0:
        return 1.0, 0.0
    w = 1.0 / (1.0 + math.exp(s))
    return w, w * (1.0 - w) * (1.0 / (theta * theta) + 1.0 / ((1.0 - theta) * (1.0 - theta)))


@nb.njit(cache=True)
def _field(x, B, seed, wells):
    """Interpolated xi at x and its x-derivative."""
    u = B * x / (2.0 * math.pi) - 0.5
    fl = math.floor(u)
    n = np.int64(fl)
    theta = u - fl
    w, dw = _blend(theta)
    a = well_value(seed, n, wells)
    b = well_value(seed, n + 1, wells)
    return (1.0 - w) * a + w * b, (b - a) * dw * (B / (2.0 * math.pi))


@nb.njit(cache=True)
def potential_force(x, p, off):
    """(force g(x), g'(x)) of the disordered potential per unit A; clean: (sin Bx, B cos Bx)."""
    B = p[3]
    S = p[off]
    seed = np.int64(p[off + 1])
    wells = np.int64(p[off + 2])
    kind = int(p[off + 3])
    a, da = _field(x, B, seed, wells)
    if kind == 0:
        phi = S * math.pi * a
        dphi = S * math.pi * da
        arg = B * x + phi
        return sin(arg), cos(arg) * (B + dphi)
    fac = 1.0 + S * a
    sb = sin(B * x)
    return fac * sb, S * da * sb + fac * B * cos(B * x)


@nb.njit(cache=True)
def _correction(x, p):
    """A (g(x) - sin Bx) and A (g'(x) - B cos Bx): what disorder adds to the clean force."""
    off = int(p[p.shape[0] - 1])
    A, B = p[2], p[3]
    g, dg = potential_force(x, p, off)
    return A * (g - sin(B * x)), A * (dg - B * cos(B * x))


@inlined
def _add_correction(y, p, out):
    c, _ = _correction(y[0], p)
    if c != 0.0:
        out[1] += p[0] * c


@inlined
def _add_correction_jvp(y, p, v, out):
    _, dc = _correction(y[0], p)
    if dc != 0.0:
        out[1] += p[0] * dc * v[0]


# One module-level rhs/jvp pair per base model. Not built by a factory on purpose: numba can
# cache the kernel's specialisation for a module-level function, never for a closure, and a
# closure-typed kernel fails when numba pickles its cache index.
@nb.njit(cache=True)
def full_rhs(y, p, out):
    _full.rhs(y, p, out)
    _add_correction(y, p, out)


@nb.njit(cache=True)
def full_jvp(y, p, v, out):
    _full.jvp(y, p, v, out)
    _add_correction_jvp(y, p, v, out)


@nb.njit(cache=True)
def lowmemory_rhs(y, p, out):
    _lowmemory.rhs(y, p, out)
    _add_correction(y, p, out)


@nb.njit(cache=True)
def lowmemory_jvp(y, p, v, out):
    _lowmemory.jvp(y, p, v, out)
    _add_correction_jvp(y, p, v, out)


@nb.njit(cache=True)
def multimode_rhs(y, p, out):
    _multimode.rhs(y, p, out)
    _add_correction(y, p, out)


@nb.njit(cache=True)
def multimode_jvp(y, p, v, out):
    _multimode.jvp(y, p, v, out)
    _add_correction_jvp(y, p, v, out)


_WRAPPERS = {
    _full.rhs: (full_rhs, full_jvp),
    _lowmemory.rhs: (lowmemory_rhs, lowmemory_jvp),
    _multimode.rhs: (multimode_rhs, multimode_jvp),
}


def _wrappers(base_rhs, base_jvp):
    """Compiled rhs/jvp of the disordered version of a model (one pair per base model; the
    kind, strength and seed are read from p, so every realisation shares them)."""
    try:
        return _WRAPPERS[base_rhs]
    except KeyError:
        raise ParameterError("model", getattr(base_rhs, "__name__", base_rhs),
                             "disorder is available for the full, lowmemory and multimode "
                             "models") from None


# ------------------------------------------------------------------------------ the model
@dataclass(frozen=True)
class DisorderedModel(Model):
    """A ``Model`` with a disordered potential; ``base`` is the clean model."""

    base: Model | None = None
    kind: str = "phase"
    strength: float = 0.0
    seed: int = 0
    wells: int = 0

    @property
    def offset(self) -> int:
        """Index in p of the strength; seed at offset + 1 (for sweeps over them)."""
        return int(self.pack(Params(1.0, 1.0, 1.0, 1.0))[-1])


def _pack(params: Params, base_pack, extra: tuple[float, ...]) -> np.ndarray:
    bp = base_pack(params)
    return np.concatenate([bp, np.array(extra, dtype=np.float64), [float(bp.shape[0])]])


def _jacobian(params: Params, y: np.ndarray, base_jac, base_pack, extra) -> np.ndarray:
    J = np.array(base_jac(params, y), dtype=np.float64)
    p = _pack(params, base_pack, extra)
    _, dc = _correction(float(y[0]), p)
    J[1, 0] += params.sigma * dc
    return J


def check_strength(strength) -> float:
    S = check_finite("strength", strength)
    if S < 0.0:
        raise ParameterError("strength", strength, "must be >= 0 (0: the clean potential)")
    return S


def check_seed(seed) -> int:
    if isinstance(seed, NOT_NUMBERS):
        raise ParameterError("seed", seed, "must be an integer in [0, 2^53)")
    try:
        n = int(seed)
    except (TypeError, ValueError):
        raise ParameterError("seed", seed, "must be an integer in [0, 2^53)") from None
    if n != seed or not 0 <= n < MAX_SEED:
        raise ParameterError("seed", seed, "must be an integer in [0, 2^53)")
    return n


def disordered(model: Model, kind: str = "phase", strength: float = 0.0, seed: int = 0,
               wells: int = 0) -> DisorderedModel:
    """``model`` with a disordered potential (module docstring). ``strength`` S >= 0 (finite),
    ``seed`` an integer in [0, 2^53), ``wells`` 0 (aperiodic) or the lattice period in wells.
    """
    if not isinstance(model, Model):
        raise ParameterError("model", model, "must be a pilotwave Model")
    if isinstance(model, DisorderedModel):
        raise ParameterError("model", model.name, "is already disordered")
    if kind not in KINDS:
        raise ParameterError("disorder", kind, f"kind must be one of {', '.join(KINDS)}")
    S = check_strength(strength)
    n = check_seed(seed)
    try:
        W = int(wells)
    except (TypeError, ValueError):
        raise ParameterError("wells", wells, "must be 0 or a positive integer") from None
    if W != wells or W < 0 or W >= MAX_SEED:
        raise ParameterError("wells", wells, "must be 0 (aperiodic) or a positive integer")
    rhs, jvp = _wrappers(model.rhs, model.jvp)
    extra = (S, float(n), float(W), float(KINDS.index(kind)))
    spec = f"kind={kind},strength={S!r},seed={n}" + (f",wells={W}" if W else "")
    return DisorderedModel(
        name=f"{model.name}+disorder[{spec}]",
        variables=model.variables,
        rhs=rhs,
        jvp=jvp,
        pack=functools.partial(_pack, base_pack=model.pack, extra=extra),
        initial_state=model.initial_state,
        jacobian=functools.partial(_jacobian, base_jac=model.jacobian, base_pack=model.pack,
                                   extra=extra),
        description=f"{model.description}; {kind} disorder S={S:g}, seed {n}",
        base=model, kind=kind, strength=S, seed=n, wells=W,
    )


def parse_disorder(text: str) -> tuple[str, float]:
    """``phase:S`` or ``depth:S`` (the CLI's --disorder) -> (kind, strength)."""
    m = re.fullmatch(r"\s*(\w+)\s*:\s*(\S+)\s*", str(text))
    if not m or m.group(1) not in KINDS:
        raise ParameterError("disorder", text, "must be phase:S or depth:S with S >= 0")
    try:
        S = float(m.group(2))
    except ValueError:
        raise ParameterError("disorder", text, "strength must be a number >= 0") from None
    return m.group(1), check_strength(S)


def model_from_spec(spec: str) -> Model:
    """Parse ``BASE`` or ``BASE+disorder[kind=K,strength=S,seed=N(,wells=W)]`` where BASE is
    ``full``, ``lowmemory`` or a ``multimode[...]`` spec (the names models carry)."""
    from . import MODELS
    from .multimode import model_from_spec as multimode_from_spec

    base_spec, _, dis = spec.partition("+disorder")
    base_spec = base_spec.strip()
    if base_spec.startswith("multimode"):
        base = multimode_from_spec(base_spec)
    elif base_spec in MODELS:
        base = MODELS[base_spec]
    else:
        raise ParameterError("model", spec, "base must be full, lowmemory or multimode[...]")
    if not dis:
        return base
    m = re.fullmatch(r"\[([^\]]*)\]", dis.strip())
    if not m:
        raise ParameterError("model", spec, "disorder part must be +disorder[kind=..,...]")
    kw: dict[str, object] = {}
    for item in m.group(1).split(","):
        key, eq, val = (s.strip() for s in item.partition("="))
        if not eq or key not in ("kind", "strength", "seed", "wells"):
            raise ParameterError("model", spec, f"bad disorder item {item!r}")
        try:
            kw[key] = val if key == "kind" else (float(val) if key == "strength" else int(val))
        except ValueError:
            raise ParameterError(key, val, "must be a number" if key == "strength"
                                 else "must be an integer") from None
    return disordered(base, **kw)


# ------------------------------------------------------------------------------- ensembles
def msd_exponent(t: np.ndarray, msd: np.ndarray, t_min: float, t_max: float) -> float:
    """Least-squares slope of log MSD against log t on [t_min, t_max] (NaN if undefined)."""
    sel = (t >= t_min) & (t <= t_max) & (msd > 0) & np.isfinite(msd)
    if sel.sum() < 3:
        return math.nan
    lt, lm = np.log(t[sel]), np.log(msd[sel])
    return float(np.polyfit(lt, lm, 1)[0])


def ensemble(model_factory: Callable[[float, int], Model], seeds: Sequence[int],
             strengths: Sequence[float], params: Params,
             ic: str | InitialCondition = "stationary", *, t_end: float = 2000.0,
             dt_out: float = 1.0, preset: str = "default", bound_wells: float = 4.0,
             bound_faraday: float = 4.0,
             fit_from: float = 0.05, lag_max: float = 0.1, progress: bool = False):
    """Localisation statistics over disorder realisations, per strength.

    ``model_factory(strength, seed)`` returns the model of one realisation (e.g.
    ``lambda S, n: disordered(FULL, "phase", S, n)``). For every (strength, seed) one
    trajectory is integrated by ``pilotwave.simulation.trajectory`` (samples every ``dt_out``).

    Returns an xarray Dataset with, per strength:
      ``bounded_fraction``  fraction of trajectories whose x range over the second half of the
                            run is below L_b = max(bound_wells 2 pi/B, bound_faraday 2 pi): a few
                            potential wells, or a few of the particle's own wavelengths 2 pi (the
                            size of a back-and-forth orbit, paper Sec. IV), whichever is larger.
                            Trapped states (at rest, back and forth) stay inside; runaway and
                            diffusive walkers leave;
      ``alpha``             exponent of the ensemble MSD(t) = <(x(t) - x(0))^2> ~ t^alpha,
                            fitted on t in [fit_from t_end, t_end] (2 ballistic, 1 diffusive,
                            0 localised);
      ``alpha_median``      median over realisations of the exponent of each trajectory's
                            time-averaged MSD over the second half (lags dt_out..lag_max t_end);
      ``speed``             mean over realisations of |<X>| (sample mean over the run);
    and per (strength, seed): ``bounded``, ``x_range``, ``mean_velocity``, ``alpha_traj``;
    and ``msd`` (strength, time).
    """
    import xarray as xr

    from ..simulation import check_times, trajectory

    seeds = [check_seed(s) for s in seeds]
    strengths = [check_strength(s) for s in strengths]
    t_end, dt_out, _ = check_times(t_end, dt_out, 0.5)
    if t_end < 20.0 * dt_out:
        raise ParameterError("t_end", t_end, f"must span at least 20 samples dt_out = {dt_out:g} "
                             "(the MSD fit needs them)")
    if not seeds or not strengths:
        raise ParameterError("seeds/strengths", (seeds, strengths), "must not be empty")
    if not params.B > 0.0:
        raise ParameterError("B", params.B, "must be > 0 for the wells of a disordered lattice")
    wl = 2.0 * math.pi / params.B
    L_b = max(bound_wells * wl, bound_faraday * 2.0 * math.pi)
    nS, nN = len(strengths), len(seeds)
    n_t = int(math.floor(t_end / dt_out * (1 + 1e-12))) + 1
    tgrid = np.arange(n_t) * dt_out
    disp2 = np.full((nS, nN, n_t), np.nan)
    bounded = np.zeros((nS, nN), dtype=bool)
    xr_range = np.full((nS, nN), np.nan)
    speed = np.full((nS, nN), np.nan)
    alpha_t = np.full((nS, nN), np.nan)
    t0 = time.perf_counter()
    half = n_t // 2
    n_lag = max(2, int(lag_max * t_end / dt_out))
    lags = np.unique(np.round(np.geomspace(1, n_lag, 24)).astype(int))
    for i, S in enumerate(strengths):
        for j, n in enumerate(seeds):
            tr = trajectory(params, ic, model=model_factory(S, n), t_end=t_end, dt_out=dt_out,
                            preset=preset)
            x = tr.samples[:, 0]
            disp2[i, j] = (x - x[0]) ** 2
            xh = x[half:]
            xr_range[i, j] = float(np.max(xh) - np.min(xh))
            bounded[i, j] = xr_range[i, j] < L_b and tr.feature("status") == 0
            speed[i, j] = abs(tr.feature("sample_mean_velocity_run"))
            tamsd = np.array([np.mean((xh[L:] - xh[:-L]) ** 2) for L in lags if L < xh.size])
            alpha_t[i, j] = msd_exponent(lags[:tamsd.size] * dt_out, tamsd + 1e-300,
                                         0.0, np.inf) if np.any(tamsd > 1e-20) else 0.0
        if progress:
            print(f"strength {S:g}: {bounded[i].mean():.2f} bounded "
                  f"({time.perf_counter() - t0:.1f} s)", flush=True)
    msd = disp2.mean(axis=1)
    alpha = np.array([msd_exponent(tgrid, msd[i], fit_from * t_end, t_end) for i in range(nS)])
    ds = xr.Dataset(
        {
            "bounded_fraction": ("strength", bounded.mean(axis=1)),
            "alpha": ("strength", alpha),
            "alpha_median": ("strength", np.nanmedian(alpha_t, axis=1)),
            "speed": ("strength", np.nanmean(speed, axis=1)),
            "bounded": (("strength", "seed"), bounded),
            "x_range": (("strength", "seed"), xr_range),
            "mean_velocity": (("strength", "seed"), speed),
            "alpha_traj": (("strength", "seed"), alpha_t),
            "msd": (("strength", "time"), msd),
        },
        coords={"strength": np.array(strengths), "seed": np.array(seeds), "time": tgrid},
        attrs={"bound_wells": bound_wells, "bound_faraday": bound_faraday, "bound_length": L_b,
               "wavelength": wl, "t_end": t_end,
               "fit_from": fit_from, **params.as_dict(),
               "initial_condition": ic if isinstance(ic, str) else ic.describe(),
               "elapsed_s": time.perf_counter() - t0},
    )
    return ds


def ensemble_summary(ds, over: str = "seed", *, bound_wells: float = 4.0,
                     bound_faraday: float = 4.0, fit_from: float = 0.05):
    """Localisation statistics of a sweep over disorder realisations (``--vary seed=...``).

    ``ds``: a sweep Dataset (``run_sweep`` / ``open_store``) with an ``over`` dimension. A point
    is bounded (localised) when its run ended normally (``status`` 0) and its ``x_range`` on
    the sweep's window is below L_b = max(bound_wells 2 pi/B, bound_faraday 2 pi) (as in
    ``ensemble``, which uses the second half of the run instead of the window); B comes from the
    coordinate if B is swept, else from the ``B`` attribute. Points not computed yet (NaN
    ``x_range``) are left out of the counts.

    Returns an xarray Dataset over the remaining coordinates with ``bounded_fraction`` (in
    [0, 1]; NaN where no realisation is computed or B <= 0), ``speed`` (mean over realisations
    of |mean_velocity|), ``n_realisations`` (computed points per coordinate) and per point
    ``bounded``, and ``bound_length`` L_b; and from the stored ``displacement`` (x(t_k) - x(0)
    at the octave-spaced checkpoint times t_k, see ``solvers.layout.checkpoint_times``):
    ``msd`` (coordinates x ``checkpoint``), the ensemble mean-square displacement
    <(x(t_k) - x(0))^2> over realisations, and ``alpha``, its growth exponent: the least-squares
    slope of log MSD against log t over the checkpoints in [fit_from t_end, t_end] (the same
    definition as ``ensemble``; 2 ballistic, 1 diffusive, 0 localised).
    """
    import xarray as xr

    if over not in ds.dims:
        raise ParameterError("over", over, f"is not a dimension of the sweep "
                             f"({', '.join(map(str, ds.dims)) or 'none'})")
    for name in ("x_range", "mean_velocity"):
        if name not in ds:
            raise ParameterError("dataset", name, "is missing: not a pilotwave sweep")
    if "B" in ds.coords:
        B = ds["B"].astype(np.float64)
    elif "B" in ds.attrs:
        B = xr.DataArray(float(ds.attrs["B"]))
    else:
        raise ParameterError("B", None, "is neither a coordinate nor an attribute of the sweep")
    with np.errstate(divide="ignore", invalid="ignore"):
        wl = xr.where(B > 0, 2.0 * math.pi / B.where(B > 0), np.nan)
    L_b = np.maximum(bound_wells * wl, bound_faraday * 2.0 * math.pi).where(B > 0)
    x_range = ds["x_range"].astype(np.float64)
    computed = np.isfinite(x_range)
    bounded = computed & (x_range < L_b)
    if "status" in ds:
        bounded = bounded & (ds["status"] == 0)
    n = computed.sum(over)
    frac = (bounded.sum(over) / n.where(n > 0)).where(np.isfinite(L_b))
    speed = np.abs(ds["mean_velocity"].astype(np.float64)).where(computed).mean(over)
    msd, alpha = _msd_of_sweep(ds, over, computed, fit_from)
    out = xr.Dataset(
        {"bounded_fraction": frac, "speed": speed, "n_realisations": n.astype(np.int64),
         "bounded": bounded, "bound_length": L_b, "msd": msd, "alpha": alpha},
        attrs={"over": over, "bound_wells": bound_wells, "bound_faraday": bound_faraday,
               **{k: ds.attrs[k] for k in ("model", "t_end", "t_window", "initial_condition",
                                           "A", "B", "sigma", "r") if k in ds.attrs}},
    )
    out["bounded_fraction"].attrs["long_name"] = (
        f"fraction of bounded trajectories over {over} (x_range < bound_length, status 0)")
    out["speed"].attrs["long_name"] = f"mean over {over} of |mean_velocity|"
    out["alpha"].attrs["long_name"] = (f"growth exponent of the MSD over {over}, fitted on "
                                       f"t in [{fit_from:g} t_end, t_end]")
    return out


def _msd_of_sweep(ds, over: str, computed, fit_from: float):
    """Ensemble MSD at the checkpoint times and its fitted exponent (``ensemble_summary``)."""
    import xarray as xr

    from ..solvers.layout import checkpoint_times

    if "displacement" not in ds or "t_end" not in ds.attrs:
        raise ParameterError("dataset", "displacement",
                             "is missing: a store written before pilotwave kept displacements; "
                             "rerun the sweep with --overwrite")
    t_end = float(ds.attrs["t_end"])
    times = np.asarray(checkpoint_times(t_end))
    disp = ds["displacement"].astype(np.float64).where(computed)
    msd = (disp ** 2).mean(over).assign_coords(checkpoint_time=("checkpoint", times))
    msd.attrs["long_name"] = f"mean over {over} of (x(t_k) - x(0))^2"
    alpha = xr.apply_ufunc(lambda m: msd_exponent(times, m, fit_from * t_end, t_end), msd,
                           input_core_dims=[["checkpoint"]], vectorize=True)
    return msd, alpha
