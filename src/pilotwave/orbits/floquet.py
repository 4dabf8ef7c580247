"""Floquet multipliers of a periodic orbit from its monodromy matrix (docs/continuation.md).

For an orbit of period T (closed modulo x -> x + 2 pi n / B) the monodromy matrix
M = d phi_T / d y_0 maps the vector field at y_0 onto itself (f is invariant under the shift), so
one multiplier is exactly 1 with eigenvector f(y_0): the *trivial* multiplier. The others
decide stability: the orbit is asymptotically stable when all of them lie inside the unit
circle. Bifurcations of cycles cross the unit circle at +1 (fold), -1 (period doubling) or in a
complex pair (Neimark-Sacker, torus).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TRIVIAL_TOL = 1e-6   # |M f - f| / |f| above this flags an inaccurate orbit or monodromy


@dataclass(frozen=True)
class Floquet:
    multipliers: np.ndarray   # all n, the trivial one first, then by decreasing modulus
    trivial_error: float      # |M f - f| / |f|: how far the identity M f = f fails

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


def field_basis(field: np.ndarray) -> np.ndarray:
    """An orthonormal basis (a Householder reflector, symmetric) whose first column is
    +-field / |field|."""
    n = field.size
    u = field / max(np.linalg.norm(field), 1e-300)
    w = np.eye(n)[0] + math.copysign(1.0, u[0]) * u    # away from cancellation
    w /= np.linalg.norm(w)
    return np.eye(n) - 2.0 * np.outer(w, w)


def floquet(monodromy: np.ndarray, field: np.ndarray) -> Floquet:
    """Multipliers of ``monodromy`` by deflating the known eigenvector: in a basis Q whose first
    column is the vector field ``field`` at the start point, Q^T M Q has first column e_1 (since
    M f = f), so the trivial multiplier is its (1, 1) entry and the nontrivial ones are the
    eigenvalues of the trailing block. No eigenvalue is chosen, so a nontrivial multiplier at or
    near +1 (a fold, or the doubled orbit at a period doubling) cannot be mistaken for the
    trivial one. ``trivial_error`` is |M f - f| / |f|, the residual of that identity."""
    Q = field_basis(np.asarray(field, float))
    R = Q.T @ monodromy @ Q
    trivial = R[0, 0]
    error = float(math.hypot(trivial - 1.0, float(np.linalg.norm(R[1:, 0]))))
    rest = np.linalg.eigvals(R[1:, 1:]).astype(complex)
    rest = rest[np.lexsort((-rest.imag, -np.abs(rest)))]
    return Floquet(np.concatenate([[complex(trivial)], rest]), error)
