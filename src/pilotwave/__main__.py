"""``python -m pilotwave`` runs the command-line interface."""

from .cli import main

main()
