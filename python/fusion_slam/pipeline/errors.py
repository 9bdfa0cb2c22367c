"""The one exception type of the pipeline: a mistake in what the user asked for."""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """A user mistake: a missing or unreadable input, a wrong file format, a bad parameter or an
    unknown simulator world. The message is one line, fit to show as it is."""
