"""Force profiles f(u) of the wave forms, for the direct solver of eq. (2) (``history``):
numba functions ``force(u, q) -> (f(u), f'(u), f''(u))`` with ``q`` their float64 parameter
vector (sin, the M-mode cosine sums of ``model.waveforms``, and the exact J0 and J0-Gauss
profiles), and ``force_of`` that names them."""

from __future__ import annotations

import ctypes
import math

import numba as nb
import numpy as np
from numba.extending import get_cython_function_address

from .errors import ParameterError
from .model.waveforms import DEFAULT_DECAY, spectrum


# A numba force returns (f(u), f'(u), f''(u)); q is its float64 parameter vector.
@nb.njit(cache=True)
def sin_force(u, q):
    """f = -W' = sin u for W = cos x (the paper's wave)."""
    s = math.sin(u)
    return s, math.cos(u), -s


@nb.njit(cache=True)
def modes_force(u, q):
    """f = sum_j c_j k_j sin(k_j u) (a cosine-sum wave), q = [M, k_1..k_M, c_1..c_M]."""
    M = int(q[0])
    f = 0.0
    fp = 0.0
    fpp = 0.0
    for j in range(M):
        k = q[1 + j]
        ck = q[1 + M + j] * k
        s = math.sin(k * u)
        c = math.cos(k * u)
        f += ck * s
        fp += ck * k * c
        fpp -= ck * k * k * s
    return f, fp, fpp


_dbl = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_double)
_j0 = _dbl(get_cython_function_address("scipy.special.cython_special", "j0"))
_j1 = _dbl(get_cython_function_address("scipy.special.cython_special", "j1"))


@nb.njit(cache=False)
def _bessel_parts(u):
    """J0, J1, J1' = J0 - J1/u, J1'' = -J1'/u - (1 - 1/u^2) J1 (limits at u = 0)."""
    j0 = _j0(u)
    j1 = _j1(u)
    if abs(u) < 1e-4:   # series: J1 = u/2 - u^3/16, J1' = 1/2 - 3u^2/16, J1'' = -3u/8
        return j0, j1, 0.5 - 3.0 * u * u / 16.0, -0.375 * u
    d1 = j0 - j1 / u
    return j0, j1, d1, -d1 / u - (1.0 - 1.0 / (u * u)) * j1


@nb.njit(cache=False)
def bessel_force(u, q):
    """f = -J0'(u) = J1(u): the exact Bessel wave (scipy's cephes j0, j1)."""
    j0, j1, d1, d2 = _bessel_parts(u)
    return j1, d1, d2


@nb.njit(cache=False)
def bessel_gauss_force(u, q):
    """f = -W' for W = J0(u) exp(-(u/delta)^2), q = [delta]:
    f = e (J1 + a u J0), a = 2/delta^2, e = exp(-u^2/delta^2); derivatives by the chain rule."""
    a = 2.0 / (q[0] * q[0])
    e = math.exp(-0.5 * a * u * u)
    j0, j1, d1, d2 = _bessel_parts(u)
    g = j1 + a * u * j0                       # f = e g
    gp = d1 + a * j0 - a * u * j1             # J0' = -J1
    gpp = d2 - 2.0 * a * j1 - a * u * d1      # J1' = d1
    ep = -a * u                               # e'/e
    epp = a * a * u * u - a                   # e''/e
    return e * g, e * (gp + ep * g), e * (gpp + 2.0 * ep * gp + epp * g)


def force_of(wave: str, modes: int | None = None, decay: float | None = None,
             exact: bool = False):
    """(force, q) for a named wave form: the M-mode cosine sum of ``waveforms`` (the force
    the multi-mode model integrates), or with ``exact=True`` the exact (J1-based) profile."""
    if exact:
        if wave == "sin":
            return sin_force, np.zeros(1)
        if wave == "bessel":
            return bessel_force, np.zeros(1)
        if wave == "bessel-gauss":
            return bessel_gauss_force, np.array([DEFAULT_DECAY if decay is None else float(decay)])
        raise ParameterError("wave", wave, "must be sin, bessel or bessel-gauss")
    spec = spectrum(wave, modes, decay)
    if spec.is_unit_mode():
        return sin_force, np.zeros(1)
    return modes_force, np.concatenate([[float(spec.modes)], spec.k_array, spec.c_array])
