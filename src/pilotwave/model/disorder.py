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
from dataclasses import dataclass

import numba as nb
import numpy as np

from ..numerics.jit import inlined
from ..numerics.sincos import cos, sin
from ..errors import NOT_NUMBERS, ParameterError, check_finite
from .base import Model
from . import full as _full
from . import lowmemory as _lowmemory
from . import multimode as _multimode
from .multimode import model_from_spec as multimode_from_spec
from .params import Params
from .registry import MODELS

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
