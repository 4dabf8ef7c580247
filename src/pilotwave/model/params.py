"""Physical parameters and initial-condition rules (paper Sec. II; docs/models.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_finite, check_range

IC_KINDS = ("stationary", "walker", "custom")


@dataclass(frozen=True)
class Params:
    """Dimensionless parameters of the paper's eq. (2)-(3).

    sigma : inverse dimensionless mass (``1/sigma`` multiplies the acceleration), > 0
    r     : wave-memory force coefficient, >= 0
    A     : amplitude of the sinusoidal force ``A sin(B x)``, >= 0
    B     : wavelength ratio lambda_F / lambda_potential, >= 0 (> 0 wherever pi/B is used)

    Validation happens here, once: a ``Params`` that exists is valid.
    """

    sigma: float
    r: float
    A: float
    B: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma", check_range("sigma", self.sigma, gt=0.0))
        object.__setattr__(self, "r", check_range("r", self.r, ge=0.0))
        object.__setattr__(self, "A", check_range("A", self.A, ge=0.0))
        object.__setattr__(self, "B", check_range("B", self.B, ge=0.0))

    @property
    def wavelength(self) -> float:
        """Period of the external potential, 2 pi / B."""
        return 2.0 * math.pi / require_positive_B(self.B)

    def as_dict(self) -> dict[str, float]:
        return {"sigma": self.sigma, "r": self.r, "A": self.A, "B": self.B}


# largest |initial position|: a double's spacing is 1.2e-4 at 1e12 (x of a walker after a run
# is resolved to better than 1e-7 of its displacement), 2 at 1e16 (the motion is lost)
MAX_POSITION = 1e12
# largest |B x0|: the kernels' sine is exact below 2^30 (numerics/sincos.py) and NaN beyond; half
# of that leaves the motion of any run of practical length room
MAX_PHASE = 2.0**29


def require_positive_B(B: float) -> float:
    if not B > 0.0:
        raise ParameterError("B", B, "must be > 0 when the initial position pi/B (or the "
                             "potential wavelength 2 pi/B) is needed")
    return B


@dataclass(frozen=True)
class InitialCondition:
    """An initial-condition rule, named as in the paper (docs/models.md, "Initial conditions").

    ``stationary``: (pi/B, 0, 0, 0), the trough equilibrium; ``pi/B`` is computed in double
        precision and nothing is added, so the round-off in sin(B*pi/B) ~ 1e-16 is the only
        perturbation (the paper's MATLAB set-up). ``perturbation`` adds a chosen offset to X.
    ``walker``: (pi/B, sqrt(r-1), sqrt(r-1), r-1), the free steady walker; needs r > 1.
    ``custom``: (x0, X0, X0, X0**2) (Figs. 6c-f and 7); ``x0`` defaults to pi/B.
    """

    kind: str = "stationary"
    x0: float | None = None
    X0: float | None = None
    perturbation: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in IC_KINDS:
            raise ParameterError("ic", self.kind, f"must be one of {', '.join(IC_KINDS)}")
        if self.x0 is not None:
            object.__setattr__(self, "x0", check_finite("x0", self.x0))
        if self.X0 is not None:
            object.__setattr__(self, "X0", check_finite("X0", self.X0))
        object.__setattr__(self, "perturbation", check_finite("perturbation", self.perturbation))
        if self.kind == "custom" and self.X0 is None:
            raise ParameterError("X0", None, "is required with the custom initial condition")
        if self.kind != "custom" and (self.x0 is not None or self.X0 is not None):
            raise ParameterError("ic", self.kind, "x0 and X0 are only used with --ic custom")

    def position(self, params: Params) -> float:
        """Initial particle position: ``x0`` if given, else pi/B (exactly ``math.pi / B``).

        |x0| is limited to MAX_POSITION: further out a double cannot resolve the motion (its
        spacing exceeds 1e-4 beyond 1e12, 1 beyond 1e16), and velocities computed from
        positions would be silently wrong."""
        if self.x0 is not None:
            x0 = self.x0
            if not abs(x0) <= MAX_POSITION:
                raise ParameterError("x0", x0, f"must satisfy |x0| <= {MAX_POSITION:g} (beyond, "
                                     "floating point cannot resolve the particle's motion)")
            if not abs(params.B * x0) < MAX_PHASE:
                raise ParameterError("x0", x0, f"puts the potential's phase B x0 = "
                                     f"{params.B * x0:.3g} beyond {MAX_PHASE:.3g}, outside the "
                                     "range of the kernels' sine: shift x0 by a multiple of the "
                                     "wavelength 2 pi/B (the potential is periodic)")
            return x0
        x0 = math.pi / require_positive_B(params.B)
        if not x0 <= MAX_POSITION:
            raise ParameterError("B", params.B, f"puts the start pi/B = {x0:.3g} beyond "
                                 f"{MAX_POSITION:g}, where floating point cannot resolve the "
                                 "motion: use B >= pi/1e12 or give --x0")
        return x0

    def checked(self, y: np.ndarray) -> np.ndarray:
        """``y`` if every component is finite, else a ParameterError naming the culprit."""
        if not np.all(np.isfinite(y)):
            name = "X0" if self.kind == "custom" else "perturbation"
            raise ParameterError(name, self.X0 if self.kind == "custom" else self.perturbation,
                                 "gives a non-finite initial state (X0**2 overflows)")
        return y

    def describe(self) -> str:
        s = self.kind
        if self.kind == "custom":
            s += f"(x0={'pi/B' if self.x0 is None else repr(self.x0)}, X0={self.X0!r})"
        if self.perturbation:
            s += f"+dX={self.perturbation!r}"
        return s
