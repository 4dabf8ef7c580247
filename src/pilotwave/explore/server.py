"""Serving the page: one Bokeh/Panel server on a local port, one ``ExploreView`` per session."""

from __future__ import annotations

import ipaddress
import socket
import sys
import threading
from pathlib import Path
from typing import Callable

LOOPBACK_NAMES = ("localhost",)


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and localhost (the only hosts served without a warning)."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def free_port(host: str) -> int:
    """A port the OS reports free on ``host`` (bound and released at once)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def url_of(host: str, port: int) -> str:
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/"


def warm_up() -> None:
    """Load the compiled kernels from numba's cache (or compile them) before the first map,
    on a thread, through the app's kernel gate: a map's kernel, then a clicked cell's."""
    from ..warmup import warm
    from .jobs import GATE

    with GATE.background():
        warm("lanes-full")
        warm("rows-full")


def make_server(store: Path | None, host: str, port: int):
    """The (not started) Panel server of the app on ``host:port``."""
    # imported here: Panel and Bokeh (heavy, optional: pilotwave[explore]) load only when the app
    # starts
    import panel as pn

    from .view import ExploreView

    def page():
        return ExploreView(store).panel()

    origins = [f"localhost:{port}", f"127.0.0.1:{port}"] if is_loopback(host) else ["*"]
    return pn.serve({"/": page}, port=port, address=host, websocket_origin=origins, show=False,
                    start=False, title="pilotwave explore", verbose=False)


def serve(store: Path | None = None, host: str = "127.0.0.1", port: int = 0,
          open_browser: bool = False, echo: Callable[[str], None] = print) -> None:
    """Run the app until Ctrl-C. ``port`` 0 picks a free one. Prints the URL."""
    if not is_loopback(host):
        sys.stderr.write(f"pilotwave: warning: serving on {host}, reachable from other machines; "
                         "the app has no authentication (anyone who can connect can run "
                         "computations and write stores here)\n")
    port = port or free_port(host)
    server = make_server(store, host, port)
    server.start()
    threading.Thread(target=warm_up, name="pilotwave-warm-up", daemon=True).start()
    url = url_of(host, port)
    echo(f"pilotwave explore: {url}  (Ctrl-C stops it)")
    if open_browser:
        # imported here: Panel and Bokeh (heavy, optional: pilotwave[explore]) load only when the
        # app starts
        import webbrowser

        webbrowser.open(url)
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        from .jobs import cancel_all

        cancel_all()
        server.stop()
        echo("pilotwave explore: stopped")
