"""The typer application object and the error handling every command shares."""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import numpy as np
import typer

from ._typer import flags_show_no_value

flags_show_no_value()   # a private typer hook: cli/_typer.py says why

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
    """Print exactly one JSON object on stdout (the --json contract, docs/cli.md).

    Strict JSON: a non-finite number (no period, no exponent, a diverged run) is ``null``, as
    ``json.loads`` of any language expects, never the bare ``NaN``/``Infinity`` of Python."""
    sys.stdout.write(json.dumps(strict_json(obj), allow_nan=False) + "\n")
    sys.stdout.flush()


def strict_json(o: Any) -> Any:
    """``o`` with numpy scalars and arrays as Python values and non-finite floats as None."""

    if isinstance(o, dict):
        return {k: strict_json(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [strict_json(v) for v in o]
    if isinstance(o, np.ndarray):
        return strict_json(o.tolist())
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if o is None or isinstance(o, (str, int, float, bool)):
        return o
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
