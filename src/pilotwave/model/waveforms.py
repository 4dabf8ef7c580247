"""Wave-form spectra: W(x) = sum_j c_j cos(k_j x) for the multi-mode model.

Every wave form of pilotwave is (approximated by) a finite cosine sum, because a cosine sum
turns the memory integral of the paper's eq. (2) into ODEs (``multimode.py``,
``docs/multimode.md``). A ``Spectrum`` holds the wavenumbers ``k`` (all > 0: folded, since
cos(k x) = cos(-k x)) and the weights ``c``.

``sin``           W = cos x, the paper's wave: one mode, k = 1, c = 1 (exactly).
``bessel``        W = J0(x) = (1/pi) int_0^pi cos(x cos t) dt. The integrand is 2 pi-periodic
                  and even in t, so the midpoint rule is spectrally accurate: with 2M nodes
                  t_i = (i - 1/2) pi / (2M) the nodes pair up as t and pi - t (k and -k), which
                  folds to M modes k_j = cos t_j, c_j = 1/M. Its error is
                  2 |J_{4M}(x)| + ..., negligible once 4M exceeds |x| by a margin
                  (|x| < ~3.5 M for 1e-12). ``rule="gauss"`` uses Gauss-Legendre on
                  [0, pi/2] instead (for comparison; it converges more slowly).
``bessel-gauss``  W = J0(x) exp(-(x/delta)^2), the walker/superwalker form. Its Fourier
                  density is the convolution of J0's, 1/(pi sqrt(1 - q^2)) on |q| < 1, with the
                  Gaussian's, g(q) = delta/(2 sqrt(pi)) exp(-(q delta/2)^2):
                  w(k) = (1/pi) int_0^pi g(k - cos t) dt (q = cos t removes the edge
                  singularities; the midpoint rule in t is again spectral). Then
                  W(x) = 2 int_0^inf w(k) cos(k x) dk is discretised by the midpoint rule on
                  [0, k_max], k_max = 1 + 12/delta (w < 1e-31 beyond), with M nodes:
                  k_j = (j - 1/2) dk, c_j = 2 dk w(k_j), dk = k_max / M. By Poisson summation
                  the sum equals sum_m (-1)^m W(x + m L), L = 2 pi / dk: the reconstruction is
                  exact up to the periodic images, error ~ |W(L - |x|)|, small while
                  |x| < L - 5 delta.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import NOT_NUMBERS, ParameterError, check_range

WAVES = ("sin", "bessel", "bessel-gauss")
DEFAULT_MODES = {"sin": 1, "bessel": 32, "bessel-gauss": 64}
DEFAULT_DECAY = 4.0 * math.pi     # two Faraday wavelengths (2 pi each)
KMAX_GAUSS_WIDTHS = 12.0          # k_max = 1 + 12/delta: exp(-(6)^2) ~ 2e-16 of the peak


@dataclass(frozen=True)
class Spectrum:
    """A cosine-sum wave form W(x) = sum_j c_j cos(k_j x), k_j > 0 (folded)."""

    wave: str
    k: tuple[float, ...]
    c: tuple[float, ...]
    decay: float | None = None
    rule: str = "midpoint"

    @property
    def modes(self) -> int:
        return len(self.k)

    @property
    def k_array(self) -> np.ndarray:
        return np.array(self.k, dtype=np.float64)

    @property
    def c_array(self) -> np.ndarray:
        return np.array(self.c, dtype=np.float64)

    def W(self, x) -> np.ndarray:
        """The reconstructed wave form sum_j c_j cos(k_j x)."""
        x = np.asarray(x, dtype=np.float64)
        return np.cos(np.multiply.outer(x, self.k_array)) @ self.c_array

    def f(self, x) -> np.ndarray:
        """The force profile f = -W' = sum_j c_j k_j sin(k_j x)."""
        x = np.asarray(x, dtype=np.float64)
        return np.sin(np.multiply.outer(x, self.k_array)) @ (self.c_array * self.k_array)

    def curvature(self) -> float:
        """-W''(0) = sum_j c_j k_j^2 (the free walker needs r * this > 1 when all c_j > 0)."""
        return float(np.sum(self.c_array * self.k_array ** 2))

    def is_unit_mode(self) -> bool:
        """True for the paper's wave: exactly one mode with k = 1 and c = 1."""
        return self.k == (1.0,) and self.c == (1.0,)


def exact_W(wave: str, x, decay: float | None = None) -> np.ndarray:
    """The wave form the spectrum approximates, evaluated directly (scipy.special.j0)."""
    from scipy.special import j0  # here: scipy.special loads in ~0.2 s, needed only for checks

    x = np.asarray(x, dtype=np.float64)
    if wave == "sin":
        return np.cos(x)
    if wave == "bessel":
        return j0(x)
    if wave == "bessel-gauss":
        return j0(x) * np.exp(-(x / decay) ** 2)
    raise ParameterError("wave", wave, f"must be one of {', '.join(WAVES)}")


