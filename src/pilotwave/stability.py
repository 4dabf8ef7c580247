"""Linear stability of the stationary states x = k pi/B, X = Y = Z = 0 (paper Sec. III, App. A).

Full model: the Jacobian of eq. (3) at the equilibrium has the characteristic polynomial of
eq. (4), (lambda + 1) p(lambda), with the cubic

    p(lambda) = lambda^3 + (sigma+1) lambda^2 + sigma (1 - r - (-1)^k AB) lambda - (-1)^k AB sigma.

For odd k (troughs) the Hopf boundary is r_c = 1 + AB sigma/(sigma+1) (eq. 5), crossed with
frequency omega = sqrt(AB sigma/(sigma+1)) (eq. 6); even k (peaks) are always unstable.
Low-memory model (App. A): lambda^2 + sigma (1 - r/e) lambda - (-1)^k sigma AB, boundary r = e.

Everything uses the exact sign (-1)^k, never cos(k pi) with its round-off. ``stable`` means every
eigenvalue has a strictly negative real part: with AB = 0 the cubic has a zero root (every
position is an equilibrium), so such a state is never ``stable``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike

from .errors import ParameterError, as_float_array
from .model import Model, Params, get_model

__all__ = ["CharacteristicPolynomial", "DescartesCase", "StabilityResult", "analyze",
           "characteristic_polynomial", "critical_r", "descartes_case", "discriminant",
           "eigenvalues", "jacobian", "onset_frequency", "stability_map"]

NEWTON_STEPS = 2  # polishing steps on numpy's cubic roots (each one only kept if it helps)


# --------------------------------------------------------------------------------------------
# Input checks


def _parity(k: object) -> int:
    """(-1)^k, exactly; ``k`` must be an integer (not a bool, not a float)."""
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
        raise ParameterError("k", k, "must be an integer (the stationary state x = k pi/B)")
    return -1 if int(k) % 2 else 1


def _require_finite(params: Params, values: ArrayLike, what: str) -> None:
    if not np.all(np.isfinite(values)):
        raise ParameterError("parameters", params.as_dict(),
                             f"too large for double precision ({what} overflows)")


def _checked_arrays(sigma: ArrayLike, r: ArrayLike, A: ArrayLike, B: ArrayLike
                    ) -> tuple[np.ndarray, ...]:
    """Broadcast float arrays whose every element passes ``Params`` validation.

    The extremes of each array are checked through ``Params`` itself, so the ranges live in
    one place; a NaN anywhere makes both the minimum and the maximum NaN.
    """
    named = {"sigma": sigma, "r": r, "A": A, "B": B}
    arrays = []
    for name, value in named.items():
        arrays.append(as_float_array(name, value))
    try:
        arrays = np.broadcast_arrays(*arrays)
    except ValueError:
        raise ParameterError("shapes", [a.shape for a in arrays],
                             "must broadcast against each other") from None
    if arrays[0].size:
        for extreme in (np.min, np.max):
            Params(*(float(extreme(a)) for a in arrays))
    return tuple(arrays)


# --------------------------------------------------------------------------------------------
# The two linearisations


def _stiffness(AB: ArrayLike, s: int) -> Any:
    """c = -(-1)^k AB, the restoring stiffness of the potential at x = k pi/B (never -0.0)."""
    return 0.0 - s * AB


def _cubic(sigma: ArrayLike, r: ArrayLike, c: ArrayLike) -> tuple[Any, ...]:
    """Cubic factor of eq. (4), monic, highest power first, with c = -(-1)^k AB:
    lambda^3 + (sigma+1) lambda^2 + sigma (1 - r + c) lambda + c sigma. Array friendly."""
    return (1.0, sigma + 1.0, sigma * (1.0 - r + c), c * sigma)


def _quadratic(sigma: float, r: float, c: float) -> tuple[float, ...]:
    """App. A: lambda^2 + sigma (1 - r/e) lambda - (-1)^k sigma AB, with c = -(-1)^k AB."""
    return (1.0, sigma * (1.0 - r / math.e), sigma * c)


def _polish(coeffs: np.ndarray, roots: np.ndarray) -> np.ndarray:
    """Newton steps on p; a step is kept only where it lowers |p| (safe at multiple roots)."""
    dcoeffs = np.polyder(coeffs)
    with np.errstate(all="ignore"):
        for _ in range(NEWTON_STEPS):
            p = np.polyval(coeffs, roots)
            new = roots - p / np.polyval(dcoeffs, roots)
            better = np.isfinite(new) & (np.abs(np.polyval(coeffs, new)) < np.abs(p))
            roots = np.where(better, new, roots)
    return roots


def _cubic_roots(coeffs: np.ndarray) -> np.ndarray:
    """numpy's companion-matrix roots, Newton-polished (small roots gain full relative accuracy)."""
    return _polish(coeffs, np.roots(coeffs).astype(complex))


