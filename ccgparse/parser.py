"""The parser: text in, n-best distinct typed meanings out, with the chart to inspect.

>>> from ccgparse import LexicalEntry, Parser, TypeHierarchy, parse_category, parse_term
>>> lex = [LexicalEntry(("alice",), parse_category("NP"), parse_term("alice:pe")),
...        LexicalEntry(("sleeps",), parse_category("S\\\\NP"), parse_term("(lambda $0:pe (sleep:<pe,t> $0))"))]
>>> r = Parser(lex, TypeHierarchy()).parse("Alice sleeps.")
>>> str(r.best.semantics), r.unknown_words
('(sleep:<pe,t> alice:pe)', ())

A misspelled word is read as the lexicon word it is close to, at a cost, and reported:

>>> r = Parser(lex, TypeHierarchy()).parse("alice sleps")
>>> str(r.best.semantics), r.unknown_words, [str(c) for c in r.corrections], r.partial
('(sleep:<pe,t> alice:pe)', ('sleps',), ['sleps -> sleeps'], False)
"""

from __future__ import annotations

import gc
import heapq
import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from ._tables import RULE_CODE, Tables
from .category import AtomicCategory
from .chart import Budget, Chart
from .combinators import RULES, AnyCategory, Raising
from .correction import (
    MIN_LENGTH,
    CorrectedMatch,
    Correction,
    category_class,
    corrected_matches,
    could_be_initial,
    is_common_word,
    is_short_function_word,
    keeps_part_of_speech,
    short_candidates,
    split_token,
)
from .derivation import Derivation
from .errors import ParserConfigError, ParserInputError
from .lexentry import LexicalEntry
from .logic import Term, TypeHierarchy
from .tokenizer import tokenize

__all__ = [
    "ParseResult",
    "Parser",
    "ParserConfig",
    "ParserConfigError",
    "Reading",
]


_SKIPPING = ("auto", "always", "never")


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _pairs(value: object, what: str) -> tuple[tuple[str, float], ...]:
    if isinstance(value, Mapping):
        items = list(value.items())
    else:
        items = list(value)  # type: ignore[call-overload]
    out = []
    for item in items:
        try:
            k, v = item
            weight = float(v)
        except (TypeError, ValueError):
            raise ParserConfigError(f"expected {what} as name -> number pairs, found {item!r}") from None
        if not math.isfinite(weight):
            raise ParserConfigError(f"expected {what} as name -> finite number pairs, found {item!r}")
        out.append((str(k), weight))
    return tuple(sorted(out))


