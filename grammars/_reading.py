"""Reading a workspace's own files: only what is in the workspace, only UTF-8 text.

A workspace file (``kb/*.lp``, ``lexicon/*.ccg``, ``agent.yaml``, ``nlg.yaml``, ``dialog.yaml``,
``study.yaml``) that is a symbolic link to a place outside the workspace is refused: following it
would read, and quote in an error message, a file the workspace's owner never meant to give the
robot (``kb/x.lp -> /etc/shadow``). A link to another file of the same workspace is fine. A file
that is not UTF-8 is refused with the byte, line and column of the first bad byte.

>>> decode_utf8(b"a: 1\\nb: \\xff\\n", "agent.yaml")
Traceback (most recent call last):
...
grammars._reading.WorkspaceFileError: agent.yaml: not UTF-8 text (byte 0xff at line 2, column 4)
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "WorkspaceFileError",
    "decode_utf8",
    "link_out_of_workspace",
    "read_workspace_text",
    "refuse_link_out",
    "utf8_error_position",
]


class WorkspaceFileError(ValueError):
    """A workspace file that is refused: a symbolic link out of the workspace, or not UTF-8 text.

    Renders as ``path: message``; ``path`` and ``message`` are kept as attributes.
    """

    def __init__(self, path: str | os.PathLike[str], message: str) -> None:
        self.path = os.fspath(path)
        self.message = message
        super().__init__(f"{self.path}: {message}")


def link_out_of_workspace(path: str | os.PathLike[str], workspace: str | os.PathLike[str]) -> bool:
    """Whether ``path`` (inside ``workspace``) is, or lies under, a symbolic link whose target is
    outside ``workspace``. A path that does not exist is no link (its reader says it is missing)."""
    place = Path(path)
    if not os.path.lexists(place):
        return False
    root = Path(os.path.realpath(workspace))
    real = Path(os.path.realpath(place))
    return real != root and root not in real.parents


def refuse_link_out(path: str | os.PathLike[str], workspace: str | os.PathLike[str]) -> None:
    """Raise :class:`WorkspaceFileError` when ``path`` is a symbolic link out of ``workspace``.

    The message names the link, never its target or the target's content.
    """
    if link_out_of_workspace(path, workspace):
        raise WorkspaceFileError(path, "a symbolic link out of the workspace; refused")


def decode_utf8(raw: bytes, path: str | os.PathLike[str]) -> str:
    """``raw`` as UTF-8 text.

    Raises:
        WorkspaceFileError: ``path: not UTF-8 text (byte 0x.. at line L, column C)`` at the first
            byte that is not UTF-8 (the column counts characters, as an editor does).
    """
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, column = utf8_error_position(raw, exc)
        raise WorkspaceFileError(path, f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at line {line}, column {column})") from None


def utf8_error_position(raw: bytes, error: UnicodeDecodeError) -> tuple[int, int]:
    """The line and column (in characters, as an editor counts) of the first byte of ``raw`` that
    ``error`` found not UTF-8.

    >>> raw = b"\\xc3\\xa9\\nab\\xff"
    >>> try:
    ...     raw.decode("utf-8")
    ... except UnicodeDecodeError as exc:
    ...     utf8_error_position(raw, exc)
    (2, 3)
    """
    good = raw[: error.start].decode("utf-8")
    return good.count("\n") + 1, len(good) - (good.rfind("\n") + 1) + 1


def read_workspace_text(path: str | os.PathLike[str], workspace: str | os.PathLike[str]) -> str:
    """The UTF-8 text of the workspace file ``path``.

    Raises:
        WorkspaceFileError: a symbolic link out of ``workspace``, or bytes that are not UTF-8.
        OSError: the file cannot be read (``FileNotFoundError``, ``IsADirectoryError`` ...).
    """
    refuse_link_out(path, workspace)
    return decode_utf8(Path(path).read_bytes(), path)