def _quadratic_roots(coeffs: np.ndarray) -> np.ndarray:
    """Eq. (A1): lambda = b +- sqrt(b^2 + (-1)^k AB sigma), b = sigma/2 (r/e - 1).

    The square root of a negative radicand is taken as i sqrt(-radicand) (the complex square
    root); for real roots the smaller one is q / (larger one), which avoids cancellation.
    """
    _, p, q = (float(c) for c in coeffs)
    b = -0.5 * p
    radicand = b * b - q
    if radicand < 0.0:
        root = complex(b, math.sqrt(-radicand))
        return np.array([root, root.conjugate()])
    big = b + math.copysign(math.sqrt(radicand), b)
    return np.array([big, q / big if big else 0.0], dtype=complex)


def _threshold_full(params: Params, s: int) -> tuple[float, str]:
    return 1.0 + _stiffness(params.A * params.B, s), "1 - AB" if s == 1 else "1 + AB"


def _threshold_lowmemory(params: Params, s: int) -> tuple[float, str]:
    return math.e, "e"


def _onset_full(sigma: ArrayLike, c: ArrayLike) -> tuple[Any, Any]:
    """Eqs. (5)-(6) for restoring stiffness c = -(-1)^k AB >= 0."""
    w2 = c * sigma / (sigma + 1.0)
    return 1.0 + w2, np.sqrt(w2)


def _onset_lowmemory(sigma: float, c: float) -> tuple[float, float]:
    """App. A: the boundary is r = e, where the eigenvalues are +- i sqrt(c sigma)."""
    return math.e, math.sqrt(c * sigma)


@dataclass(frozen=True)
class _Linearisation:
    """What differs between the models: the nontrivial factor and its treatment."""

    factor: Callable[[float, float, float], tuple[float, ...]]  # (sigma, r, c)
    trivial_roots: tuple[float, ...]  # roots split off analytically ((-1,) for the Z equation)
    roots: Callable[[np.ndarray], np.ndarray]
    threshold: Callable[[Params, int], tuple[float, str]]  # r where the factor's r-term flips sign
    onset: Callable[[float, float], tuple[float, float]]  # (r_c, omega) for stiffness c >= 0


_LINEARISATIONS = {
    "full": _Linearisation(_cubic, (-1.0,), _cubic_roots, _threshold_full, _onset_full),
    "lowmemory": _Linearisation(_quadratic, (), _quadratic_roots, _threshold_lowmemory,
                                _onset_lowmemory),
}


def _linearisation(model: str | Model) -> _Linearisation:
    name = get_model(model).name
    if name not in _LINEARISATIONS:
        raise ParameterError("model", name, "linear stability is implemented for the paper's "
                             f"models only: {', '.join(_LINEARISATIONS)}")
    return _LINEARISATIONS[name]


# --------------------------------------------------------------------------------------------
# Public API


def jacobian(params: Params, k: int = 1, model: str | Model = "full") -> np.ndarray:
    """The paper's Jacobian at (k pi/B, 0, 0, 0) (Sec. III), or the 2x2 one of App. A.

    It is the model's Jacobian at x = 0 (where cos(Bx) = 1 exactly) with the force entry
    d(v')/dx = AB sigma multiplied by the exact (-1)^k.
    """
    m = get_model(model)
    s = _parity(k)
    J = m.jacobian(params, np.zeros(m.dim))
    J[1, 0] *= s
    return J


