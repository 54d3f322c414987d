"""Typed Python values of ASP terms, as :meth:`kb.KnowledgeBase.atoms` returns them.

An ASP term becomes: a number → ``int``; a string → ``str``; a constant →
:class:`Identifier` (a ``str`` subclass, so ``Identifier("coffee") == "coffee"``,
but ``isinstance`` tells a constant from a string); a tuple → ``tuple``; any
other function term → :class:`Term`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import clingo

__all__ = ["Identifier", "Term", "Value", "to_value"]


class Identifier(str):
    """An ASP constant such as ``coffee``; equal to the plain string of its name."""

    __slots__ = ()

    def __repr__(self) -> str:
        return f"Identifier({str(self)!r})"


@dataclass(frozen=True, slots=True)
class Term:
    """A compound ASP term ``name(arg, ...)`` (or ``#inf`` / ``#sup`` with no arguments)."""

    name: str
    arguments: tuple["Value", ...]

    def __str__(self) -> str:
        if not self.arguments:
            return self.name
        inner = ", ".join(_render(a) for a in self.arguments)
        return f"{self.name}({inner})"


Value = Union[int, str, Identifier, tuple, Term]


def _render(value: Value) -> str:
    if isinstance(value, Identifier):
        return str(value)
    if isinstance(value, str):
        return str(clingo.String(value))
    if isinstance(value, tuple):
        inner = ", ".join(_render(v) for v in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    return str(value)


def to_value(symbol: clingo.Symbol) -> Value:
    """Convert one clingo symbol to its typed Python value.

    >>> to_value(clingo.parse_term('f(1, "a", b, (c, 2))'))
    Term(name='f', arguments=(1, 'a', Identifier('b'), (Identifier('c'), 2)))
    """
    kind = symbol.type
    if kind == clingo.SymbolType.Number:
        return symbol.number
    if kind == clingo.SymbolType.String:
        return symbol.string
    if kind == clingo.SymbolType.Infimum:
        return Term("#inf", ())
    if kind == clingo.SymbolType.Supremum:
        return Term("#sup", ())
    name = symbol.name if symbol.positive else "-" + symbol.name
    arguments = symbol.arguments
    if not arguments:
        return Identifier(name) if name else ()
    values = tuple(to_value(a) for a in arguments)
    if not name:
        return values
    return Term(name, values)
