"""Lexical entries: a word or multi-word phrase paired with a category and a meaning."""

from __future__ import annotations

from dataclasses import dataclass

from ._state import quick_pickle
from .category import AtomicCategory, Category, ComplexCategory
from .logic import Application, Conjunction, Constant, Lambda, Term, Variable

__all__ = ["LexicalEntry"]


@quick_pickle
@dataclass(frozen=True, slots=True)
class LexicalEntry:
    """One lexicon entry ``tokens :- category : semantics``.

    Args:
        tokens: the lower-case words it covers (several for a multi-word entry such as
            ``("conference", "room")``); a single string is split on whitespace.
        category: its syntactic category.
        semantics: its logical form.
        weight: its weight in the parser's linear model (added to a parse's score).
        origin: free text saying where it came from, e.g. ``lexicon.ccg:12`` or
            ``template pe-np x nate``; shown when inspecting charts.

    Raises:
        ValueError: for empty tokens or values of the wrong kind.
    """

    tokens: tuple[str, ...]
    category: Category
    semantics: Term
    weight: float = 0.0
    origin: str | None = None

    def __post_init__(self) -> None:
        toks = self.tokens
        if isinstance(toks, str):
            toks = tuple(toks.split())
        toks = tuple(toks)
        if not toks or any(not isinstance(t, str) or not t or any(c.isspace() for c in t) for t in toks):
            raise ValueError(f"expected one or more non-empty words without spaces as tokens, found {self.tokens!r}")
        object.__setattr__(self, "tokens", toks)
        if not isinstance(self.category, (AtomicCategory, ComplexCategory)):
            raise ValueError(f"expected a Category, found {type(self.category).__name__}")
        if not isinstance(self.semantics, (Constant, Variable, Lambda, Application, Conjunction)):
            raise ValueError(f"expected a logical Term as semantics, found {type(self.semantics).__name__}")
        object.__setattr__(self, "weight", float(self.weight))

    @property
    def phrase(self) -> str:
        """The tokens joined by spaces."""
        return " ".join(self.tokens)

    def __str__(self) -> str:
        return f"{self.phrase} :- {self.category} : {self.semantics}"
