"""Floquet multipliers of a periodic orbit from its monodromy matrix (docs/continuation.md).

For an orbit of period T (closed modulo x -> x + 2 pi n / B) the monodromy matrix
M = d phi_T / d y_0 maps the vector field at y_0 onto itself (f is invariant under the shift), so
one multiplier is exactly 1 with eigenvector f(y_0): the *trivial* multiplier. The others
decide stability: the orbit is asymptotically stable when all of them lie inside the unit
circle. Bifurcations of cycles cross the unit circle at +1 (fold), -1 (period doubling) or in a
complex pair (Neimark-Sacker, torus).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TRIVIAL_TOL = 1e-6   # |mu_trivial - 1| above this flags an inaccurate orbit or monodromy


@dataclass(frozen=True)
class Floquet:
    multipliers: np.ndarray   # all n, the trivial one first, then by decreasing modulus
    trivial_error: float      # |mu_trivial - 1|

    @property
    def trivial(self) -> complex:
        return complex(self.multipliers[0])

    @property
    def nontrivial(self) -> np.ndarray:
        return self.multipliers[1:]

    @property
    def trivial_ok(self) -> bool:
        return self.trivial_error < TRIVIAL_TOL

    @property
    def leading(self) -> complex:
        """The nontrivial multiplier of largest modulus (it sets the rate of approach)."""
        return complex(self.nontrivial[0]) if self.nontrivial.size else complex(np.nan)

    @property
    def stable(self) -> bool:
        return bool(np.all(np.abs(self.nontrivial) < 1.0))

    def test_functions(self) -> dict[str, float]:
        """Real functions that change sign at a fold (+1), a period doubling (-1) and a
        Neimark-Sacker point (a product mu_i mu_j = 1), from the nontrivial multipliers."""
        mu = self.nontrivial
        ns = 1.0 + 0j
        for i in range(mu.size):
            for j in range(i + 1, mu.size):
                ns *= mu[i] * mu[j] - 1.0
        return {"fold": float(np.real(np.prod(mu - 1.0))),
                "period-doubling": float(np.real(np.prod(mu + 1.0))),
                "neimark-sacker": float(np.real(ns))}


def floquet(monodromy: np.ndarray, field: np.ndarray) -> Floquet:
    """Multipliers of ``monodromy``; the trivial one is the eigenvalue whose eigenvector is
    most nearly parallel to the vector field ``field`` at the start point (among those within
    1e-3 of 1; else the one nearest 1)."""
    mu, V = np.linalg.eig(monodromy)
    f = field / max(np.linalg.norm(field), 1e-300)
    align = np.abs(np.conj(V).T @ f) / np.maximum(np.linalg.norm(V, axis=0), 1e-300)
    near = np.abs(mu - 1.0) < 1e-3
    i = int(np.argmax(np.where(near, align, -1.0))) if near.any() else int(np.argmin(np.abs(mu - 1.0)))
    rest = np.delete(mu, i)
    rest = rest[np.lexsort((-rest.imag, -np.abs(rest)))]
    return Floquet(np.concatenate([[mu[i]], rest]), float(abs(mu[i] - 1.0)))
