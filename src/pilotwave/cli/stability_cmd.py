"""`pilotwave stability`: linear stability of the stationary state x = k pi/B (docs/cli.md)."""

from __future__ import annotations

import math
from typing import Annotated

import typer

from ..model import Params
from ..stability import StabilityResult, analyze
from .app import app, emit_json


@app.command()
def stability(
    sigma: Annotated[float, typer.Option("--sigma", help="Inverse mass sigma (> 0).")],
    r: Annotated[float, typer.Option("--r", help="Wave-memory force coefficient r (>= 0).")],
    A: Annotated[float, typer.Option("--A", help="Potential force amplitude A (>= 0).")],
    B: Annotated[float, typer.Option("--B", help="Wavelength ratio B (>= 0; B = 0: no potential).")],
    k: Annotated[int, typer.Option("--k", help="State x = k pi/B: odd a trough, even a peak.")] = 1,
    model: Annotated[str, typer.Option("--model", help="full (eq. 3) | lowmemory (eqs. 7-8)")] = "full",
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Eigenvalues and stability of the stationary state x = k pi/B (paper eqs. 4-6, App. A)."""
    result = analyze(Params(sigma, r, A, B), k=k, model=model)
    if as_json:
        emit_json(result.to_json())
    else:
        typer.echo(summary(result))


def summary(result: StabilityResult) -> str:
    """A few readable lines describing ``result``."""
    p = result.params
    verdict = "stable" if result.stable else "unstable"
    lines = [
        f"{result.model} model, x = {f'{result.k} pi/B' if p.B > 0 else 'any (B = 0: no potential)'}, "
        f"sigma={p.sigma:g} r={p.r:g} "
        f"A={p.A:g} B={p.B:g}: {verdict} (max Re lambda = {result.max_real_part:.6g})",
        "eigenvalues: " + ", ".join(f"{z.real:.6g}{z.imag:+.6g}i" for z in result.eigenvalues),
        f"boundary r_c = {_maybe(result.r_c)}, onset frequency omega = {_maybe(result.omega)}",
        f"discriminant = {result.discriminant:.6g} "
        f"({'all real' if result.roots_real else 'a complex pair'})",
        f"Descartes: {result.descartes.describe()}",
    ]
    return "\n".join(lines)


def _maybe(x: float) -> str:
    return "none (a peak is unstable for every r)" if math.isnan(x) else f"{x:.6g}"
