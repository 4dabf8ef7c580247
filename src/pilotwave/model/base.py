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
    ``jvp_at`` and both at once, ``rhs_jvp_at``, in their modules, with ``rhs``/``jvp`` the
    stride-1 case), which lets their
    batches run in the lane kernel (``solvers.lanes.LANE_MODELS``).

    For developers: adding a model (docs/architecture.md, "Adding a model"). Build one
    ``Model`` with

    ``name``           a string; ``get_model`` rebuilds the paper's models from it, a model of
                       your own is passed as the object itself (``RunConfig(model=M)``,
                       ``trajectory(..., model=M)``, ``make_spec(..., model=M)``).
    ``variables``      the state's names; index 0 is the position x, index 1 the velocity X
                       (the features, the period test and the classes read these two).
    ``rhs(y, p, out)`` writes y' into ``out``; a module-level ``@numba.njit(cache=True)``
                       function (the kernel is compiled once per right-hand side and cached
                       on disk; a closure cannot be cached). No fastmath.
    ``jvp(y, p, v, out)`` writes J(y) v into ``out`` (the variational equations of the
                       Lyapunov exponent), a numba function like ``rhs``.
    ``pack(params)``   the float64 vector ``p`` both receive, built from ``Params(sigma, r,
                       A, B)`` (the four sweepable parameters, whatever they mean for you).
    ``initial_state(params, ic)`` the state for an ``InitialCondition`` (``stationary``,
                       ``walker``, ``custom``), as a float64 array of length ``dim``.
    ``jacobian(params, y)`` the dense Jacobian in Python, for the step cap of the ``default``
                       and ``reference`` presets (its spectral radius at y0, x = 0, x = pi/B).

    Nothing else: such a model runs in the one-trajectory kernel (``prange`` over
    trajectories for a batch), through ``simulate``, ``classify_point``, ``evaluate_points`` and
    sweeps, bitwise the same for any batch size. The lane kernel additionally needs the
    strided equations and an entry in ``solvers.lanes.LANE_MODELS``; it is a speed-up only.
    tests/test_extension.py builds a damped driven pendulum this way.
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
