"""Models: parameters, initial conditions and right-hand sides (paper eqs. 3, 7-8)."""

from __future__ import annotations

from ..errors import ParameterError
from .base import Model
from .full import FULL, equilibrium, free_walker, free_walker_speed
from .disorder import model_from_spec
from .lowmemory import LOWMEMORY
from .params import IC_KINDS, InitialCondition, Params
from .registry import MODELS


def get_model(name: str | Model) -> Model:
    """Look a model up by name: ``full``, ``lowmemory``, a multi-mode spec such as
    ``multimode[wave=bessel,modes=32]``, any of them followed by
    ``+disorder[kind=phase,strength=0.3,seed=7]`` (the names models carry, so a stored name
    rebuilds its model)."""
    if isinstance(name, Model):
        return name
    if name in MODELS:
        return MODELS[name]
    if isinstance(name, str) and (name.startswith("multimode") or "+disorder[" in name):
        return model_from_spec(name)
    raise ParameterError("model", name, "must be full, lowmemory or multimode[...] "
                         "(optionally +disorder[...])")


__all__ = ["FULL", "LOWMEMORY", "MODELS", "IC_KINDS", "InitialCondition", "Model", "Params",
           "equilibrium", "free_walker", "free_walker_speed", "get_model"]
