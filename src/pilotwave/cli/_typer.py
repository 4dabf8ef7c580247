"""The private parts of typer (and of the click copy it ships) that the CLI uses, in one place.

Why each is used:

* ``typer._click.exceptions`` (typer >= 0.16 vendors its own click; older typer uses click
  itself): the CLI runs the command with ``standalone_mode=False`` so that every error becomes
  one line on stderr with exit code 2 (docs/cli.md, "Bad input"), which needs click's exception
  classes (``UsageError``, ``ClickException``, ``NoArgsIsHelpError``).
* ``typer.core.TyperOption.display_type_rich``: typer's rich help prints a flag's type
  (``--json <bool>``) as if it took a value; wrapping it prints none for flags and counters, as
  click's plain help does. On a typer without it nothing is patched (the help shows the type).

Checked on: typer 0.29.3 with click 8.5.1 (the versions in this venv, `pip show typer click`),
the only ones run here. The fallbacks are for older typer (pyproject.toml allows >= 0.12, whose
click is a separate package): not run on them.
"""

from __future__ import annotations

from typer import core

try:  # typer >= 0.16 ships its own copy of click
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover - older typer uses click itself
    from click import exceptions as click_exceptions

# "no arguments: the help was printed" (its name differs between click versions)
NO_ARGS = tuple(getattr(click_exceptions, n) for n in ("NoArgsIsHelpError", "NoArgsIsHelp")
                if hasattr(click_exceptions, n))


def flags_show_no_value() -> None:
    """Make typer's rich help print no value type for flags and counters (idempotent)."""
    option = getattr(core, "TyperOption", None)
    original = getattr(option, "display_type_rich", None)
    if original is None or getattr(original, "_pilotwave", False):
        return

    def display_type_rich(self, ctx):
        return None if (self.is_flag or self.count) else original(self, ctx)

    display_type_rich._pilotwave = True  # type: ignore[attr-defined]
    option.display_type_rich = display_type_rich
