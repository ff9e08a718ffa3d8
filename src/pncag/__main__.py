"""``python -m pncag``: the command-line interface."""

from .cli import console

console()
