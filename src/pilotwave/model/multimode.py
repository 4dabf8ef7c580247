"""The multi-mode model: the paper's eq. (2) for a cosine-sum wave form, as exact ODEs.

For W(x) = sum_j c_j cos(k_j x) (f = -W' = sum_j c_j k_j sin(k_j x)) the memory integral of
eq. (2) closes with two variables per wavenumber (derivation in ``docs/multimode.md``):

    x'   = X
    X'   = sigma (sum_j Y_j - X + A sin(B x))
    Y_j' = -X Z_j + R_j X - Y_j                 R_j = r c_j k_j^2
    Z_j' = k_j^2 X Y_j - Z_j

with Y_j = r c_j k_j int sin(k_j (x(t) - x(s))) e^{-(t-s)} ds (the memory force of mode j) and
Z_j = R_j (1 - int cos(k_j (x(t) - x(s))) e^{-(t-s)} ds). A particle at rest since
t = -infinity has Y_j = Z_j = 0, so (k pi/B, 0, ..., 0) are the equilibria, as in eq. (3).
For k = c = 1 (wave ``sin``) the system is eq. (3) operation for operation: R = r * 1 * 1 is
r exactly, 1 * X * Y is X * Y, and the trajectories are the 4-D model's bit for bit.

State (x, X, Y_1, Z_1, ..., Y_M, Z_M). Packed parameters
p = [sigma, r, A, B, M, k_1..k_M, c_1..c_M, R_1..R_M, k_1^2..k_M^2]; the right-hand side
loops over the modes read from p, so every wave form and every M share one compiled kernel.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

import numba as nb
import numpy as np

from ..numerics.sincos import cos, sin
from ..errors import ParameterError
from .base import Model
from .params import InitialCondition, Params
from .waveforms import WAVES, Spectrum, spectrum as make_spectrum

HEADER = 5   # sigma, r, A, B, M


@nb.njit(cache=True)
def rhs(y, p, out):
    """The multi-mode system (module docstring); mode j's (Y_j, Z_j) at y[2+2j], y[3+2j]."""
    sigma, A, B = p[0], p[2], p[3]     # p[1] = r enters through the per-mode p[oR + j]
    M = int(p[4])
    oR = HEADER + 2 * M
    oK2 = HEADER + 3 * M
    x, X = y[0], y[1]
    s = y[2]
    for j in range(1, M):
        s += y[2 + 2 * j]
    out[0] = X
    out[1] = sigma * (s - X + A * sin(B * x))
    for j in range(M):
        Yj = y[2 + 2 * j]
        Zj = y[3 + 2 * j]
        out[2 + 2 * j] = -X * Zj + p[oR + j] * X - Yj
        out[3 + 2 * j] = p[oK2 + j] * X * Yj - Zj


@nb.njit(cache=True)
def jvp(y, p, v, out):
    """Jacobian of the multi-mode system at ``y`` applied to ``v``."""
    sigma, A, B = p[0], p[2], p[3]     # p[1] = r enters through the per-mode p[oR + j]
    M = int(p[4])
    oR = HEADER + 2 * M
    oK2 = HEADER + 3 * M
    x, X = y[0], y[1]
    sv = v[2]
    for j in range(1, M):
        sv += v[2 + 2 * j]
    out[0] = v[1]
    out[1] = sigma * (sv - v[1] + A * B * cos(B * x) * v[0])
    for j in range(M):
        Yj = y[2 + 2 * j]
        Zj = y[3 + 2 * j]
        k2 = p[oK2 + j]
        out[2 + 2 * j] = (p[oR + j] - Zj) * v[1] - v[2 + 2 * j] - X * v[3 + 2 * j]
        out[3 + 2 * j] = k2 * Yj * v[1] + k2 * X * v[2 + 2 * j] - v[3 + 2 * j]


def _pack(params: Params, k: np.ndarray, c: np.ndarray) -> np.ndarray:
    M = k.shape[0]
    p = np.empty(HEADER + 4 * M)
    p[:HEADER] = (params.sigma, params.r, params.A, params.B, float(M))
    p[HEADER:HEADER + M] = k
    p[HEADER + M:HEADER + 2 * M] = c
    p[HEADER + 2 * M:HEADER + 3 * M] = params.r * (c * k * k)
    p[HEADER + 3 * M:] = k * k
    return p


