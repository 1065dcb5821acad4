"""``python -m contourfeed`` runs the command line."""

from contourfeed.cli import run

run()