@dataclass(frozen=True)
class CharacteristicPolynomial:
    """det(lambda I - J), highest power first, and its nontrivial factor.

    Full model: ``coefficients`` is the quartic of eq. (4), ``factor`` the cubic, and
    ``trivial_roots`` is (-1,). Low-memory model: both are the quadratic of App. A.
    """

    coefficients: tuple[float, ...]
    factor: tuple[float, ...]
    trivial_roots: tuple[float, ...]


def characteristic_polynomial(params: Params, k: int = 1, model: str | Model = "full"
                              ) -> CharacteristicPolynomial:
    """Eq. (4) (full model) or the quadratic of App. A (low-memory model)."""
    lin = _linearisation(model)
    c = _stiffness(params.A * params.B, _parity(k))
    factor = np.array(lin.factor(params.sigma, params.r, c))
    _require_finite(params, factor, "the characteristic polynomial")
    full = np.polymul(np.poly(lin.trivial_roots), factor)
    return CharacteristicPolynomial(tuple(map(float, full)), tuple(map(float, factor)),
                                    lin.trivial_roots)


def _sorted(values: np.ndarray) -> np.ndarray:
    """By descending real part, then descending imaginary part."""
    return values[np.lexsort((-values.imag, -values.real))]


def eigenvalues(params: Params, k: int = 1, model: str | Model = "full") -> np.ndarray:
    """All eigenvalues of ``jacobian(params, k, model)``, by descending real part.

    Full model: -1 and the roots of the cubic of eq. (4). Low-memory: eq. (A1).
    """
    lin = _linearisation(model)
    poly = characteristic_polynomial(params, k, model)
    roots = lin.roots(np.array(poly.factor))
    values = _sorted(np.concatenate([np.array(poly.trivial_roots, dtype=complex), roots]))
    _require_finite(params, values, "an eigenvalue")
    values.setflags(write=False)
    return values


def _discriminant(coeffs: tuple[float, ...]) -> float:
    """Standard discriminant of a monic cubic or quadratic (> 0: distinct real roots).

    Products, not ``**``: a float power raises OverflowError where a product gives inf.
    """
    if len(coeffs) == 3:
        _, p, q = coeffs
        return p * p - 4.0 * q
    _, a1, a2, a3 = coeffs
    return (a1 * a1 * a2 * a2 - 4.0 * a2 * a2 * a2 - 4.0 * a1 * a1 * a1 * a3 - 27.0 * a3 * a3
            + 18.0 * a1 * a2 * a3)


def discriminant(params: Params, k: int = 1, model: str | Model = "full") -> float:
    """Discriminant of the nontrivial factor (Sec. III).

    Full model: Delta = a1^2 a2^2 - 4 a2^3 - 4 a1^3 a3 - 27 a3^2 + 18 a1 a2 a3 of the cubic
    l^3 + a1 l^2 + a2 l + a3, with a1 = sigma + 1, a2 = sigma (1 - r - (-1)^k AB),
    a3 = -(-1)^k AB sigma. The paper states the odd-k case (a2 = sigma (1 - r + AB),
    a3 = AB sigma); this is the standard cubic discriminant, prod_{i<j} (l_i - l_j)^2, so
    Delta < 0: one real root and a complex pair; Delta > 0: three distinct real roots.
    For even k, p(-1) = sigma r >= 0 > p(0) = -AB sigma, so the roots are always real.
    Low-memory model: p^2 - 4q of the quadratic, same sign meaning.
    """
    delta = _discriminant(characteristic_polynomial(params, k, model).factor)
    _require_finite(params, delta, "the discriminant")
    return delta


def _trough_onset(sigma: ArrayLike, A: ArrayLike, B: ArrayLike) -> tuple[Any, Any]:
    sigma, _, A, B = _checked_arrays(sigma, 0.0, A, B)
    r_c, omega = _onset_full(sigma, A * B)
    return r_c[()], omega[()]