def _jacobian(params: Params, y: np.ndarray, k: np.ndarray, c: np.ndarray) -> np.ndarray:
    s, r, A, B = params.sigma, params.r, params.A, params.B
    M = k.shape[0]
    n = 2 + 2 * M
    y = np.asarray(y, dtype=np.float64)
    x, X = float(y[0]), float(y[1])
    R = r * (c * k * k)
    K2 = k * k
    J = np.zeros((n, n))
    J[0, 1] = 1.0
    J[1, 0] = s * A * B * math.cos(B * x)
    J[1, 1] = -s
    for j in range(M):
        iy, iz = 2 + 2 * j, 3 + 2 * j
        J[1, iy] = s
        J[iy, 1] = R[j] - y[iz]
        J[iy, iy] = -1.0
        J[iy, iz] = -X
        J[iz, 1] = K2[j] * y[iy]
        J[iz, iy] = K2[j] * X
        J[iz, iz] = -1.0
    return J


def walker_speed(spec: Spectrum, r: float) -> float:
    """Speed u > 0 of the free steady walker x = u t (A = 0) of the wave form ``spec``.

    Moving steadily forever, S_j = int_0^inf sin(k_j u z) e^{-z} dz = k_j u / (1 + (k_j u)^2),
    and the force balance u = r sum_j c_j k_j S_j gives, for u != 0,
    g(u) = r sum_j c_j k_j^2 / (1 + k_j^2 u^2) - 1 = 0. For W = cos x, u = sqrt(r - 1). With
    positive weights g falls monotonically from r sum c_j k_j^2 - 1 to -1, so a walker exists
    iff r > 1 / sum_j c_j k_j^2 (= 1/(-W''(0)); 2 for J0). For general weights the smallest
    root at which g changes sign from + to - is returned. Raises ParameterError if none.
    """
    k, c = spec.k_array, spec.c_array
    ck2 = c * k * k
    if spec.is_unit_mode():
        if not r > 1.0:
            raise ParameterError("r", r, "must be > 1 for a free steady walker (sqrt(r-1))")
        return math.sqrt(r - 1.0)

    def g(u):
        return r * float(np.sum(ck2 / (1.0 + (k * u) ** 2))) - 1.0

    need = 1.0 / spec.curvature() if spec.curvature() > 0 else math.inf
    if not g(0.0) > 0.0 and np.all(c >= 0.0):
        raise ParameterError("r", r, f"must be > {need:.6g} for a free steady walker of the "
                             f"{spec.wave} wave (r * sum c_j k_j^2 > 1)")
    u_hi = 1.01 * math.sqrt(max(r * float(np.sum(np.abs(c))), 0.0)) + 1e-9
    grid = np.linspace(0.0, u_hi, 4001)
    vals = np.array([g(u) for u in grid])
    idx = np.nonzero((vals[:-1] > 0.0) & (vals[1:] <= 0.0))[0]
    if idx.size == 0:
        raise ParameterError("r", r, f"gives no free steady walker for the {spec.wave} wave")
    i = int(idx[0])
    if vals[i + 1] == 0.0:
        return float(grid[i + 1])
    from scipy.optimize import brentq   # here, not at import: scipy.optimize takes ~0.5 s

    return float(brentq(g, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15, maxiter=200))


def walker_state(spec: Spectrum, r: float, u: float) -> np.ndarray:
    """(Y_j, Z_j) of a particle that has moved at constant speed u forever (interleaved)."""
    k, c = spec.k_array, spec.c_array
    R = r * (c * k * k)
    q = 1.0 + (k * u) ** 2
    out = np.empty(2 * k.shape[0])
    out[0::2] = R * u / q
    out[1::2] = R * (k * u) ** 2 / q
    return out


