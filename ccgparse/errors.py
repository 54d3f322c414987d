"""The ccgparse error hierarchy.

Every error derives from :class:`CCGParseError` and from the builtin that fits
(``ValueError`` for malformed text, ``TypeError`` for ill-typed logical forms), so
callers may catch either. Errors about a position in a text or file carry
``path``, ``line`` and ``column`` (both 1-based) and render as::

    path:line:col: message
        source line
        ^
"""

from __future__ import annotations

__all__ = [
    "CCGParseError",
    "CategorySyntaxError",
    "LogicSyntaxError",
    "LogicTypeError",
    "ParserConfigError",
    "ParserInputError",
    "PositionedError",
    "TypeFileError",
]


class PositionedError(Exception):
    """An error about a place in a text or file, rendered ``path:line:col: message`` + line + caret.

    Args:
        message: what was expected and what was found, without position.
        path: the file (or ``None`` for a string given in code).
        line, column: 1-based position of the problem, or ``None`` when it has none.
        source_line: the text of that line, shown under the message with a caret.

    The bare message stays available as ``.message`` so a caller that parses a
    piece of a larger file can re-raise with its own position. Other packages that
    build on ccgparse (the lexicon) derive their own error bases from it.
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


class CCGParseError(PositionedError):
    """Base of every ccgparse error (see :class:`PositionedError` for the position attributes)."""


class LogicSyntaxError(CCGParseError, ValueError):
    """A logical form or a semantic type that does not parse."""


class LogicTypeError(CCGParseError, TypeError):
    """A logical form that is ill-typed under the type hierarchy (or does not reduce)."""


class CategorySyntaxError(CCGParseError, ValueError):
    """A syntactic category that does not parse."""


class TypeFileError(CCGParseError, ValueError):
    """A malformed line in a types file (``child < parent``), or a cycle in the hierarchy."""


class ParserInputError(CCGParseError, ValueError):
    """Input the parser cannot take at all (e.g. a non-string), as opposed to text it merely cannot parse."""


class ParserConfigError(CCGParseError, ValueError):
    """A :class:`~ccgparse.parser.ParserConfig` value out of range (unknown rule name, bad budget ...)."""
