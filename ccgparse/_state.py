"""Quick pickling for frozen, slotted dataclasses (the compiled-lexicon cache stores thousands of them).

``dataclasses`` gives a frozen class with ``slots=True`` a ``__getstate__`` that calls
``fields()`` for every object pickled; with the names looked up once per class the state is the
same list of field values, written and read several times faster.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, TypeVar

__all__ = ["init_names", "quick_pickle"]

_C = TypeVar("_C", bound=type)


_INIT_NAMES: dict[type, tuple[str, ...]] = {}


def init_names(cls: type) -> tuple[str, ...]:
    """The names of ``cls``'s fields that its constructor takes, in order."""
    names = _INIT_NAMES.get(cls)
    if names is None:
        names = _INIT_NAMES[cls] = tuple(f.name for f in fields(cls) if f.init)
    return names


def quick_pickle(cls: _C) -> _C:
    """Give the dataclass ``cls`` (frozen, slotted) a ``__getstate__``/``__setstate__`` equal to the generated
    ones (the list of every field's value, in order), without ``fields()`` per object. Apply above ``@dataclass``."""
    names = tuple(f.name for f in fields(cls))
    setter = object.__setattr__

    def __getstate__(self: Any) -> list[Any]:
        return [getattr(self, name) for name in names]

    def __setstate__(self: Any, state: list[Any]) -> None:
        for name, value in zip(names, state):
            setter(self, name, value)

    setattr(cls, "__getstate__", __getstate__)
    setattr(cls, "__setstate__", __setstate__)
    return cls
