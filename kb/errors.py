"""The knowledge base's errors: one hierarchy, each class also a fitting builtin.

Errors about a file (a malformed ``.lp`` file, a broken integrity constraint)
carry ``path``, ``line`` and ``column`` and render as ``path:line:col: message``
followed by the source line and a caret under the column.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "ConstraintViolation",
    "DuplicateNameError",
    "GroundingTimeout",
    "KBEncodingError",
    "KBError",
    "KBLockTimeout",
    "KBSyntaxError",
    "NotEditableError",
    "SolvingTimeout",
    "UnknownEntityError",
    "UnknownKindError",
    "UnsafeNameError",
    "UnsatisfiableError",
    "render_location",
]


def render_location(path: str, line: int, column: int, message: str, source_line: str | None) -> str:
    """Render ``path:line:col: message`` plus the source line and a caret under ``column`` (1-based).

    >>> print(render_location("kb/x.lp", 2, 5, "syntax error", "a. b(:- c."))
    kb/x.lp:2:5: syntax error
        a. b(:- c.
            ^
    """
    head = f"{path}:{line}:{column}: {message}"
    if source_line is None:
        return head
    shown = source_line.rstrip("\n").expandtabs(1)
    caret = " " * max(column - 1, 0) + "^"
    return f"{head}\n    {shown}\n    {caret}"


class KBError(Exception):
    """Base class of every knowledge-base error."""


class KBSyntaxError(KBError, ValueError):
    """A malformed ``.lp`` file: a syntax error, an unsafe variable, anything clingo refuses.

    Attributes:
        path, line, column: where clingo (or the entity-file reader) found the problem.
        message: clingo's own message (collected through its ``logger=`` callback).
        source_line: the text of that line, when the file could be read.
        others: further ``(path, line, column, message)`` problems reported in the same run.
    """

    def __init__(
        self,
        path: str,
        line: int,
        column: int,
        message: str,
        source_line: str | None = None,
        others: tuple[tuple[str, int, int, str], ...] = (),
    ) -> None:
        self.path = path
        self.line = line
        self.column = column
        self.message = message
        self.source_line = source_line
        self.others = others
        text = render_location(path, line, column, message, source_line)
        if others:
            text += f"\n  (and {len(others)} more: " + "; ".join(
                f"{p}:{ln}:{col}: {msg}" for p, ln, col, msg in others[:5]
            ) + ")"
        super().__init__(text)


class KBEncodingError(KBSyntaxError):
    """A ``.lp`` file that is not UTF-8 text (a binary file, a file saved in Latin-1).

    Renders as one line, ``path: not UTF-8 text (byte 0x.. at line L, column C)``, as the
    workspace's YAML files do: a binary file's "line" and a caret under it tell nothing more.
    ``path``, ``line``, ``column`` and ``byte`` (the first byte that is not UTF-8) are kept.
    """

    def __init__(self, path: str, line: int, column: int, byte: int) -> None:
        self.byte = byte
        message = f"not UTF-8 text (byte 0x{byte:02x} at line {line}, column {column})"
        super().__init__(path, line, column, message)
        self.args = (f"{path}: {message}",)


@dataclass(frozen=True, slots=True)
class ConstraintViolation:
    """One integrity constraint that an answer set would have to break.

    ``text`` is the constraint's source text, ``instance`` the values of its
    variables in the violating ground instance (``{"X": "bob"}``).
    """

    path: str
    line: int
    column: int
    text: str
    instance: tuple[tuple[str, str], ...]

    def __str__(self) -> str:
        values = ", ".join(f"{name}={value}" for name, value in self.instance)
        where = f" with {values}" if values else ""
        return f"{self.path}:{self.line}:{self.column}: integrity constraint `{self.text}` is violated{where}"


class UnsatisfiableError(KBError, ValueError):
    """The program has no answer set, e.g. a new fact breaks an integrity constraint.

    Attributes:
        violations: the constraints found broken (empty when the program has no
            answer set for another reason, such as ``a :- not a.``).
    """

    def __init__(self, message: str, violations: tuple[ConstraintViolation, ...] = (), source_line: str | None = None) -> None:
        self.violations = violations
        text = message
        if violations:
            first = violations[0]
            text += "\n" + render_location(first.path, first.line, first.column, str(first).split(": ", 1)[1], source_line)
            for other in violations[1:5]:
                text += f"\n  also: {other}"
        super().__init__(text)


class UnsafeNameError(KBError, ValueError):
    """A surface name that cannot name an entity (empty, only punctuation, control characters, too long)."""


class DuplicateNameError(KBError, ValueError):
    """A name the knowledge base already has: adding it again would make a second entity by mistake.

    Attributes:
        existing: the identifier of the entity that already has the name.
    """

    def __init__(self, message: str, existing: str = "") -> None:
        self.existing = existing
        super().__init__(message)


class UnknownKindError(KBError, ValueError):
    """An entity kind the knowledge base does not have (see :data:`kb.KINDS`)."""


class UnknownEntityError(KBError, LookupError):
    """An identifier that names no entity of the knowledge base."""

    def __str__(self) -> str:  # LookupError would quote the message like a KeyError key
        return str(self.args[0]) if self.args else ""


class NotEditableError(KBError, ValueError):
    """An edit the knowledge base cannot make, e.g. removing an entity defined in a user's own file."""


class KBLockTimeout(KBError, TimeoutError):
    """The workspace's knowledge-base lock could not be taken in time."""


class GroundingTimeout(KBError, TimeoutError):
    """The program did not finish grounding in time (a user rule that derives without end)."""


class SolvingTimeout(KBError, TimeoutError):
    """The program grounded but did not finish solving in time (a user rule that is hard to solve).

    Attributes:
        seconds: the limit that was reached.
        paths: the user files the program holds (the shipped files solve at once).
    """

    def __init__(self, message: str, seconds: float = 0.0, paths: tuple[str, ...] = ()) -> None:
        self.seconds = seconds
        self.paths = paths
        super().__init__(message)
