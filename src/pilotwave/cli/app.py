"""The typer application object and the error handling every command shares."""

from __future__ import annotations

import json
import sys
from typing import Any

import typer

def _flags_show_no_value() -> None:
    """typer's rich help prints a flag's type (``--json <bool>``) as if it took a value; print
    none for flags and counters, as click's plain help does. (A no-op on a typer without
    ``TyperOption.display_type_rich``.)"""
    from typer import core

    option = getattr(core, "TyperOption", None)
    original = getattr(option, "display_type_rich", None)
    if original is None or getattr(original, "_pilotwave", False):
        return

    def display_type_rich(self, ctx):
        return None if (self.is_flag or self.count) else original(self, ctx)

    display_type_rich._pilotwave = True  # type: ignore[attr-defined]
    option.display_type_rich = display_type_rich


_flags_show_no_value()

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
    import math

    import numpy as np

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