def _initial_state(params: Params, ic: InitialCondition, spec: Spectrum) -> np.ndarray:
    """The paper's three initial conditions, generalised (docs/multimode.md, Sec. 3).

    stationary: (x0, 0, 0, ..., 0), the rest state (a trough equilibrium at x0 = pi/B);
    walker:     (x0, u, Y_j*, Z_j*), the free steady walker (``walker_speed``);
    custom:     (x0, X0, Y_j, Z_j) with the memory of steady motion at speed X0, scaled so
                that the memory force balances the drag, sum_j Y_j = X0:
                Y_j = X0 a_j / D, Z_j = X0^2 k_j^2 a_j / D, a_j = c_j k_j^2 / (1 + k_j^2 X0^2),
                D = sum_j a_j. For W = cos x this is (X0, X0, X0^2) exactly (the 4-D custom
                state), for X0 = u it is the walker, for X0 = 0 the rest state.
    """
    x0 = ic.position(params)
    M = spec.modes
    y = np.zeros(2 + 2 * M)
    y[0] = x0
    unit = spec.is_unit_mode()
    if ic.kind == "walker":
        u = walker_speed(spec, params.r)
        y[1] = u
        if unit:
            y[2], y[3] = u, params.r - 1.0
        else:
            y[2:] = walker_state(spec, params.r, u)
    elif ic.kind == "custom":
        V = float(ic.X0)
        y[1] = V
        if unit:
            y[2], y[3] = V, V * V
        elif V != 0.0:
            k, c = spec.k_array, spec.c_array
            a = c * k * k / (1.0 + (k * V) ** 2)
            D = float(np.sum(a))
            if not D > 0.0:
                raise ParameterError("X0", V, f"gives no steady-motion memory state for this "
                                     f"wave (sum_j c_j k_j^2/(1+k_j^2 X0^2) = {D:g} <= 0)")
            y[2::2] = V * a / D
            y[3::2] = V * V * (k * k) * a / D
    y[1] += ic.perturbation
    return ic.checked(y)


@dataclass(frozen=True)
class MultiModeModel(Model):
    """A ``Model`` that also carries its wave form (``spectrum``)."""

    spectrum: Spectrum | None = None

    @property
    def modes(self) -> int:
        return self.spectrum.modes


def spec_string(spec: Spectrum) -> str:
    """The model name, a spec that ``model_from_spec`` turns back into the same model."""
    if spec.wave == "sin":
        return "multimode[wave=sin]"
    if spec.wave == "bessel":
        rule = "" if spec.rule == "midpoint" else f",rule={spec.rule}"
        return f"multimode[wave=bessel,modes={spec.modes}{rule}]"
    if spec.wave == "bessel-gauss":
        return f"multimode[wave=bessel-gauss,modes={spec.modes},decay={spec.decay!r}]"
    return f"multimode[wave={spec.wave},modes={spec.modes}]"


def from_spectrum(spec: Spectrum) -> MultiModeModel:
    """The multi-mode model of any cosine-sum wave form (k_j > 0 and c_j finite)."""
    k, c = spec.k_array, spec.c_array
    if k.ndim != 1 or k.shape != c.shape or k.size == 0:
        raise ParameterError("spectrum", spec, "needs equal, non-empty k and c")
    if not (np.all(np.isfinite(k)) and np.all(np.isfinite(c)) and np.all(k > 0.0)):
        raise ParameterError("spectrum", spec, "needs finite k_j > 0 (fold -k onto k) and "
                             "finite c_j")
    M = k.size
    names = ["x", "X"]
    for j in range(1, M + 1):
        names += [f"Y{j}", f"Z{j}"]
    if spec.wave == "sin":
        desc = "W = cos x (the paper's eq. 3)"
    elif spec.wave == "bessel":
        desc = f"W = J0(x), {M}-mode {spec.rule} quadrature"
    elif spec.wave == "bessel-gauss":
        desc = f"W = J0(x) exp(-(x/{spec.decay:g})^2), {M} modes"
    else:
        desc = f"W = sum of {M} cosines"
    return MultiModeModel(
        name=spec_string(spec),
        variables=tuple(names),
        rhs=rhs,
        jvp=jvp,
        pack=functools.partial(_pack, k=k, c=c),
        initial_state=functools.partial(_initial_state, spec=spec),
        jacobian=functools.partial(_jacobian, k=k, c=c),
        description=f"multi-mode memory model of eq. (2): {desc}",
        spectrum=spec,
    )


