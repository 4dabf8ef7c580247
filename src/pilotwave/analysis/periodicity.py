"""Period test on the return map of the local maxima of the velocity.

See docs/architecture.md, "Features and classification".

At a local maximum of X the state is a point of the Poincare section X' = 0. A periodic orbit
returns to the same section point after ``p`` maxima, with x shifted by an integer number ``n``
of potential wavelengths 2 pi / B: n = 0 is a back-and-forth walker, n != 0 a runaway walker.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..config import return_tolerance  # noqa: F401  (re-exported: its old home)
from ..solvers.batch import SMALL_BATCH

MAX_PERIOD = 24     # longest period, in maxima, that is tested
MIN_PAIRS = 3       # a period must be confirmed by at least this many returns


@nb.njit(cache=True)
def chronological(ring, n_max):
    """The ring buffer's rows in time order (at most ``ring.shape[0]`` of them)."""
    K = ring.shape[0]
    M = min(n_max, K)
    out = np.empty((M, ring.shape[1]))
    start = n_max % K if n_max > K else 0
    for i in range(M):
        out[i] = ring[(start + i) % K]
    return out


@nb.njit(cache=True)
def return_distance(rows, p, wavelength):
    """Largest section distance between maxima p apart, relative to each component's scale.

    Components other than x are compared directly (scaled by max(1, max |component|)); x is
    compared modulo the wavelength. Returns (distance, mean period, mean shift of x).
    """
    M, w = rows.shape
    scale = np.ones(w)
    for c in range(2, w):
        for k in range(M):
            scale[c] = max(scale[c], abs(rows[k, c]))
    dist = 0.0
    T = 0.0
    shift = 0.0
    for i in range(M - p):
        a = rows[i]
        b = rows[i + p]
        for c in range(2, w):
            dist = max(dist, abs(b[c] - a[c]) / scale[c])
        dx = b[1] - a[1]
        if math.isfinite(wavelength):
            d = dx / wavelength
            dist = max(dist, abs(d - round(d)))
        T += b[0] - a[0]
        shift += dx
    npairs = M - p
    return dist, T / npairs, shift / npairs


@nb.njit(cache=True)
def period_test(ring, n_max, wavelength, tol):
    """Smallest p <= MAX_PERIOD whose returns all lie within ``tol``.

    Returns (p, period, shift of x per period, distance at p). p = 0 when none is found;
    then ``distance`` is the smallest distance seen (NaN when there were too few maxima).
    """
    rows = chronological(ring, n_max)
    M = rows.shape[0]
    best = np.nan
    for p in range(1, MAX_PERIOD + 1):
        if M - p < MIN_PAIRS:
            break
        dist, T, shift = return_distance(rows, p, wavelength)
        if not (best <= dist):
            best = dist
        if dist < tol:
            return p, T, shift, dist
    return 0, np.nan, np.nan, best


@nb.njit(cache=True, parallel=True, nogil=True)
def period_test_batch(rings, n_maxima, wavelengths, tol, out):
    """``period_test`` for every row; out[j] = (p, period, x shift per period, distance)."""
    for j in nb.prange(rings.shape[0]):
        p, T, s, d = period_test(rings[j], int(n_maxima[j]), wavelengths[j], tol)
        out[j, 0] = p
        out[j, 1] = T
        out[j, 2] = s
        out[j, 3] = d


def period_tests(rings, n_maxima, wavelengths, tol, out) -> None:
    """``period_test_batch``, or for fewer rows than ``solvers.batch.SMALL_BATCH`` the same
    ``period_test`` row by row in this thread (no parallel kernel to compile for one point)."""
    if rings.shape[0] >= SMALL_BATCH:
        period_test_batch(rings, n_maxima, wavelengths, tol, out)
        return
    for j in range(rings.shape[0]):
        out[j] = period_test(rings[j], int(n_maxima[j]), float(wavelengths[j]), float(tol))


def wavelength_of(B: np.ndarray | float) -> np.ndarray:
    """2 pi / B, with inf for B = 0 (no potential: x is compared directly)."""
    B = np.asarray(B, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where(B > 0, 2.0 * math.pi / np.where(B > 0, B, 1.0), np.inf)


def signed_wavelengths(n: float) -> str:
    """The integer shift per period for display: ``+3``, ``-2``, and ``0`` (never ``-0``, which
    a rounded small negative float gives with ``:+.0f``); ``n/a`` for NaN (no potential, or no
    period)."""
    if not math.isfinite(n):
        return "n/a"
    k = int(round(n))
    return f"{k:+d}" if k else "0"
