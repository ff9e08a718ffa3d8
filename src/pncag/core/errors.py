"""The package's own error for bad input.

Every validation in pncag (a value, a field, a file, an impossible geometry) raises :class:`InputError` or
a subclass, with a message that names the field, what was expected and what was found. The command line
prints such a message as ``pncag: error: ...`` and exits with code 2; any other exception is a bug and
keeps its traceback.
"""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Input that pncag's validation rejects (a ValueError, so callers that catch ValueError still do)."""
