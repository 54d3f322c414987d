"""Derivation trees: how one reading was built, leaf by leaf and combinator by combinator."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from .combinators import AnyCategory
from .lexentry import LexicalEntry
from .logic import Term

__all__ = ["Derivation", "LEAF_RULES"]

#: Rule names of the nodes that are not combinators.
LEAF_RULES = ("lex", "skip", "+skip")


@dataclass(frozen=True, slots=True)
class Derivation:
    """A node of a derivation tree.

    ``rule`` is ``"lex"`` for a lexical entry over ``span`` (``entry`` set), ``"skip"`` for a
    skipped token (no category or meaning), ``"+skip"`` for a constituent followed by a skipped
    token (children: the constituent and the ``"skip"`` leaf), or a combinator name such as
    ``">"``, ``"<B"``, ``">T"``, ``"<Φ>"``. ``span`` is a half-open interval of token indices;
    ``words`` the tokens of a leaf; ``score`` the inside score of the subtree.
    """

    rule: str
    span: tuple[int, int]
    category: AnyCategory | None
    semantics: Term | None
    children: tuple[Derivation, ...] = ()
    entry: LexicalEntry | None = None
    words: tuple[str, ...] = ()
    score: float = 0.0

    @property
    def is_leaf(self) -> bool:
        """True for lexical and skip leaves."""
        return not self.children

    def leaves(self) -> tuple[Derivation, ...]:
        """The leaves left to right."""
        out: list[Derivation] = []
        stack = [self]
        while stack:
            d = stack.pop()
            if d.children:
                stack.extend(reversed(d.children))
            else:
                out.append(d)
        return tuple(out)

    def nodes(self) -> Iterator[Derivation]:
        """Every node, parents before children, left to right."""
        stack = [self]
        while stack:
            d = stack.pop()
            yield d
            stack.extend(reversed(d.children))

    def rules(self) -> tuple[str, ...]:
        """The combinator names used, in pre-order (leaf rules excluded)."""
        return tuple(d.rule for d in self.nodes() if d.rule not in LEAF_RULES)

    def used_tokens(self) -> tuple[int, ...]:
        """Indices of the tokens covered by lexical leaves."""
        return tuple(i for d in self.leaves() if d.rule == "lex" for i in range(*d.span))
