"""The errors of the POMDP toolkit.

Every error derives from :class:`POMDPError` and from the builtin that fits it
(``ValueError``; ``MemoryError`` for a model too large to solve), so callers can
catch either. Errors about a file (:class:`POMDPFileError`) carry ``path``,
``line`` and ``column`` and render as ``path:line:col: message`` followed by the
offending source line and a caret.
"""

from __future__ import annotations

__all__ = [
    "BeliefError",
    "CassandraError",
    "POMDPError",
    "POMDPFileError",
    "PolicyFileError",
    "SolverError",
    "SolverTooLargeError",
    "SymmetryError",
]


class POMDPError(ValueError):
    """Base of every error of the toolkit; raised itself for a POMDP whose parts do not fit together
    (shapes, names, probabilities)."""


class BeliefError(POMDPError):
    """A belief update that cannot be done, e.g. an observation of zero likelihood."""


class SymmetryError(POMDPError):
    """A symmetry description that does not fit the POMDP or is not an exact symmetry."""


class SolverError(POMDPError):
    """A POMDP or warm start the solver cannot work with (e.g. discount 1, wrong shape)."""


class SolverTooLargeError(SolverError, MemoryError):
    """A model whose matrices would not fit in the memory the solver may use (checked before building them).

    Attributes:
        needed, available: the estimated and the allowed bytes.
    """

    def __init__(self, message: str, needed: int = 0, available: int = 0) -> None:
        self.needed = needed
        self.available = available
        super().__init__(message)


class POMDPFileError(POMDPError):
    """A file (``.pomdp``, ``.policy``) that cannot be read.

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


class CassandraError(POMDPFileError):
    """A Cassandra ``.pomdp`` file with a syntax or consistency error."""


class PolicyFileError(POMDPFileError):
    """A SARSOP ``.policy`` (XML alpha-vector) file that cannot be read."""
