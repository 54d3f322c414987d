"""The errors of the ``dialog`` package.

Every error derives from :class:`DialogError` and from the builtin that fits it,
so callers can catch either. Errors about a file (:class:`DialogFileError`)
carry ``path``, ``line`` and ``column`` and render as ``path:line:col: message``
followed by the offending source line and a caret.
"""

from __future__ import annotations

__all__ = [
    "BeliefError",
    "CassandraError",
    "DialogError",
    "DialogFileError",
    "ModelParamsError",
    "PolicyFileError",
]


class DialogError(Exception):
    """Base of every error raised by the ``dialog`` package."""


class BeliefError(DialogError, ValueError):
    """A belief update that cannot be done, e.g. an observation of zero likelihood."""


class ModelParamsError(DialogError, ValueError):
    """Dialog model parameters that are unknown, of the wrong type or out of range."""


class DialogFileError(DialogError, ValueError):
    """A file (``.pomdp``, ``.policy``, ``dialog.yaml``) that cannot be read.

    Attributes:
        message: what was expected and what was found.
        path: the file (or ``"<string>"``).
        line, column: 1-based position of the problem (0 when unknown).
        source_line: the text of that line, for the caret display.
    """

    def __init__(self, message: str, path: str = "<string>", line: int = 0, column: int = 0, source_line: str = "") -> None:
        self.message = message
        self.path = str(path)
        self.line = line
        self.column = column
        self.source_line = source_line.rstrip("\r\n")
        super().__init__(self.render())

    @property
    def location(self) -> str:
        """``path:line:col`` (just ``path`` when the position is unknown)."""
        if self.line <= 0:
            return self.path
        return f"{self.path}:{self.line}:{max(self.column, 1)}"

    @property
    def headline(self) -> str:
        """The one-line form ``path:line:col: message``."""
        return f"{self.location}: {self.message}"

    def render(self) -> str:
        """The headline, then the source line with a caret under the column."""
        text = self.headline
        if self.source_line and self.line > 0:
            caret = " " * (max(self.column, 1) - 1) + "^"
            text += f"\n    {self.source_line.expandtabs(1)}\n    {caret}"
        return text


class CassandraError(DialogFileError):
    """A Cassandra ``.pomdp`` file with a syntax or consistency error."""


class PolicyFileError(DialogFileError):
    """A SARSOP ``.policy`` (XML alpha-vector) file that cannot be read."""
