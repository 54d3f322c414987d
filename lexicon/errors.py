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

__all__ = [
    "LexiconError",
    "LexiconSyntaxError",
    "LexiconTypeError",
    "LexiconWriteError",
]


class LexiconError(Exception):
    """Base of every lexicon error.

    Args:
        message: what was expected and what was found, without the position.
        path: the file, or ``None`` for text given in code.
        line, column: 1-based position, or ``None`` when the error has none.
        source_line: the text of that line, shown under the message with a caret.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
        source_line: str | None = None,
    ) -> None:
        self.message = message
        self.path = path
        self.line = line
        self.column = column
        self.source_line = source_line
        super().__init__(self.render())

    def render(self) -> str:
        """The full text: ``path:line:col: message``, then the source line and a caret."""
        if self.line is None:
            return self.message if self.path is None else f"{self.path}: {self.message}"
        where = f"{self.path or '<string>'}:{self.line}:{self.column or 1}: {self.message}"
        if self.source_line is None:
            return where
        shown = self.source_line.rstrip("\r\n").replace("\t", " ")
        caret = " " * max(0, (self.column or 1) - 1) + "^"
        return f"{where}\n    {shown}\n    {caret}"

    def __str__(self) -> str:
        return self.render()


class LexiconSyntaxError(LexiconError, ValueError):
    """A lexicon or types file line that does not parse (including its category or meaning)."""


class LexiconTypeError(LexiconError, TypeError):
    """An entry, lexeme or template whose meaning does not type-check under the type hierarchy."""


class LexiconWriteError(LexiconError, ValueError):
    """A lexicon change that is refused (unsafe or invalid name, unknown type, a result that would not load)."""
