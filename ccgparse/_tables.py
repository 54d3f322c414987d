"""Grammar-level tables shared by all parses of one :class:`~ccgparse.parser.Parser`.

Categories and meanings are interned to small integers so the chart works on tuples of
ints; category combinations are cached per (left, right) pair and meaning combinations
per (operation, left, right), so each is computed (and type-checked) once per grammar.
"""

from __future__ import annotations

from collections.abc import Sequence

from .combinators import (
    CONJ_NAME,
    NF_BT,
    NF_FT,
    RULES,
    AnyCategory,
    Raising,
    apply_semantics,
    combine,
    coordinate,
    nf_allows,
    raise_category,
    raise_semantics,
    raising_candidates,
)
from .category import AtomicCategory
from .correction import SpellingIndex
from .errors import LogicTypeError
from .lexentry import LexicalEntry
from .logic import FunctionType, Term, Type, TypeHierarchy, normalize, type_of

__all__ = [
    "OP_CONJ1",
    "OP_COORD",
    "RULE_CODE",
    "Tables",
]

RULE_CODE = {name: i for i, name in enumerate(RULES)}
OP_COORD = 10
OP_CONJ1 = 11
_OP_RAISE = 100
_CACHE_LIMIT = 500_000


class Tables:
    """Interning and caches for one grammar (entries + hierarchy + combinator switches)."""

    def __init__(
        self,
        entries: Sequence[LexicalEntry],
        hierarchy: TypeHierarchy,
        *,
        composition: bool,
        crossed: bool,
        coordination: bool,
        type_raising: bool,
        max_degree: int,
        normal_form: bool = True,
    ) -> None:
        self.hierarchy = hierarchy
        self.entries = tuple(entries)
        self.composition = composition
        self.crossed = crossed
        self.coordination = coordination
        self.max_degree = max_degree
        self.normal_form = normal_form
        self.cat_ids: dict[AnyCategory, int] = {}
        self.cats: list[AnyCategory] = []
        self.term_ids: dict[Term, int] = {}
        self.terms: list[Term] = []
        self.term_types: list[Type] = []
        self.comb_cache: dict[tuple[int, int], tuple[tuple[int, int, int, int, int, int, int], ...]] = {}
        self.raise_cache: dict[int, tuple[tuple[int, int, int, int], ...]] = {}
        self.sem_cache: dict[tuple[int, int, int], int] = {}
        self.type_ids: dict[Type, int] = {}
        self.type_list: list[Type] = []

        # lexicon: normalise, type-check and index by first token
        self.entry_cat: list[int] = []
        self.entry_sem: list[int] = []
        self.entry_weight: list[float] = []
        self.lex_index: dict[str, list[tuple[tuple[str, ...], int]]] = {}
        typed: list[tuple[object, Type]] = []
        for idx, e in enumerate(self.entries):
            try:
                sem = normalize(e.semantics)
                ty = type_of(sem, hierarchy)
            except LogicTypeError as exc:
                where = f" ({e.origin})" if e.origin else ""
                raise LogicTypeError(f"lexical entry {e.phrase!r}{where} has an ill-typed meaning: {exc.message}") from None
            sid = self.term_ids.get(sem)
            if sid is None:
                sid = self._add_term(sem, ty)
            self.entry_cat.append(self.cat_id(e.category))
            self.entry_sem.append(sid)
            self.entry_weight.append(e.weight)
            self.lex_index.setdefault(e.tokens[0], []).append((e.tokens, idx))
            typed.append((e.category, ty))
        self.raisings: tuple[Raising, ...] = raising_candidates(typed) if type_raising else ()  # type: ignore[arg-type]
        self.raise_type_ids = [self.type_id(r.functor_type) for r in self.raisings]
        self._spelling: SpellingIndex | None = None

    @property
    def spelling(self) -> SpellingIndex:
        """The lexicon's words indexed for correction, built on first use (a parse with an
        unknown word), so parsers that never meet one never pay for it."""
        if self._spelling is None:
            freq: dict[str, int] = {}
            for e in self.entries:
                for tok in dict.fromkeys(e.tokens):
                    freq[tok] = freq.get(tok, 0) + 1
            self._spelling = SpellingIndex(freq)
        return self._spelling

    # ------------------------------------------------------------------ interning

    def cat_id(self, cat: AnyCategory) -> int:
        i = self.cat_ids.get(cat)
        if i is None:
            i = len(self.cats)
            self.cat_ids[cat] = i
            self.cats.append(cat)
        return i

    def type_id(self, ty: Type) -> int:
        i = self.type_ids.get(ty)
        if i is None:
            i = len(self.type_list)
            self.type_ids[ty] = i
            self.type_list.append(ty)
        return i

    def _add_term(self, term: Term, ty: Type) -> int:
        i = len(self.terms)
        self.term_ids[term] = i
        self.terms.append(term)
        self.term_types.append(ty)
        return i

    def intern_meaning(self, term: Term) -> int:
        """Normalise and type-check ``term``; its id, or -1 if it is ill-typed."""
        try:
            norm = normalize(term)
        except LogicTypeError:
            return -1
        i = self.term_ids.get(norm)
        if i is not None:
            return i
        try:
            ty = type_of(norm, self.hierarchy)
        except LogicTypeError:
            return -1
        return self._add_term(norm, ty)

    def oversized(self) -> bool:
        """Whether the caches have grown past their bound (a long-running parser then
        starts afresh; interned ids are only meaningful within one set of tables)."""
        return len(self.sem_cache) > _CACHE_LIMIT or len(self.terms) > _CACHE_LIMIT or len(self.cats) > _CACHE_LIMIT

    # ------------------------------------------------------------------ combination

    def combinations(self, lc: int, rc: int) -> tuple[tuple[int, int, int, int, int, int, int], ...]:
        """``(rule code, result category id, op, nf tag, functor side, left raising, right
        raising)`` for a category pair.

        ``op`` is the composition degree (0 = application), ``OP_CONJ1`` or ``OP_COORD``;
        functor side is 0 when the left meaning is the functor, 1 when the right one is. Type
        raising is folded in: a left (right) raising index ``r >= 0`` says the combination is
        of the ``r``-th raised form (:meth:`raisings_of`) of the left (right) category, so
        raised edges are only made when they combine with a neighbour. Combinations the normal
        form forbids for a raised child are left out here already.
        """
        key = (lc, rc)
        hit = self.comb_cache.get(key)
        if hit is not None:
            return hit
        out = []
        lefts = [(lc, -1, -1)] + [(rcat, k, tag) for k, (_r, rcat, _t, tag) in enumerate(self.raisings_of(lc))]
        rights = [(rc, -1, -1)] + [(rcat, k, tag) for k, (_r, rcat, _t, tag) in enumerate(self.raisings_of(rc))]
        for lcat, lk, ltag in lefts:
            for rcat, rk, rtag in rights:
                for c in combine(
                    self.cats[lcat],
                    self.cats[rcat],
                    composition=self.composition,
                    crossed=self.crossed,
                    coordination=self.coordination,
                    max_degree=self.max_degree,
                ):
                    if self.normal_form and not nf_allows(c.rule, max(ltag, 0), max(rtag, 0)):
                        continue
                    if c.rule == "Φ":
                        op, side = OP_CONJ1, 1
                    elif c.rule == "<Φ>":
                        op, side = OP_COORD, 0
                    else:
                        op, side = c.degree, 0 if c.functor == "left" else 1
                    out.append((RULE_CODE[c.rule], self.cat_id(c.result), op, c.tag, side, lk, rk))
        res = tuple(out)
        self.comb_cache[key] = res
        return res

    def raisings_of(self, cat: int) -> tuple[tuple[int, int, int, int], ...]:
        """``(rule code, raised category id, functor type id, nf tag)`` for one category."""
        hit = self.raise_cache.get(cat)
        if hit is not None:
            return hit
        out = []
        c = self.cats[cat]
        if isinstance(c, AtomicCategory) and c.name != CONJ_NAME:
            for r, tid in zip(self.raisings, self.raise_type_ids):
                raised = raise_category(c, r)
                if raised is not None:
                    tag = NF_FT if r.rule == ">T" else NF_BT
                    out.append((RULE_CODE[r.rule], self.cat_id(raised), tid, tag))
        res = tuple(dict.fromkeys(out))
        self.raise_cache[cat] = res
        return res

    def meaning(self, op: int, fsem: int, gsem: int) -> int:
        """The meaning id of combining ``fsem`` (functor) with ``gsem`` by ``op``; -1 if ill-typed."""
        key = (op, fsem, gsem)
        hit = self.sem_cache.get(key)
        if hit is not None:
            return hit
        terms = self.terms
        if op == OP_CONJ1:
            res = fsem
        elif op == OP_COORD:
            ta, tb = self.term_types[fsem], self.term_types[gsem]
            h = self.hierarchy
            ty = ta if h.is_subtype(tb, ta) else (tb if h.is_subtype(ta, tb) else None)
            if ty is None and not (hasattr(ta, "name") and hasattr(tb, "name")):
                res = -1
            else:
                res = self.intern_meaning(coordinate(terms[fsem], terms[gsem], ty or ta))
        elif op >= _OP_RAISE:
            fty = self.type_list[op - _OP_RAISE]
            if not self.hierarchy.is_subtype(self.term_types[gsem], getattr(fty, "arg", fty)):
                res = -1
            else:
                res = self.intern_meaning(raise_semantics(terms[gsem], fty))
        elif not self._well_typed(op, fsem, gsem):
            # checked on the unreduced combination: a lambda that drops its argument must
            # still have been given an argument of the right type
            res = -1
        else:
            t = apply_semantics("left", op, terms[fsem], terms[gsem], self.term_types[gsem])
            res = -1 if t is None else self.intern_meaning(t)
        self.sem_cache[key] = res
        return res

    def _well_typed(self, op: int, fsem: int, gsem: int) -> bool:
        """Whether functor ``fsem`` accepts ``gsem`` (application, op 0) or the result of
        ``gsem`` after ``op`` arguments (composition of degree ``op``), under the hierarchy."""
        fty = self.term_types[fsem]
        if not isinstance(fty, FunctionType):
            return False
        gty = self.term_types[gsem]
        for _ in range(op):
            if not isinstance(gty, FunctionType):
                return False
            gty = gty.result
        return self.hierarchy.is_subtype(gty, fty.arg)

    def raise_meaning(self, type_id: int, sem: int) -> int:
        """The meaning id of type-raising ``sem`` with functor type ``type_id``; -1 if ill-typed."""
        return self.meaning(_OP_RAISE + type_id, -1, sem)

    def rule_name(self, code: int) -> str:
        return RULES[code]


RULE_NAMES = RULES
