"""Reading the YAML parameter files of the dialog package with positioned errors."""

from __future__ import annotations

import copy
import functools
from typing import Any

import yaml

__all__ = ["read_yaml"]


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