@dataclass(frozen=True, slots=True)
class ParserConfig:
    """Switches, weights and budget of a :class:`Parser`.

    Args:
        composition: harmonic composition ``>B``/``<B`` (and degree 2 ``>B2``/``<B2``).
        type_raising: ``>T``/``<T``, restricted to arguments lexical categories take.
        crossed_composition: ``>Bx``/``<Bx`` (off by default; needs ``composition``).
        coordination: ``conj`` words coordinate like categories (``Φ``, ``<Φ>``).
        normal_form: Eisner's constraints against spurious derivations.
        max_composition_degree: 1 or 2.
        skip_cost: score added per skipped token (negative: the best parse uses as many
            words as it can).
        skipping: ``"auto"`` (skip inside a sentence only when no reading covers every known
            word), ``"always"``, or ``"never"`` (only readings over all known words).
        rule_weights: combinator name -> weight added each time it is used (a mapping or pairs).
        root_weights: category string -> weight added to a reading of that category.
        skip_search_max_tokens: inputs with more known tokens than this are not searched for
            skips inside the sentence (that search grows with the square of the length); their
            readings may still leave out words at either end.
        max_skip_run: at most this many known tokens in a row are skipped inside a sentence
            (any number may be left out at either end).
        n_best: how many distinct meanings to return.
        max_edges, max_seconds: the one budget for chart building and extraction (``max_seconds`` of
            the parsing thread's processor time, so a busy machine gets the same readings).
        corrections: read an unknown token as a lexicon word close to it (Damerau-Levenshtein
            distance 1, or 2 for typed words of 6+ characters; never with a digit, and below 3
            characters only as ``english_words`` says), and two adjacent tokens as the lexicon word they make together
            ("ham burger"); see :mod:`ccgparse.correction`. Each is one more lexical edge in
            the chart, not a replacement: readings with and without it compete by score.
        correction_cost: score added per edit of a correction (a split word is one edit).
            With the defaults a correction costs less than skipping the word
            (``2 * -0.4 > -1.0``), so a corrected reading of every word beats one that skips;
            a cost at or below ``skip_cost`` makes skipping win instead.
        max_corrections_per_token: how many lexicon words one token may be read as (the
            nearest, then those more lexical entries use, then alphabetically).
        english_words: respect English (see :mod:`ccgparse.correction`): a common English
            word is read as another lexicon word only with its part of speech and only when
            no reading that leaves it out uses every other word; tokens under three letters
            ("t", "g") are read as the lexicon's short function words, and a token that is two
            lexicon words typed together ("tothe") as both, only where that gives a full
            reading. ``False``: every unknown token of three letters or more is corrected as
            the spelling index offers, and nothing else.
        short_correction_cost: score added per edit of a very short token's correction
            (costlier than ``correction_cost``: one or two letters say less about the word
            meant).
    """

    composition: bool = True
    type_raising: bool = True
    crossed_composition: bool = False
    coordination: bool = True
    normal_form: bool = True
    max_composition_degree: int = 2
    skip_cost: float = -1.0
    skipping: str = "auto"
    rule_weights: tuple[tuple[str, float], ...] = ()
    root_weights: tuple[tuple[str, float], ...] = ()
    skip_search_max_tokens: int = 60
    max_skip_run: int = 3
    n_best: int = 10
    max_edges: int = 200_000
    max_seconds: float = 1.0
    corrections: bool = True
    correction_cost: float = -0.4
    max_corrections_per_token: int = 3
    english_words: bool = True
    short_correction_cost: float = -0.7

    def __post_init__(self) -> None:
        object.__setattr__(self, "rule_weights", _pairs(self.rule_weights, "rule weights"))
        object.__setattr__(self, "root_weights", _pairs(self.root_weights, "root weights"))
        for name, _ in self.rule_weights:
            if name not in RULES:
                raise ParserConfigError(f"expected a rule name among {', '.join(RULES)}, found {name!r}")
        if self.skipping not in _SKIPPING:
            raise ParserConfigError(f"expected skipping to be one of {', '.join(_SKIPPING)}, found {self.skipping!r}")
        if not isinstance(self.max_skip_run, int) or self.max_skip_run < 1:
            raise ParserConfigError(f"expected max_skip_run >= 1, found {self.max_skip_run!r}")
        if self.max_composition_degree not in (1, 2):
            raise ParserConfigError(f"expected max_composition_degree 1 or 2, found {self.max_composition_degree!r}")
        if not isinstance(self.n_best, int) or self.n_best < 1:
            raise ParserConfigError(f"expected n_best >= 1, found {self.n_best!r}")
        if (
            not _is_number(self.max_seconds)
            or not _is_number(self.max_edges)
            or not self.max_seconds > 0
            or not self.max_edges > 0
        ):
            raise ParserConfigError(
                f"expected a positive budget, found max_seconds={self.max_seconds!r}, max_edges={self.max_edges!r}"
            )
        # a NaN or infinite cost would make every score NaN and the ranking meaningless
        if not _is_number(self.skip_cost) or not math.isfinite(self.skip_cost):
            raise ParserConfigError(f"expected skip_cost to be a finite number, found {self.skip_cost!r}")
        object.__setattr__(self, "skip_cost", float(self.skip_cost))
        if not isinstance(self.corrections, bool):
            raise ParserConfigError(f"expected corrections to be True or False, found {self.corrections!r}")
        if not _is_number(self.correction_cost) or not math.isfinite(self.correction_cost) or not self.correction_cost < 0:
            raise ParserConfigError(f"expected correction_cost to be a finite negative number, found {self.correction_cost!r}")
        object.__setattr__(self, "correction_cost", float(self.correction_cost))
        if (
            not isinstance(self.max_corrections_per_token, numbers.Integral)
            or isinstance(self.max_corrections_per_token, bool)
            or self.max_corrections_per_token < 1
        ):
            raise ParserConfigError(
                f"expected max_corrections_per_token >= 1 (a whole number), found {self.max_corrections_per_token!r}"
            )
        object.__setattr__(self, "max_corrections_per_token", int(self.max_corrections_per_token))
        if not isinstance(self.english_words, bool):
            raise ParserConfigError(f"expected english_words to be True or False, found {self.english_words!r}")
        if (
            not _is_number(self.short_correction_cost)
            or not math.isfinite(self.short_correction_cost)
            or not self.short_correction_cost < 0
        ):
            raise ParserConfigError(
                f"expected short_correction_cost to be a finite negative number, found {self.short_correction_cost!r}"
            )
        object.__setattr__(self, "short_correction_cost", float(self.short_correction_cost))


