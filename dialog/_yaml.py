"""Reading the YAML parameter files of the dialog package with positioned errors."""

from __future__ import annotations

import copy
import functools
import os
from typing import Any

import yaml

from grammars import WorkspaceFileError, read_workspace_text

__all__ = ["read_workspace_yaml_text", "read_yaml"]


def read_workspace_yaml_text(path: str | os.PathLike[str], workspace: str | os.PathLike[str], error: type[Exception]) -> str:
    """The text of the workspace's YAML file ``path``; a symbolic link out of the workspace, bytes that
    are not UTF-8, a directory of that name or a file that cannot be read become ``error("path: ...")``
    (one line, nothing of a link's target quoted)."""
    try:
        return read_workspace_text(path, workspace)
    except WorkspaceFileError as exc:
        raise error(str(exc)) from None
    except IsADirectoryError:
        raise error(f"{os.fspath(path)}: expected a YAML file, found a directory; remove it or move it out of the "
                    "workspace (without the file the shipped settings are used)") from None
    except OSError as exc:
        raise error(f"{os.fspath(path)}: cannot read: {exc.strerror or exc}") from None


def read_yaml(text: str, origin: str, error: type[Exception]) -> Any:
    """``yaml.safe_load(text)``; a syntax error becomes ``error("origin:line:col: not valid YAML: ...")``.

    The same text is parsed once per process (every agent reads the shipped ``agent.yaml``,
    ``nlg.yaml`` and ``dialog.yaml``; a web service starts one agent per dialog); each call gets
    its own copy, so a caller may change what it is given.
    """
    try:
        return copy.deepcopy(_parse(text))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{origin}:{mark.line + 1}:{mark.column + 1}" if mark is not None else origin
        raise error(f"{where}: not valid YAML: {getattr(exc, 'problem', exc)}") from None


@functools.lru_cache(maxsize=32)
def _parse(text: str) -> Any:
    return yaml.safe_load(text)
