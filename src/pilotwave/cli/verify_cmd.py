"""`pilotwave verify`: check every object of a sweep store, and with --repair recompute what is
damaged (docs/sweeps.md, "Integrity")."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ParameterError
from .app import app, emit_json

EXIT_DAMAGED = 3


@app.command()
def verify(
    store: Annotated[Path, typer.Argument(help="a sweep store (.zarr) written by `pilotwave sweep`")],
    repair: Annotated[bool, typer.Option("--repair", help="restore damaged metadata and recompute "
                                                          "every damaged or missing chunk")] = False,
    wait: Annotated[bool, typer.Option("--wait", help="with --repair: wait for another writer "
                                                      "instead of refusing")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Check a sweep store's checksums, digests and metadata; exit 3 if anything is damaged."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..sweep import run_sweep_report
    from ..sweep.integrity import verify as check
    from ..sweep.spec import spec_from_json
    from ..sweep.store import read_attrs, store_kind

    if store_kind(store) != "sweep":
        raise ParameterError("store", str(store), "is not a pilotwave sweep store")
    if not repair:
        damage = check(store)
        done = None
    else:
        spec = spec_from_json(read_attrs(store)["spec"])
        report = run_sweep_report(spec, store, progress=not as_json, wait=wait)
        damage = report.damage
        done = report.computed
    found = damage.lines() if damage is not None else []
    if as_json:
        emit_json({"store": str(store), "intact": not found, "problems": found,
                   "data_checked": damage is None or damage.data_checked,
                   "repaired": repair, "recomputed": done})
    else:
        for line in found:
            typer.echo(f"{store}: {line}")
        if repair:
            typer.echo(f"{store}: repaired, {done} trajectories recomputed" if found or done
                       else f"{store}: intact")
        elif found:
            sys.stderr.write(f"pilotwave: error: store {store} is damaged ({len(found)} "
                             f"problem(s)); repair it with: pilotwave verify --repair {store}\n")
        else:
            typer.echo(f"{store}: intact")
    if found and not repair:
        raise typer.Exit(EXIT_DAMAGED)
