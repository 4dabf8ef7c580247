"""Command-line interface: thin wrappers that parse, validate and call the API.

Bad input exits with code 2 and one line on stderr, never a traceback (docs/cli.md, "Bad input").
"""

from __future__ import annotations

import sys

import typer

from ..errors import ParameterError
from ..solvers.cache import announce_compilation
from .app import app
from . import commands  # noqa: F401  (registers the commands on ``app``)

from ._typer import NO_ARGS as _NO_ARGS, click_exceptions as _cex


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    announce_compilation()      # a first run compiles kernels for a minute: say so on stderr
    command = typer.main.get_command(app)
    try:
        rc = command.main(args=argv, prog_name="pilotwave", standalone_mode=False)
    except ParameterError as exc:
        _fail(str(exc))
    except _NO_ARGS:  # the help text has been printed already
        sys.exit(0)
    except _cex.UsageError as exc:
        _fail(exc.format_message().replace("\n", " "))
    except (typer.Abort, KeyboardInterrupt):
        sys.stderr.write("pilotwave: interrupted\n")
        sys.exit(130)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except OSError as exc:  # an unwritable or unreadable path: say which, no traceback
        where = f" ({exc.filename})" if exc.filename else ""
        _fail(f"{exc.strerror or exc}{where}")
    except _cex.ClickException as exc:
        _fail(exc.format_message().replace("\n", " "))
    sys.exit(rc if isinstance(rc, int) else 0)


def _fail(message: str) -> None:
    sys.stderr.write(f"pilotwave: error: {message}\n")
    sys.exit(2)


__all__ = ["app", "main"]