def check_modes(modes) -> int:
    if isinstance(modes, NOT_NUMBERS):
        raise ParameterError("modes", modes, "must be a positive integer")
    try:
        m = int(modes)
    except (TypeError, ValueError):
        raise ParameterError("modes", modes, "must be a positive integer") from None
    if m != modes or m < 1 or m > 4096:
        raise ParameterError("modes", modes, "must be an integer in [1, 4096]")
    return m


def sin_spectrum() -> Spectrum:
    return Spectrum("sin", (1.0,), (1.0,))


def bessel_spectrum(modes: int = DEFAULT_MODES["bessel"], rule: str = "midpoint") -> Spectrum:
    """J0(x) = (2/pi) int_0^{pi/2} cos(x cos t) dt with ``modes`` nodes (see module doc)."""
    M = check_modes(modes)
    if rule == "midpoint":
        t = (np.arange(1, M + 1) - 0.5) * (math.pi / (2 * M))
        k = np.cos(t)
        c = np.full(M, 1.0 / M)
    elif rule == "gauss":
        z, w = np.polynomial.legendre.leggauss(M)
        t = (z + 1.0) * (math.pi / 4.0)              # [-1, 1] -> [0, pi/2]
        k = np.cos(t)
        c = w * (math.pi / 4.0) * (2.0 / math.pi)
    else:
        raise ParameterError("rule", rule, "must be 'midpoint' or 'gauss'")
    order = np.argsort(k)
    return Spectrum("bessel", tuple(float(v) for v in k[order]),
                    tuple(float(v) for v in c[order]), rule=rule)


def gauss_bessel_density(k, decay: float, n_t: int | None = None) -> np.ndarray:
    """Fourier density w(k) of J0(x) exp(-(x/decay)^2): W(x) = int_R w(k) e^{ikx} dk.

    w(k) = (1/pi) int_0^pi g(k - cos t) dt, g(q) = decay/(2 sqrt(pi)) exp(-(q decay/2)^2),
    by the midpoint rule in t (periodic, smooth integrand: spectral convergence); ``n_t`` is
    doubled until two successive values agree to 1e-15 of the peak.
    """
    k = np.atleast_1d(np.asarray(k, dtype=np.float64))
    d = float(decay)

    def density(n):
        t = (np.arange(n) + 0.5) * (math.pi / n)
        q = k[:, None] - np.cos(t)[None, :]
        return (d / (2.0 * math.sqrt(math.pi))) * np.exp(-(q * d / 2.0) ** 2).mean(axis=1)

    n = n_t or max(256, int(16 * d))
    w = density(n)
    if n_t is None:
        for _ in range(8):
            w2 = density(2 * n)
            if np.max(np.abs(w2 - w)) <= 1e-15 * max(np.max(np.abs(w2)), 1e-300):
                return w2
            w, n = w2, 2 * n
    return w


def bessel_gauss_spectrum(modes: int = DEFAULT_MODES["bessel-gauss"],
                          decay: float = DEFAULT_DECAY, k_max: float | None = None) -> Spectrum:
    """W = J0(x) exp(-(x/decay)^2) by the midpoint rule over k in [0, k_max] (module doc)."""
    M = check_modes(modes)
    d = check_range("decay", decay, gt=0.0)
    if d < 0.5:
        raise ParameterError("decay", decay, "must be >= 0.5 (a wave shorter than a "
                             "twelfth of its wavelength is not a wave form)")
    km = 1.0 + KMAX_GAUSS_WIDTHS / d if k_max is None else check_range("k_max", k_max, gt=0.0)
    dk = km / M
    k = (np.arange(1, M + 1) - 0.5) * dk
    c = 2.0 * dk * gauss_bessel_density(k, d)
    return Spectrum("bessel-gauss", tuple(float(v) for v in k), tuple(float(v) for v in c),
                    decay=d)


def spectrum(wave: str = "sin", modes: int | None = None, decay: float | None = None,
             rule: str = "midpoint") -> Spectrum:
    """The spectrum of a named wave form (``sin``, ``bessel``, ``bessel-gauss``)."""
    if wave == "sin":
        if modes not in (None, 1):
            raise ParameterError("modes", modes, "must be 1 for the sin wave (W = cos x)")
        if decay is not None:
            raise ParameterError("decay", decay, "is only used with --wave bessel-gauss")
        return sin_spectrum()
    if wave == "bessel":
        if decay is not None:
            raise ParameterError("decay", decay, "is only used with --wave bessel-gauss")
        return bessel_spectrum(DEFAULT_MODES["bessel"] if modes is None else modes, rule)
    if wave == "bessel-gauss":
        return bessel_gauss_spectrum(DEFAULT_MODES["bessel-gauss"] if modes is None else modes,
                                     DEFAULT_DECAY if decay is None else decay)
    raise ParameterError("wave", wave, f"must be one of {', '.join(WAVES)}")


def reconstruction_error(spec: Spectrum, x_max: float = 50.0, n: int = 20001) -> float:
    """max |sum_j c_j cos(k_j x) - W_exact(x)| over x in [0, x_max]."""
    x = np.linspace(0.0, x_max, n)
    return float(np.max(np.abs(spec.W(x) - exact_W(spec.wave, x, spec.decay))))
