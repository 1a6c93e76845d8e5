"""``python -m sandbox`` runs the ``sandbox`` command."""

from .cli import entry_point

entry_point()