@dataclass(frozen=True, slots=True)
class Reading:
    """One distinct meaning of the input: its normalised ``semantics``, ``category``,
    ``score`` (entry + rule + root weights + skip and correction costs), the token indices
    it ``skipped`` (unknown words included, corrected ones not), its chart ``edge`` id, the
    ``corrections`` its derivation reads through (left to right), and (built on first
    access) its best ``derivation``. ``partial`` says it leaves out some token."""

    semantics: Term
    category: AnyCategory
    score: float
    skipped: tuple[int, ...]
    edge: int = -1
    chart: Chart | None = field(default=None, compare=False, repr=False)
    corrections: tuple[Correction, ...] = ()

    @property
    def partial(self) -> bool:
        """True when the reading skips a token (one it neither reads exactly nor through a
        correction); the tokens are in :attr:`skipped`."""
        return bool(self.skipped)

    @property
    def derivation(self) -> Derivation:
        """The best derivation of this reading (built from the chart on first use, then cached)."""
        if self.chart is None:
            raise ValueError("this reading has no chart to build its derivation from")
        return self.chart.derivation(self.edge)


@dataclass(frozen=True, slots=True)
class ParseResult:
    """What :meth:`Parser.parse` returns.

    ``readings`` are the n-best distinct meanings, best first; ``unknown_words`` the tokens no
    entry covers exactly (each once, in order of first appearance): a token a reading reads
    through a correction is still listed there (it is not a word of the lexicon, and may be a
    name the robot does not know), and :attr:`corrections` says how the best reading read
    it; a reading's ``skipped`` has the positions of the unknown tokens it does not read.
    ``skipped_words`` are the tokens the best reading leaves out (all of them when there is
    no reading); ``truncated`` says the budget ran out (the readings are what had been
    found); ``diagnosis`` explains, naming words and spans, why no reading uses every word
    (``None`` when one does).
    """

    text: str
    tokens: tuple[str, ...]
    readings: tuple[Reading, ...]
    unknown_words: tuple[str, ...]
    skipped_words: tuple[str, ...]
    truncated: bool
    chart: Chart = field(repr=False, compare=False)
    diagnosis: str | None = None
    seconds: float = 0.0

    @property
    def best(self) -> Reading | None:
        """The best reading, or ``None``."""
        return self.readings[0] if self.readings else None

    @property
    def meanings(self) -> tuple[Term, ...]:
        """The meanings of the readings, best first."""
        return tuple(r.semantics for r in self.readings)

    @property
    def corrections(self) -> tuple[Correction, ...]:
        """The corrections of the best reading (``()`` with no reading)."""
        return self.readings[0].corrections if self.readings else ()

    @property
    def partial(self) -> bool:
        """Whether the best reading skips a token (``False`` with no reading; see
        :attr:`skipped_words`)."""
        return self.readings[0].partial if self.readings else False


