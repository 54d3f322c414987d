"""The lexicon error hierarchy.

Every error derives from :class:`LexiconError` and from the builtin that fits
(``ValueError`` for malformed files or refused input, ``TypeError`` for meanings
that do not type-check). Errors about a place in a file carry ``path``, ``line``
and ``column`` (1-based) and render as::

    path:line:col: message
        source line
        ^
"""

from __future__ import annotations

from ccgparse.errors import PositionedError

__all__ = [
    "LexiconError",
    "LexiconFileError",
    "LexiconSyntaxError",
    "LexiconTypeError",
    "LexiconWriteError",
]


class LexiconError(PositionedError):
    """Base of every lexicon error.

    Carries ``message``, ``path``, ``line``, ``column`` and ``source_line`` and renders
    as ``path:line:col: message`` with the line and a caret (:class:`ccgparse.errors.PositionedError`).
    """


class LexiconFileError(LexiconError, ValueError):
    """A workspace lexicon file the robot cannot work with: its base lexicon missing, empty or a
    directory, or a symbolic link out of the workspace."""


class LexiconSyntaxError(LexiconError, ValueError):
    """A lexicon or types file line that does not parse (including its category or meaning)."""


class LexiconTypeError(LexiconError, TypeError):
    """An entry, lexeme or template whose meaning does not type-check under the type hierarchy."""


class LexiconWriteError(LexiconError, ValueError):
    """A lexicon change that is refused (unsafe or invalid name, unknown type, a result that would not load)."""
