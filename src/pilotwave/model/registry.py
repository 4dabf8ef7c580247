"""The models known by name: the paper's two (``get_model`` parses the other names)."""

from __future__ import annotations

from .base import Model
from .full import FULL
from .lowmemory import LOWMEMORY

MODELS: dict[str, Model] = {m.name: m for m in (FULL, LOWMEMORY)}