def multimode_model(wave: str = "sin", modes: int | None = None, decay: float | None = None,
                    rule: str = "midpoint") -> MultiModeModel:
    """The multi-mode model of a named wave form: ``sin``, ``bessel`` or ``bessel-gauss``.

    ``modes`` M (defaults: 1, 32, 64), ``decay`` delta of bessel-gauss (default 4 pi, two
    wavelengths), ``rule`` of the bessel quadrature (``midpoint`` or ``gauss``). Arguments
    that give the same model (defaults spelled out or not, positional or keyword) return the
    same cached object.
    """
    if not isinstance(wave, str) or wave not in WAVES:
        raise ParameterError("wave", wave, f"must be one of {', '.join(WAVES)}")
    spec = make_spectrum(wave, modes, decay, rule)
    return _model_of(spec_string(spec), spec)


_MODEL_CACHE: dict[str, MultiModeModel] = {}


def _model_of(name: str, spec: Spectrum) -> MultiModeModel:
    """One model object per name (the name states every argument that matters)."""
    if name not in _MODEL_CACHE:
        _MODEL_CACHE[name] = from_spectrum(spec)
    return _MODEL_CACHE[name]


_SPEC_RE = re.compile(r"^multimode(?:\[(?P<body>[^\]]*)\])?$")


def model_from_spec(spec: str) -> MultiModeModel:
    """Parse ``multimode`` or ``multimode[wave=W,modes=M,decay=D,rule=R]`` (any subset)."""
    m = _SPEC_RE.match(spec.strip())
    if not m:
        raise ParameterError("model", spec, "must look like multimode[wave=bessel,modes=32]")
    kw: dict[str, object] = {}
    body = m.group("body")
    if body:
        for item in body.split(","):
            if "=" not in item:
                raise ParameterError("model", spec, f"item {item!r} is not key=value")
            key, val = (s.strip() for s in item.split("=", 1))
            if key in kw:
                raise ParameterError("model", spec, f"{key!r} is given twice")
            if key == "wave" or key == "rule":
                kw[key] = val
            elif key == "modes":
                try:
                    kw[key] = int(val)
                except ValueError:
                    raise ParameterError("modes", val, "must be a positive integer") from None
            elif key == "decay":
                try:
                    kw[key] = float(val)
                except ValueError:
                    raise ParameterError("decay", val, "must be a number > 0") from None
            else:
                raise ParameterError("model", spec, f"unknown key {key!r} (wave, modes, "
                                     "decay, rule)")
    return multimode_model(**kw)


def wave_field(model: MultiModeModel, x, state: np.ndarray, r: float) -> np.ndarray:
    """The wave field h(x, t) = int W(x - x_d(s)) e^{-(t-s)} ds recovered from the state.

    With x - x_d(s) = (x - x_d(t)) + (x_d(t) - x_d(s)) and the definitions of Y_j, Z_j:
    h = sum_j c_j [C_j cos(k_j (x - x_d)) - S_j sin(k_j (x - x_d))], C_j = 1 - Z_j / R_j,
    S_j = Y_j / (r c_j k_j); the propulsion force -r dh/dx at x = x_d is sum_j Y_j. For the sin
    wave this is ``full.wave_field``. Zero for r = 0 (no waves); modes with c_j = 0 carry none.
    """
    spec = model.spectrum
    k, c = spec.k_array, spec.c_array
    x = np.asarray(x, dtype=np.float64)
    state = np.asarray(state, dtype=np.float64)
    if r == 0:
        return np.zeros_like(x)
    Y, Z = state[2::2], state[3::2]
    h = np.zeros_like(x)
    u = x - state[0]
    for j in range(k.size):
        if c[j] == 0.0:
            continue
        R = r * c[j] * k[j] * k[j]
        C = 1.0 - Z[j] / R
        S = Y[j] / (r * c[j] * k[j])
        h = h + c[j] * (C * np.cos(k[j] * u) - S * np.sin(k[j] * u))
    return h


def memory_force(model: MultiModeModel, y: np.ndarray) -> np.ndarray:
    """r int f(x(t) - x(s)) e^{-(t-s)} ds = sum_j Y_j, for states y (..., dim)."""
    y = np.asarray(y)
    return y[..., 2::2].sum(axis=-1)
