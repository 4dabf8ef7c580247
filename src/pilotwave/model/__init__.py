"""Models: parameters, initial conditions and right-hand sides (paper eqs. 3, 8-9)."""

from __future__ import annotations

from ..errors import ParameterError
from .base import Model
from .full import FULL, equilibrium, free_walker, free_walker_speed
from .lowmemory import LOWMEMORY
from .params import IC_KINDS, InitialCondition, Params

MODELS: dict[str, Model] = {m.name: m for m in (FULL, LOWMEMORY)}


def get_model(name: str | Model) -> Model:
    """Look a model up by name (``full`` or ``lowmemory``)."""
    if isinstance(name, Model):
        return name
    try:
        return MODELS[name]
    except KeyError:
        raise ParameterError("model", name, f"must be one of {', '.join(MODELS)}") from None


__all__ = ["FULL", "LOWMEMORY", "MODELS", "IC_KINDS", "InitialCondition", "Model", "Params",
           "equilibrium", "free_walker", "free_walker_speed", "get_model"]