def critical_r(sigma: ArrayLike, A: ArrayLike, B: ArrayLike) -> Any:
    """Eq. (5): r_c = 1 + AB sigma/(sigma+1), the odd-k (trough) Hopf boundary. Array friendly.

    (The low-memory boundary is r = e, App. A; ``analyze`` reports it for that model.)
    """
    return _trough_onset(sigma, A, B)[0]


def onset_frequency(sigma: ArrayLike, A: ArrayLike, B: ArrayLike) -> Any:
    """Eq. (6): omega = sqrt(AB sigma/(sigma+1)), the frequency at r = r_c. Array friendly."""
    return _trough_onset(sigma, A, B)[1]


@dataclass(frozen=True)
class DescartesCase:
    """Descartes' rule of signs for the nontrivial factor p (Sec. III).

    ``positive_real_roots`` lists the possible counts V, V-2, ... >= 0 where V is the number of
    sign changes of p(lambda) (zero coefficients skipped); ``negative_real_roots`` likewise
    for p(-lambda). ``zero_roots`` is the multiplicity of lambda = 0 (AB = 0 gives one).
    ``case`` places r relative to where the lambda-coefficient changes sign.
    """

    case: str
    signs: str
    sign_changes: int
    sign_changes_negated: int
    positive_real_roots: tuple[int, ...]
    negative_real_roots: tuple[int, ...]
    zero_roots: int

    def describe(self) -> str:
        return (f"{self.case}: {_changes('p(lambda)', self.sign_changes)}, so "
                f"{_roots(self.positive_real_roots, 'positive')}; "
                f"{_changes('p(-lambda)', self.sign_changes_negated)}, so "
                f"{_roots(self.negative_real_roots, 'negative')}")

    def to_json(self) -> dict[str, Any]:
        return {"case": self.case, "signs": self.signs, "sign_changes": self.sign_changes,
                "sign_changes_negated": self.sign_changes_negated,
                "positive_real_roots": list(self.positive_real_roots),
                "negative_real_roots": list(self.negative_real_roots),
                "zero_roots": self.zero_roots, "summary": self.describe()}


def _changes(name: str, n: int) -> str:
    return f"{name} has {n} sign change{'' if n == 1 else 's'}"


def _roots(options: tuple[int, ...], kind: str) -> str:
    if len(options) > 1:
        return f"{' or '.join(map(str, options))} {kind} real roots"
    n = options[0]
    return f"exactly 1 {kind} real root" if n == 1 else f"{n or 'no'} {kind} real roots"


def _sign_changes(coeffs: np.ndarray) -> int:
    signs = np.sign(coeffs[coeffs != 0])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def _case(params: Params, s: int, lin: _Linearisation) -> str:
    where = "peak (even k)" if s == 1 else "trough (odd k)"
    threshold, text = lin.threshold(params, s)
    relation = "<" if params.r < threshold else ">" if params.r > threshold else "="
    return f"{where}, r {relation} {text}"


def descartes_case(params: Params, k: int = 1, model: str | Model = "full") -> DescartesCase:
    """Descartes' rule for the cubic of eq. (4) (or the App. A quadratic).

    The paper's cases: even k, exactly one positive real root (always unstable); odd k with
    r < 1 + AB, no positive and three or one negative real roots; odd k with r > 1 + AB,
    two or zero positive and exactly one negative real root.
    """
    lin = _linearisation(model)
    s = _parity(k)
    factor = np.array(characteristic_polynomial(params, k, model).factor)
    zeros = len(factor) - 1 - int(np.flatnonzero(factor).max())
    reduced = factor[:len(factor) - zeros]
    negated = reduced * (-1.0) ** np.arange(len(reduced) - 1, -1, -1)
    v, w = _sign_changes(reduced), _sign_changes(negated)
    return DescartesCase(
        case=_case(params, s, lin),
        signs="".join("+" if c > 0 else "-" if c < 0 else "0" for c in factor),
        sign_changes=v, sign_changes_negated=w,
        positive_real_roots=tuple(range(v, -1, -2)), negative_real_roots=tuple(range(w, -1, -2)),
        zero_roots=zeros)


