"""`pilotwave explore`: the interactive browser app (live maps, click-to-orbit, stores)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .app import app


@app.command()
def explore(
    store: Annotated[Optional[Path], typer.Argument(help="a sweep store (.zarr) to show "
                                                         "(default: a live map)")] = None,
    host: Annotated[str, typer.Option("--host", help="address to bind (default loopback; any "
                                                     "other host is reachable without a password)")] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", help="port (0: a free one)")] = 0,
    open_browser: Annotated[bool, typer.Option("--open", help="open the page in a browser")] = False,
) -> None:
    """Start the interactive web app on HOST:PORT and print its URL (Ctrl-C stops it)."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..errors import ParameterError

    if not 0 <= port <= 65535:
        raise ParameterError("port", port, "must be between 0 and 65535")
    try:  # Panel (on Bokeh) is a heavy optional dependency: imported only by this command
        import panel  # noqa: F401
    except ImportError:
        sys.stderr.write("pilotwave: error: explore needs Panel: pip install "
                         "\"pilotwave[explore]\"\n")
        raise typer.Exit(2) from None
    from ..explore.server import serve
    from ..explore.stored import StoredMap

    if store is not None:
        StoredMap.open(store)   # a path that is not a sweep store: the one-line error, exit 2
    serve(store, host=host, port=port, open_browser=open_browser, echo=typer.echo)