class Parser:
    """A CCG parser over a fixed set of lexical entries and a type hierarchy.

    Grammar-level work (category combinations, meaning combinations and their type checks)
    is cached across calls to :meth:`parse`; :meth:`clear_caches` drops those caches.

    Raises :class:`~ccgparse.errors.LogicTypeError` if an entry's meaning is ill-typed.
    """

    def __init__(
        self,
        entries: Iterable[LexicalEntry],
        hierarchy: TypeHierarchy | None = None,
        config: ParserConfig | None = None,
    ) -> None:
        if isinstance(entries, (str, bytes)) or not isinstance(entries, Iterable):
            raise ParserInputError(f"expected an iterable of LexicalEntry objects, found {type(entries).__name__}")
        self.entries = tuple(entries)
        for e in self.entries:
            if not isinstance(e, LexicalEntry):
                raise ParserInputError(f"expected LexicalEntry objects, found {type(e).__name__}")
        if hierarchy is not None and not isinstance(hierarchy, TypeHierarchy):
            raise ParserInputError(f"expected a TypeHierarchy, found {type(hierarchy).__name__}")
        if config is not None and not isinstance(config, ParserConfig):
            raise ParserInputError(f"expected a ParserConfig, found {type(config).__name__}")
        self.hierarchy = hierarchy if hierarchy is not None else TypeHierarchy()
        self.config = config if config is not None else ParserConfig()
        self._build()

    def _build(self) -> None:
        cfg = self.config
        self._tables = Tables(
            self.entries,
            self.hierarchy,
            composition=cfg.composition,
            crossed=cfg.crossed_composition and cfg.composition,
            coordination=cfg.coordination,
            type_raising=cfg.type_raising,
            max_degree=cfg.max_composition_degree,
            normal_form=cfg.normal_form,
        )
        weights = dict(cfg.rule_weights)
        self._rule_w = [weights.get(r, 0.0) for r in RULES]
        self._root_w = dict(cfg.root_weights)
        self._root_cache: dict[int, float] = {}
        self._lexicon_words: _LexiconWords | None = None

    @property
    def type_raisings(self) -> tuple[Raising, ...]:
        """The type raisings this lexicon licenses (see :func:`~ccgparse.combinators.raising_candidates`)."""
        return self._tables.raisings

    def clear_caches(self) -> None:
        """Forget every cached combination (for cold-start timing)."""
        self._build()

    def with_config(self, config: ParserConfig) -> Parser:
        """A parser over the same entries and hierarchy with another configuration."""
        return Parser(self.entries, self.hierarchy, config)

    # ------------------------------------------------------------------ parsing

    def parse(self, text: str, *, n: int | None = None) -> ParseResult:
        """Parse ``text``: tokenize, fill the chart, extract the ``n`` best distinct meanings.

        Never hangs: one budget (``max_seconds``, ``max_edges``) covers chart building and
        extraction; when it runs out the result holds what was found, ``truncated=True``.
        Raises :class:`~ccgparse.errors.ParserInputError` if ``text`` is not a string.
        """
        if not isinstance(text, str):
            raise ParserInputError(f"expected text (str) to parse, found {type(text).__name__}")
        budget = Budget(self.config.max_seconds, self.config.max_edges)
        return self._parse(text, tokenize(text), n, budget)

    def parse_tokens(self, tokens: Iterable[str], *, n: int | None = None) -> ParseResult:
        """Parse an already tokenized input (tokens are matched as given)."""
        toks = tuple(tokens)
        if not all(isinstance(t, str) for t in toks):
            raise ParserInputError("expected tokens as strings")
        budget = Budget(self.config.max_seconds, self.config.max_edges)
        return self._parse(" ".join(toks), toks, n, budget)

    def _parse(self, text: str, tokens: tuple[str, ...], n: int | None, budget: Budget) -> ParseResult:
        # The chart allocates many small tuples and lists but makes no reference cycles, so the
        # cyclic collector only costs time here (up to half of it on long inputs).
        gc_was_on = gc.isenabled()
        gc.disable()
        try:
            return self._parse_inner(text, tokens, n, budget)
        finally:
            if gc_was_on:
                gc.enable()

    def _parse_inner(self, text: str, tokens: tuple[str, ...], n: int | None, budget: Budget) -> ParseResult:
        cfg = self.config
        want = cfg.n_best if n is None else n
        if not isinstance(want, int) or want < 1:
            raise ParserInputError(f"expected n >= 1, found {n!r}")
        if self._tables.oversized():
            self._build()
        tables = self._tables
        index = tables.lex_index
        matches: list[tuple[int, int, int]] = []
        covered = bytearray(len(tokens))
        ntok = len(tokens)
        for p, tok in enumerate(tokens):
            for etoks, idx in index.get(tok, ()):
                length = len(etoks)
                if length == 1 or (p + length <= ntok and tokens[p:p + length] == etoks):
                    matches.append((p, p + length, idx))
                    for q in range(p, p + length):
                        covered[q] = 1
        unknown_idx = tuple(p for p in range(ntok) if not covered[p])
        unknown = tuple(dict.fromkeys(tokens[p] for p in unknown_idx))
        if unknown_idx and cfg.corrections:
            began = budget.clock()
            plan = self._plan(tokens, covered)
            # the first plan that meets a common word loads the word lists (about half a
            # second, once per process): that is not parsing time, so the budget moves on
            spent = budget.clock() - began
            budget.deadline += spent
            budget.chart_deadline += spent
            fixes = corrected_matches(tokens, covered, tables.spelling, index, cost_per_edit=cfg.correction_cost,
                                      per_token=cfg.max_corrections_per_token, alternatives=plan.free)
            chart, readings, truncated = self._fill(tokens, matches, covered, fixes, {}, want, budget)
            if plan.restricted() and not budget.exceeded and not (readings and _complete(readings[0], chart)):
                # A common English word is read as another word only when no reading that
                # leaves it unread uses every other token; a very short token or a joined
                # pair only where that gives a full reading: a second chart with them.
                guarded = set(plan.guarded)
                # with no other word at all, the empty reading reads every other word
                around = len(guarded) == ntok or any(set(r.skipped) <= guarded for r in readings)
                alternatives = dict(plan.free)
                extra = {**plan.short, **({} if around else plan.guarded)}
                for p, found in extra.items():
                    alternatives[p] = tuple(alternatives.get(p, ())) + tuple(found)
                if alternatives != plan.free or plan.splits:
                    fixes = corrected_matches(tokens, covered, tables.spelling, index,
                                              cost_per_edit=cfg.correction_cost,
                                              per_token=cfg.max_corrections_per_token, alternatives=alternatives)
                    second = self._fill(tokens, matches, covered, fixes, plan.splits, want, budget)
                    first_complete = bool(readings) and _complete(readings[0], chart)
                    if second[1] and (
                        _complete(second[1][0], second[0]) or (not first_complete and _reads_everything(second[1][0], second[0]))
                    ):
                        chart, readings, truncated = second
        else:
            chart, readings, truncated = self._fill(tokens, matches, covered, [], {}, want, budget)
        best = readings[0] if readings else None
        skipped_words = tuple(tokens[p] for p in best.skipped) if best else tuple(tokens)
        diagnosis = None
        if best is None or best.skipped:
            diagnosis = _diagnose(chart, tokens, unknown_idx, best, truncated)
        return ParseResult(
            text=text,
            tokens=tokens,
            readings=tuple(readings),
            unknown_words=unknown,
            skipped_words=skipped_words,
            truncated=truncated,
            chart=chart,
            diagnosis=diagnosis,
            seconds=budget.elapsed(),
        )

    def _plan(self, tokens: tuple[str, ...], covered: bytearray) -> _CorrectionPlan:
        """Which unknown tokens may be read as which lexicon words, and at what cost.

        ``free``: tokens of :data:`~ccgparse.correction.MIN_LENGTH` letters or more that are
        not common English words, read as the spelling index offers. ``guarded``: common
        English words, read only as lexicon words of their part of speech (and only where no
        reading leaves them out, :meth:`_parse_inner`). ``short``: shorter tokens that cannot be
        an initial, read as short function words at ``short_correction_cost`` per edit.
        ``splits``: tokens that are two lexicon words typed together.
        """
        cfg = self.config
        spelling = self._tables.spelling
        free: dict[int, tuple[tuple[str, float], ...]] = {}
        guarded: dict[int, tuple[tuple[str, float], ...]] = {}
        short: dict[int, tuple[tuple[str, float], ...]] = {}
        splits: dict[int, tuple[str, str]] = {}
        for p, tok in enumerate(tokens):
            if covered[p]:
                continue
            if len(tok) < MIN_LENGTH:
                if cfg.english_words and not could_be_initial(tokens, p, covered):
                    found = short_candidates(tok, self._words().short)[:cfg.max_corrections_per_token]
                    if found:
                        short[p] = tuple((w, cfg.short_correction_cost * d) for w, d in found)
                continue
            found = spelling.candidates(tok, cfg.max_corrections_per_token)
            pieces = split_token(tok, self._words().single) if cfg.english_words and len(tok) > 3 else ()
            # wordfreq is consulted (and loaded) only for a token some correction could read
            common = cfg.english_words and bool(found or pieces) and is_common_word(tok)
            if found:
                if not common:
                    free[p] = tuple((w, cfg.correction_cost * d) for w, d in found)
                else:
                    classes = self._words().classes
                    kept = tuple((w, cfg.correction_cost * d) for w, d in found if keeps_part_of_speech(tok, classes[w]))
                    if kept:
                        guarded[p] = kept
            if pieces and not common:
                splits[p] = pieces[0]
        return _CorrectionPlan(free, guarded, short, splits)

    def _words(self) -> _LexiconWords:
        """The lexicon's words by part of speech (built on first use, then kept)."""
        if self._lexicon_words is None:
            classes: dict[str, set[str]] = {}
            used: dict[str, int] = {}
            single: set[str] = set()
            for e in self.entries:
                cls = category_class(e.category)
                for tok in dict.fromkeys(e.tokens):
                    classes.setdefault(tok, set()).add(cls)
                    used[tok] = used.get(tok, 0) + 1
                if len(e.tokens) == 1 and len(e.tokens[0]) >= 2:
                    single.add(e.tokens[0])
            # a word the grammar uses as a function word (a preposition, a determiner) is one,
            # whatever its other entries: "for" and "to" also head a request fragment ("coffee
            # for bob") with a verb's category, and "form" is still not "for"
            frozen = {w: frozenset({"function"} if "function" in c else c) for w, c in classes.items()}
            short = {w: used[w] for w, c in frozen.items() if is_short_function_word(w, c)}
            self._lexicon_words = _LexiconWords(frozen, short, frozenset(single))
        return self._lexicon_words

    def _fill(
        self,
        tokens: tuple[str, ...],
        matches: list[tuple[int, int, int]],
        covered: bytearray,
        fixes: list[CorrectedMatch],
        splits: Mapping[int, tuple[str, str]],
        want: int,
        budget: Budget,
    ) -> tuple[Chart, list[Reading], bool]:
        """Fill a chart with the exact matches, the corrected ones and the split tokens (a
        token read as two words has two chart positions), then extract the readings."""
        cfg = self.config
        tables = self._tables
        ntok = len(tokens)
        in_chart = bytearray(covered)
        for s, e, _idx, _cost, _corr in fixes:
            for q in range(s, e):
                in_chart[q] = 1
        halves: list[tuple[int, str, str, Correction]] = []
        for p, (left, right) in sorted(splits.items()):
            fix = Correction(p, p + 1, tokens[p], f"{left} {right}", cfg.correction_cost)
            halves.append((p, left, right, fix))
            in_chart[p] = 1
        split_at = {p for p, *_rest in halves}
        positions_l: list[int] = []
        first: dict[int, int] = {}
        last: dict[int, int] = {}
        for p in range(ntok):
            if in_chart[p]:
                first[p] = len(positions_l)
                positions_l.append(p)
                if p in split_at:
                    positions_l.append(p)
                last[p] = len(positions_l) - 1
        positions = tuple(positions_l)
        lexical = [(first[s], last[e - 1] + 1, idx) for s, e, idx in matches]
        corrected = [(first[s], last[e - 1] + 1, idx, cost, k) for k, (s, e, idx, cost, _c) in enumerate(fixes)]
        found = [corr for *_m, corr in fixes]
        for p, left, right, fix in halves:
            k = len(found)
            found.append((fix,))
            for offset, word in enumerate((left, right)):
                for etoks, idx in tables.lex_index.get(word, ()):
                    if len(etoks) == 1:
                        corrected.append((first[p] + offset, first[p] + offset + 1, idx, fix.cost / 2, k))
        optional = tuple(i for i, p in enumerate(positions) if not covered[p])
        n_left_out = ntok - len(set(positions))

        chart = Chart(tables, tokens, positions, cfg.normal_form, optional=optional, corrections=tuple(found))
        chart.fill(lexical, rule_weights=self._rule_w, skip_cost=cfg.skip_cost,
                   skip_inside=cfg.skipping == "always", budget=budget, max_skip_run=cfg.max_skip_run,
                   corrected=corrected)
        truncated = chart.truncated
        npos = chart.n
        if (
            cfg.skipping == "auto"
            and not truncated
            and 1 < npos <= cfg.skip_search_max_tokens
            and not chart.spans_known()
        ):
            second = Chart(tables, tokens, positions, cfg.normal_form, optional=optional, corrections=tuple(found))
            second.fill(lexical, rule_weights=self._rule_w, skip_cost=cfg.skip_cost, skip_inside=True, budget=budget,
                        max_skip_run=cfg.max_skip_run, corrected=corrected)
            if second.truncated:
                truncated = True
            else:
                chart = second

        readings = self._extract(chart, want, n_left_out, budget)
        if budget.exceeded:
            truncated = True
        chart.truncated = truncated
        return chart, readings, truncated

    def _root_weight(self, cat: int) -> float:
        w = self._root_cache.get(cat)
        if w is None:
            w = self._root_w.get(str(self._tables.cats[cat]), 0.0) if self._root_w else 0.0
            self._root_cache[cat] = w
        return w

    def _extract(self, chart: Chart, want: int, n_unknown: int, budget: Budget) -> list[Reading]:
        cfg = self.config
        npos = chart.n
        skip_cost = cfg.skip_cost
        best_by_sem: dict[int, tuple[float, int, int, int]] = {}
        scores, starts, ends, sems, cats = chart.score, chart.start, chart.end, chart.sem, chart.cat
        only_full = cfg.skipping == "never"
        # "never" still lets a reading leave out optional (corrected, unknown) tokens at the ends
        lo, hi = chart.known_span() if only_full else (0, npos)
        if lo >= hi:  # no known word at all: any reading of the corrected ones will do
            lo, hi = npos, 0
        unknown_pen = skip_cost * n_unknown
        best_bp = chart.best
        raised = (RULE_CODE[">T"], RULE_CODE["<T"], RULE_CODE["Φ"])
        for e in range(len(scores)):
            s, t = starts[e], ends[e]
            if only_full and (s > lo or t < hi):
                continue
            if best_bp[e][0] in raised:
                continue
            width = t - s
            total = scores[e] + skip_cost * (npos - width) + unknown_pen
            if self._root_w:
                total += self._root_weight(cats[e])
            key = (total, width, -s, -e)
            sem = sems[e]
            old = best_by_sem.get(sem)
            if old is None or key > old:
                best_by_sem[sem] = key
        top = heapq.nlargest(want, best_by_sem.values())
        readings: list[Reading] = []
        tables = self._tables
        ntok = len(chart.tokens)
        for total, _w, _s, neg_e in top:
            e = -neg_e
            used = chart.used_tokens(e)
            skipped = tuple(p for p in range(ntok) if p not in used)
            # the two halves of a split token share one correction
            fixes = tuple(dict.fromkeys(chart.corrections_of(e)))
            readings.append(Reading(tables.terms[sems[e]], tables.cats[cats[e]], total, skipped, e, chart, fixes))
            if budget.out_of_time():
                break
        return readings


