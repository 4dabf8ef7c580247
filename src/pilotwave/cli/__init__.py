"""Command-line interface: thin wrappers that parse, validate and call the API.

Bad input exits with code 2 and one line on stderr, never a traceback (DESIGN Sec. 6).
"""

from __future__ import annotations

import sys

import click
import typer

from ..errors import ParameterError
from .app import app
from . import commands  # noqa: F401  (registers the commands on ``app``)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    command = typer.main.get_command(app)
    try:
        rc = command.main(args=argv, prog_name="pilotwave", standalone_mode=False)
    except ParameterError as exc:
        _fail(str(exc))
    except click.exceptions.NoArgsIsHelp as exc:  # pragma: no cover - click prints help itself
        sys.exit(0)
    except click.exceptions.UsageError as exc:
        _fail(exc.format_message().replace("\n", " "))
    except click.exceptions.Abort:
        sys.stderr.write("pilotwave: aborted\n")
        sys.exit(130)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.exceptions.ClickException as exc:
        _fail(exc.format_message().replace("\n", " "))
    sys.exit(rc if isinstance(rc, int) else 0)


def _fail(message: str) -> None:
    sys.stderr.write(f"pilotwave: error: {message}\n")
    sys.exit(2)


__all__ = ["app", "main"]
