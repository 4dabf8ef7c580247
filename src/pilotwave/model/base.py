"""The model interface shared by every system pilotwave integrates."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .params import InitialCondition, Params


@dataclass(frozen=True)
class Model:
    """A first-order autonomous system ``y' = f(y; p)`` that the solver kernels accept.

    ``rhs(y, p, out)`` and ``jvp(y, p, v, out)`` (Jacobian times a vector, for the variational
    equations of the Lyapunov exponent) are numba-compiled; ``p`` is a float64 vector built by
    ``pack``. Index 0 of the state is always the particle position x and index 1 its velocity.

    The paper's two models also define their equations on strided storage (``rhs_at``,
    ``jvp_at`` in their modules, with ``rhs``/``jvp`` the stride-1 case), which lets their
    batches run in the lane kernel (``solvers.lanes.LANE_MODELS``).
    """

    name: str
    variables: tuple[str, ...]
    rhs: Callable
    jvp: Callable
    pack: Callable[[Params], np.ndarray]
    initial_state: Callable[[Params, InitialCondition], np.ndarray]
    jacobian: Callable[[Params, np.ndarray], np.ndarray]
    description: str = ""

    @property
    def dim(self) -> int:
        return len(self.variables)