@dataclass(frozen=True, slots=True)
class _CorrectionPlan:
    """The corrections one input may be read through (see :meth:`Parser._plan`)."""

    free: dict[int, tuple[tuple[str, float], ...]]
    guarded: dict[int, tuple[tuple[str, float], ...]]
    short: dict[int, tuple[tuple[str, float], ...]]
    splits: dict[int, tuple[str, str]]

    def restricted(self) -> bool:
        """Whether some correction may be used only where it gives a full reading."""
        return bool(self.guarded or self.short or self.splits)


@dataclass(frozen=True, slots=True)
class _LexiconWords:
    """The lexicon's words as the correction rules see them: each word's parts of speech
    (:func:`~ccgparse.correction.category_class` of its entries), the short function words
    with how many entries use each, and the words of single-word entries (the pieces a joined token may be split into)."""

    classes: dict[str, frozenset[str]]
    short: dict[str, int]
    single: frozenset[str]


def _complete(reading: Reading, chart: Chart) -> bool:
    """Whether ``reading`` reads every token as one sentence (category ``S``): a full reading. One of
    another category ("take the apple tote kitchen" as ``S/NP``, a typo read as a learned verb) still
    waits for its argument, so the corrections that need a full reading are tried too."""
    return isinstance(reading.category, AtomicCategory) and reading.category.name == "S" and _reads_everything(reading, chart)


