"""Reading the YAML parameter files of the dialog package with positioned errors."""

from __future__ import annotations

from typing import Any

import yaml

__all__ = ["read_yaml"]


def read_yaml(text: str, origin: str, error: type[Exception]) -> Any:
    """``yaml.safe_load(text)``; a syntax error becomes ``error("origin:line:col: not valid YAML: ...")``."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{origin}:{mark.line + 1}:{mark.column + 1}" if mark is not None else origin
        raise error(f"{where}: not valid YAML: {getattr(exc, 'problem', exc)}") from None
