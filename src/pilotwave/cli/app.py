"""The typer application object and the error handling every command shares."""

from __future__ import annotations

import json
import sys
from typing import Any

import typer

app = typer.Typer(
    name="pilotwave",
    help="Dynamics of a walking-droplet wave-particle entity in a sinusoidal potential.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root() -> None:
    """Dynamics of a walking-droplet wave-particle entity in a sinusoidal potential."""


def emit_json(obj: dict[str, Any]) -> None:
    """Print exactly one JSON object on stdout (the --json contract of DESIGN Sec. 6)."""
    sys.stdout.write(json.dumps(obj, allow_nan=True, default=_jsonable) + "\n")
    sys.stdout.flush()


def _jsonable(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