@dataclass(frozen=True)
class StabilityResult:
    """Linear stability of the stationary state x = k pi/B of one model.

    ``r_c`` and ``omega`` are the boundary and the frequency there: eqs. (5)-(6) for the full
    model, r = e and sqrt(AB sigma) (the eigenvalues +- i sqrt(AB sigma) at r = e) for the
    low-memory one. They are NaN for even k with AB > 0: a peak is unstable for every r and
    has no boundary. ``roots_real`` (all roots of the nontrivial factor real) is
    ``discriminant >= 0``.
    """

    eigenvalues: np.ndarray
    max_real_part: float
    stable: bool
    r_c: float
    omega: float
    discriminant: float
    roots_real: bool
    descartes: DescartesCase
    k: int
    model: str
    params: Params
    polynomial: CharacteristicPolynomial

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (docs/cli.md, "JSON output"); NaN becomes null."""
        return {
            "model": self.model, "k": self.k, "parameters": self.params.as_dict(),
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
            "max_real_part": self.max_real_part, "stable": self.stable,
            "r_c": _json_float(self.r_c), "omega": _json_float(self.omega),
            "discriminant": self.discriminant, "roots_real": self.roots_real,
            "descartes": self.descartes.to_json(),
            "characteristic_polynomial": {"coefficients": list(self.polynomial.coefficients),
                                          "factor": list(self.polynomial.factor)},
        }


def _json_float(x: float) -> float | None:
    return None if math.isnan(x) else x


def analyze(params: Params, k: int = 1, model: str | Model = "full") -> StabilityResult:
    """Eigenvalues, stability, boundary, onset frequency, discriminant and Descartes case."""
    lin = _linearisation(model)
    s = _parity(k)
    values = eigenvalues(params, k, model)
    max_re = float(values.real.max())
    c = _stiffness(params.A * params.B, s)
    r_c, omega = lin.onset(params.sigma, c) if c >= 0.0 else (math.nan, math.nan)
    delta = discriminant(params, k, model)
    return StabilityResult(
        eigenvalues=values, max_real_part=max_re, stable=max_re < 0.0,
        r_c=float(r_c), omega=float(omega), discriminant=delta, roots_real=delta >= 0.0,
        descartes=descartes_case(params, k, model), k=int(k), model=get_model(model).name,
        params=params, polynomial=characteristic_polynomial(params, k, model))


def stability_map(sigma: ArrayLike, r: ArrayLike, A: ArrayLike, B: ArrayLike, k: int = 1
                  ) -> Any:
    """Largest real part of the cubic's roots (full model) over broadcast arrays (Fig. 2).

    Negative where the stationary state x = k pi/B is stable (the -1 root never decides).
    One batched eigenvalue call on the stacked companion matrices.
    """
    s = _parity(k)
    sigma, r, A, B = _checked_arrays(sigma, r, A, B)
    _, a1, a2, a3 = _cubic(sigma, r, _stiffness(A * B, s))
    if not np.all(np.isfinite([a1, a2, a3])):
        raise ParameterError("parameters", "arrays", "too large for double precision")
    companion = np.zeros(sigma.shape + (3, 3))
    companion[..., 0, :] = np.stack([-a1, -a2, -a3], axis=-1)
    companion[..., 1, 0] = companion[..., 2, 1] = 1.0
    return np.linalg.eigvals(companion).real.max(axis=-1)[()]


def discriminant_map(sigma: ArrayLike, r: ArrayLike, A: ArrayLike, B: ArrayLike, k: int = 1
                     ) -> Any:
    """The cubic's discriminant (``discriminant``, full model) over broadcast arrays (Fig. 2)."""
    s = _parity(k)
    sigma, r, A, B = _checked_arrays(sigma, r, A, B)
    return np.asarray(_discriminant(_cubic(sigma, r, _stiffness(A * B, s))))[()]
