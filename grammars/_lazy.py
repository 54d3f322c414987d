"""Package faces that import their modules on first use.

``ccgdialog --help`` and the error classes must not pay for numpy, scipy, clingo,
lark and the solver; a package's ``__init__`` therefore maps each public name to the
module that defines it, and the module is imported the first time the name is read.
It lives here, in the bottom layer, so that every package's face (``kb``, ``lexicon``,
``dialog`` and its sub-packages) uses the same one.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_face"]


def lazy_face(package: str, exports: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package`` whose public names live in ``exports`` ({name: module})."""
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