def _reads_everything(reading: Reading, chart: Chart) -> bool:
    """Whether ``reading`` reads every token: nothing skipped, and its derivation passes over
    no chart position (a split token has two, and one could be passed over alone)."""
    if reading.skipped:
        return False
    if not chart.optional:
        return True
    stack = [reading.derivation]
    while stack:
        node = stack.pop()
        if node.rule in ("skip", "+skip"):
            return False
        stack.extend(node.children)
    return True


def build_derivation(chart: Chart, eid: int) -> Derivation:
    """The best derivation tree of chart edge ``eid``."""
    return chart.derivation(eid)


def _quote(words: Iterable[str], limit: int = 8) -> str:
    ws = list(words)
    shown = ", ".join(repr(w if len(w) <= 40 else w[:37] + "...") for w in ws[:limit])
    return shown + (f" and {len(ws) - limit} more" if len(ws) > limit else "")


def _diagnose(chart: Chart, tokens: tuple[str, ...], unknown_idx: tuple[int, ...], best: Reading | None,
              truncated: bool) -> str:
    parts: list[str] = []
    if not tokens:
        return "no words to parse: the input is empty or only punctuation/spaces"
    if unknown_idx:
        parts.append(f"unknown words (no lexical entry): {_quote(dict.fromkeys(tokens[p] for p in unknown_idx))}")
    if chart.n == 0:
        parts.append("no word has a lexical entry, so the chart is empty")
        return "; ".join(parts)
    if truncated:
        parts.append(f"the budget ran out after {len(chart)} edges; the chart is incomplete")
    if not chart.spans_known():
        # the maximal spans that have edges, and adjacent pairs of them that do not combine
        maximal = []
        reach = -1
        for s in sorted(chart.cells_, key=lambda sp: (sp[0], -sp[1])):
            if s[1] > reach:
                maximal.append(s)
                reach = s[1]
        shown = []
        for (i, j) in maximal[:8]:
            a, b = chart.token_span(i, j)
            raised = (RULE_CODE[">T"], RULE_CODE["<T"])
            cats = sorted({str(chart.tables.cats[chart.cat[e]]) for e in chart.cells_[(i, j)].values()
                           if chart.best[e][0] not in raised})
            cat_txt = ", ".join(cats[:4]) + (" ..." if len(cats) > 4 else "")
            words = " ".join(tokens[a:b])
            words = words if len(words) <= 60 else words[:57] + "..."
            shown.append(f"[{a},{b}) {words!r} as {cat_txt}")
        parts.append(
            "no edge spans all known words; the largest spans with edges are " + "; ".join(shown)
            + (f" and {len(maximal) - 8} more" if len(maximal) > 8 else "")
        )
        empty = []
        for (i, j), (k, m) in zip(maximal, maximal[1:]):
            if j >= k:
                a, b = chart.token_span(i, m)
                empty.append(f"[{a},{b})")
        if empty:
            parts.append("empty cells joining them: " + ", ".join(empty[:8]))
    if best is not None and best.skipped:
        parts.append(f"the best reading skips {_quote(tokens[p] for p in best.skipped)}")
    return "; ".join(parts)

