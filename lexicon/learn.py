"""Lexicon learning from confirmed dialogs: template GENLEX induction and perceptron weights.

A training pair (:mod:`lexicon.pairs`) is an utterance and the meaning the
robot confirmed for it. Learning has three steps:

1. **Induction** (:func:`induce`, in the spirit of template GENLEX). Parse the
   utterance; if the best reading is not the confirmed meaning, take the tokens
   the parser could not use — words the base lexicon does not know (and so also
   words covered only by earlier learned entries) — and form every n-gram of up
   to ``max_ngram`` tokens that holds at least one of them and at most
   ``max_known_words`` known words ("the big boss"). Phrases of known words
   alone are never learned, so a sentence of known words parses as before.
   Pair each n-gram with

   - every *entity constant* of the meaning, as a lexeme ``java :: coffee:it``
     that the lexicon's templates turn into entries (``N`` and ``NP`` for an
     item; ``NP`` for a person, so ``the big boss :: alice:pe``);
   - every base entry whose meaning uses only constants of the confirmed meaning
     and at least one action constant (the verb categories of ``bring``: a new
     verb ``fetch`` gets ``(S/PP)/NP`` and ``(S/NP)/NP`` with ``delivery``);
   - every base entry with no constant at all whose category is a modifier
     ``X/X`` or ``X\\X`` (``please :- S/S``), for n-grams of up to
     ``function_ngram`` words (so "kindly" can be learned as a politeness word).

   Every candidate's meaning is type-checked; ill-typed ones are dropped. The
   parser then runs with all candidates at once (each at ``initial_weight``); the
   candidates used by the best reading that has the confirmed meaning are kept,
   and a verb kept in one frame also gets the other frames of the verb it copied
   ("fetch java for bob" teaches "fetch bob a java").

2. **Weights** (:func:`train`): a structured perceptron with a margin over all
   stored pairs, one batch step per epoch. Whenever a reading with the confirmed
   meaning exists but does not beat the best wrong reading by ``margin``, the
   learned entries of the
   right derivation gain ``learning_rate`` and those of the wrong one lose it (so
   an entry learned from one mistaken dialog loses to the one that many dialogs
   support, instead of the two taking turns). Only learned entries change; the
   shipped lexicon's weights are never touched.

3. **Pruning**: a final pass counts, per learned statement, the pairs whose
   best reading is right and uses it (its *evidence*). Statements with no
   evidence are dropped.

Learned statements live in their own file, ``learned.ccg`` in the lexicon
directory, each with a trailing comment ``# learned evidence=N pairs=ID,...``;
``# forgotten: WORDS`` lines list phrases never to learn again
(:func:`forget`). The file is rewritten whole, validated together with the
other lexicon files (syntax and types) and written with
:func:`grammars.atomic_write` under the lexicon directory's lock, so it is
never left invalid.

>>> from ccgparse import LexicalEntry, TypeHierarchy, parse_category as c, parse_term as t
>>> h = TypeHierarchy.from_text("pe < e\\nit < e\\nta < e\\n")
>>> base = [LexicalEntry(("bring",), c("(S/PP)/NP"), t("(lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))")),
...         LexicalEntry(("to",), c("PP/NP"), t("(lambda $0:pe $0)")),
...         LexicalEntry(("coffee",), c("NP"), t("coffee:it")), LexicalEntry(("bob",), c("NP"), t("bob:pe"))]
>>> ctx = LearningContext(tuple(base), h)
>>> [str(s) for s in induce("fetch java to bob", t("(delivery:<it,<pe,ta>> coffee:it bob:pe)"), ctx)]
['fetch :- (S/PP)/NP : (lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1))) @ -0.5', 'java :- NP : coffee:it @ -0.5']
"""

from __future__ import annotations

import os
import random
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

from ccgparse.category import ComplexCategory
from ccgparse.errors import CCGParseError
from ccgparse.lexentry import LexicalEntry
from ccgparse.logic import Constant, FunctionType, Lambda, Term, TypeHierarchy, constants, normalize, type_of
from ccgparse.parser import ParseResult, Parser, ParserConfig, Reading
from ccgparse.tokenizer import tokenize
from grammars import atomic_write, file_lock
from lexicon.errors import LexiconError
from lexicon.format import (
    Entry,
    Lexeme,
    LexiconFile,
    Template,
    compile_entries,
    format_words,
    parse_lexicon,
    read_lexicon,
    read_types,
)
from lexicon.pairs import TrainingPair
from lexicon.reading import read_meaning

__all__ = [
    "LEARNED_FILE",
    "LearnError",
    "LearnParams",
    "LearnReport",
    "LearnedLexicon",
    "LearnedStatement",
    "LearningContext",
    "forget",
    "induce",
    "learn",
    "meaning_matches",
    "read_learned",
    "render_learned",
    "train",
    "write_learned",
]

#: The file of learned statements inside a lexicon directory.
LEARNED_FILE = "learned.ccg"
_TYPES_FILE = "types.txt"
_MAX_WORD_LENGTH = 64
_MARK = re.compile(r"#\s*learned\s+evidence=(\d+)(?:\s+pairs=([0-9A-Za-z_,-]*))?")
_FORGOTTEN = re.compile(r"^#\s*forgotten:\s*(.*?)\s*$")
_MAX_PAIR_IDS = 12

_HEADER = """\
# Words learned from confirmed dialogs (lexicon/learn.py).
# This file is rewritten by `ccgdialog lexicon learn` and after every successful dialog;
# `ccgdialog lexicon forget WORDS` removes a phrase and lists it below as forgotten.
# A statement whose line ends in "# learned evidence=N pairs=ID,..." is a learned one:
# N is the number of stored pairs it helps parse, the ids are some of those pairs.
# Lines without that mark are kept as they are.
"""


class LearnError(LexiconError, ValueError):
    """Learning could not write a valid lexicon, or its input is unusable (no lexicon directory ...)."""


@dataclass(frozen=True, slots=True)
class LearnParams:
    """Knobs of induction and weight learning.

    Attributes:
        max_ngram: longest phrase (in words) a new entry may have.
        max_known_words: how many words the base lexicon knows a new phrase may hold ("the" of
            "the big boss"); more lets a mistaken dialog teach nonsense such as "to the janitor".
        function_ngram: longest phrase that may copy a constant-free entry (a function word).
        initial_weight: weight of a new entry (low: below the shipped ones).
        learning_rate: perceptron step.
        margin: a pair is updated until its right reading beats the best wrong one by this much.
        phrase_penalty: while inducing, each word of a candidate phrase beyond the first lowers
            its weight by this much (the shorter of two equally good phrases wins).
        epochs: perceptron passes over the stored pairs.
        min_weight, max_weight: learned weights are clipped to this range.
        n_best: readings the parser returns when looking for the confirmed meaning.
        seed: seeds the order of the pairs in each epoch.
    """

    max_ngram: int = 3
    max_known_words: int = 1
    function_ngram: int = 1
    initial_weight: float = -0.5
    learning_rate: float = 0.25
    margin: float = 1.0
    phrase_penalty: float = 0.05
    epochs: int = 4
    min_weight: float = -3.0
    max_weight: float = 0.5
    n_best: int = 20
    seed: int = 0

    def __post_init__(self) -> None:
        if not 1 <= self.max_ngram <= 8:
            raise ValueError(f"expected 1 <= max_ngram <= 8, found {self.max_ngram!r}")
        if self.epochs < 0 or self.n_best < 1:
            raise ValueError(f"expected epochs >= 0 and n_best >= 1, found {self.epochs!r}, {self.n_best!r}")
        if not self.min_weight <= self.initial_weight <= self.max_weight:
            raise ValueError("expected min_weight <= initial_weight <= max_weight")


# --------------------------------------------------------------------------- learned statements


def _statement_key(s: Entry | Lexeme) -> tuple[object, ...]:
    if isinstance(s, Lexeme):
        return ("lexeme", s.words, s.constants)
    return ("entry", s.words, s.category, s.semantics)


@dataclass(frozen=True, slots=True)
class LearnedStatement:
    """A learned lexeme or entry with its evidence.

    Attributes:
        statement: the :class:`~lexicon.format.Lexeme` or :class:`~lexicon.format.Entry` (its weight included).
        evidence: how many stored pairs it helps parse to their confirmed meaning.
        pairs: ids of (some of) those pairs.
    """

    statement: Entry | Lexeme
    evidence: int = 0
    pairs: tuple[str, ...] = ()

    @property
    def words(self) -> tuple[str, ...]:
        """The phrase it covers."""
        return self.statement.words

    @property
    def weight(self) -> float:
        """Its weight."""
        return self.statement.weight

    @property
    def key(self) -> tuple[object, ...]:
        """Identity of the statement without its weight."""
        return _statement_key(self.statement)

    def render(self) -> str:
        """The statement's line in ``learned.ccg`` with its ``# learned`` mark."""
        ids = ",".join(self.pairs[:_MAX_PAIR_IDS])
        mark = f"# learned evidence={self.evidence}" + (f" pairs={ids}" if ids else "")
        return f"{self.statement}  {mark}"

    def __str__(self) -> str:
        return str(self.statement)


@dataclass(frozen=True, slots=True)
class LearnedLexicon:
    """The content of ``learned.ccg``: learned statements, forgotten phrases, and other lines kept verbatim."""

    statements: tuple[LearnedStatement, ...] = ()
    forgotten: tuple[tuple[str, ...], ...] = ()
    foreign: tuple[str, ...] = ()


def render_learned(learned: LearnedLexicon) -> str:
    """The text of ``learned.ccg`` for ``learned`` (header, forgotten phrases, statements, kept lines)."""
    lines = [_HEADER.rstrip("\n")]
    lines += [f"# forgotten: {' '.join(words)}" for words in learned.forgotten]
    lines += list(learned.foreign)
    lines += [s.render() for s in learned.statements]
    return "\n".join(lines) + "\n"


def _parse_learned(text: str, path: str) -> LearnedLexicon:
    file = parse_lexicon(text, path=path)
    source = text.splitlines()
    forgotten: list[tuple[str, ...]] = []
    for line in source:
        m = _FORGOTTEN.match(line)
        if m:
            words = tuple(tokenize(m.group(1)))
            if words and words not in forgotten:
                forgotten.append(words)
    statements: list[LearnedStatement] = []
    foreign: list[str] = []
    for s in file.statements:
        line = source[s.line - 1] if 0 < s.line <= len(source) else ""
        m = _MARK.search(line)
        if isinstance(s, (Entry, Lexeme)) and m:
            ids = tuple(i for i in (m.group(2) or "").split(",") if i)
            statements.append(LearnedStatement(s, int(m.group(1)), ids))
        else:
            foreign.append(line)
    return LearnedLexicon(tuple(statements), tuple(forgotten), tuple(foreign))


def read_learned(directory: str | os.PathLike[str]) -> LearnedLexicon:
    """Read ``learned.ccg`` of a lexicon directory (an empty :class:`LearnedLexicon` when missing).

    Raises:
        LexiconSyntaxError: if someone broke the file's syntax.
    """
    path = Path(directory) / LEARNED_FILE
    if not path.is_file():
        return LearnedLexicon()
    with open(path, encoding="utf-8", newline="") as handle:
        return _parse_learned(handle.read(), str(path))


def _base_paths(directory: Path) -> list[Path]:
    return sorted(
        p for p in directory.iterdir() if p.is_file() and p.name.endswith(".ccg") and p.name != LEARNED_FILE
    )


def _write_unlocked(directory: Path, learned: LearnedLexicon) -> None:
    text = render_learned(learned)
    path = directory / LEARNED_FILE
    try:
        hierarchy = read_types(directory / _TYPES_FILE)
        files = [read_lexicon(p) for p in _base_paths(directory)]
        files.append(parse_lexicon(text, path=str(path)))
        compile_entries(files, hierarchy)
    except LexiconError as exc:
        raise LearnError(f"refusing to write learned words after which the lexicon would not load: {exc}") from exc
    atomic_write(path, text)


def write_learned(directory: str | os.PathLike[str], learned: LearnedLexicon) -> None:
    """Write ``learned.ccg`` (validated with the other files of ``directory``, atomic, under its lock).

    Raises:
        LearnError: if the lexicon would not load afterwards (nothing is written then).
    """
    d = Path(directory)
    with file_lock(d / ".lock"):
        _write_unlocked(d, learned)


# --------------------------------------------------------------------------- the context


@dataclass(frozen=True, slots=True)
class LearningContext:
    """The base lexicon learning builds on: its entries, type hierarchy and templates.

    Args:
        entries: the base lexicon's entries (never changed by learning).
        hierarchy: the type hierarchy meanings are checked in.
        templates: the templates that turn a learned lexeme into entries; with none, an
            entity synonym is learned as a copy of the entity's own entries instead.
        config: the parser configuration (``n_best`` is raised to the learner's).
    """

    entries: tuple[LexicalEntry, ...]
    hierarchy: TypeHierarchy
    templates: tuple[Template, ...] = ()
    config: ParserConfig = field(default_factory=ParserConfig)
    _cache: dict[object, object] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_directory(cls, directory: str | os.PathLike[str], config: ParserConfig | None = None) -> LearningContext:
        """The base of a lexicon directory: every ``*.ccg`` file except ``learned.ccg``, and ``types.txt``.

        Raises:
            LearnError: no types file or no lexicon file; LexiconSyntaxError / LexiconTypeError for a broken one.
        """
        d = Path(directory)
        if not (d / _TYPES_FILE).is_file():
            raise LearnError(f"{d}: no {_TYPES_FILE} in this lexicon directory")
        paths = _base_paths(d)
        if not paths:
            raise LearnError(f"{d}: no lexicon file (*.ccg) besides {LEARNED_FILE}")
        hierarchy = read_types(d / _TYPES_FILE)
        files = [read_lexicon(p) for p in paths]
        entries = compile_entries(files, hierarchy)
        templates = tuple(t for f in files for t in f.templates)
        return cls(entries, hierarchy, templates, config or ParserConfig())

    @property
    def words(self) -> frozenset[str]:
        """Every word the base lexicon covers."""
        hit = self._cache.get("words")
        if hit is None:
            hit = frozenset(tok for e in self.entries for tok in e.tokens)
            self._cache["words"] = hit
        return hit  # type: ignore[return-value]

    def expand(self, statement: Entry | Lexeme) -> tuple[LexicalEntry, ...]:
        """The lexical entries a learned statement yields (``()`` if it does not type-check or no template fits)."""
        key = ("expand", statement, statement.weight)
        hit = self._cache.get(key)
        if hit is None:
            hit = self._expand(statement)
            self._cache[key] = hit
        return hit  # type: ignore[return-value]

    def _expand(self, statement: Entry | Lexeme) -> tuple[LexicalEntry, ...]:
        files = [LexiconFile(self.templates, path="<templates>")] if self.templates else []
        files.append(LexiconFile((statement,), path=LEARNED_FILE))
        try:
            entries = compile_entries(files, self.hierarchy)
        except (LexiconError, CCGParseError):
            return ()
        for e in entries:  # compile_entries checks every meaning; this guards the parser against surprises
            try:
                type_of(e.semantics, self.hierarchy)
            except CCGParseError:
                return ()
        return entries

    def parser(self, extra: Sequence[LexicalEntry], n_best: int) -> Parser:
        """A parser over the base entries plus ``extra``."""
        cfg = replace(self.config, n_best=max(n_best, self.config.n_best))
        return Parser(self.entries + tuple(extra), self.hierarchy, cfg)


def _entry_key(e: LexicalEntry) -> tuple[object, ...]:
    return (e.tokens, e.category, e.semantics)


# --------------------------------------------------------------------------- matching


def meaning_matches(semantics: Term, target: Term, hierarchy: TypeHierarchy | None = None) -> bool:
    """Whether a reading's meaning is the confirmed ``target``.

    Equal normalised terms match. A complete request that names the speaker
    (``get me a coffee``: ``(delivery coffee:it me:sp)``) also matches a target with
    the same task and item and any recipient: the speaker is no KB person, so the
    dialog's confirmed recipient is who "me" was.
    """
    a, b = normalize(semantics), normalize(target)
    if a == b:
        return True
    if isinstance(a, Lambda) or isinstance(b, Lambda):
        return False
    ma, mb = read_meaning(a, hierarchy), read_meaning(b, hierarchy)
    return bool(
        ma.task
        and ma.task == mb.task
        and ma.item == mb.item
        and ma.speaker
        and ma.recipient is None
        and mb.recipient is not None
    )


def _correct(result: ParseResult, target: Term, hierarchy: TypeHierarchy) -> Reading | None:
    for reading in result.readings:  # best first
        if meaning_matches(reading.semantics, target, hierarchy):
            return reading
    return None


def _leaf_entries(reading: Reading) -> list[LexicalEntry]:
    return [d.entry for d in reading.derivation.leaves() if d.rule == "lex" and d.entry is not None]


# --------------------------------------------------------------------------- induction


def _ngrams(tokens: tuple[str, ...], base_words: frozenset[str], max_n: int, max_known: int) -> list[tuple[str, ...]]:
    out: list[tuple[str, ...]] = []
    for i in range(len(tokens)):
        for n in range(1, max_n + 1):
            if i + n > len(tokens):
                break
            words = tokens[i : i + n]
            if any(len(w) > _MAX_WORD_LENGTH for w in words):
                break
            known = sum(w in base_words for w in words)
            if known < len(words) and known <= max_known and words not in out:
                out.append(words)
    return out


@lru_cache(maxsize=4096)
def _is_entity(c: Constant) -> bool:
    return not isinstance(c.type, FunctionType) and str(c.type) != "t"


def _is_modifier(category: object) -> bool:
    """``X/X`` or ``X\\X`` (``please :- S/S``): a word that leaves its argument's meaning as it is.

    Only such constant-free entries are copied to new words ("kindly"); copying ``NP/N``
    or ``PP/NP`` to any unknown word lets GENLEX explain a sentence it cannot parse with
    nonsense ("take [the big]=coffee [boss]=to [a cuppa]=alice").
    """
    return isinstance(category, ComplexCategory) and category.result == category.argument


def _candidate_statements(
    words: tuple[str, ...], target: Term, ctx: LearningContext, params: LearnParams
) -> list[Entry | Lexeme]:
    target_consts = constants(target)
    wanted = set(target_consts)
    out: list[Entry | Lexeme] = []
    seen: set[tuple[object, ...]] = set()

    def add(s: Entry | Lexeme) -> None:
        k = _statement_key(s)
        if k not in seen:
            seen.add(k)
            out.append(s)

    w0 = params.initial_weight
    for c in target_consts:
        if not _is_entity(c):
            continue
        lexeme = Lexeme(words, (c,), w0)
        if ctx.expand(lexeme):
            add(lexeme)
        else:  # no template for the type: copy the entity's own entries
            for e in ctx.entries:
                if constants(e.semantics) == (c,):
                    add(Entry(words, e.category, e.semantics, w0))
    for e in ctx.entries:
        cs = constants(e.semantics)
        if cs:
            if all(c in wanted for c in cs) and any(not _is_entity(c) for c in cs):
                add(Entry(words, e.category, e.semantics, w0))
        elif len(words) <= params.function_ngram and _is_modifier(e.category):
            add(Entry(words, e.category, e.semantics, w0))
    return out


def induce(
    utterance: str,
    meaning: Term,
    ctx: LearningContext,
    learned: Sequence[LearnedStatement] = (),
    params: LearnParams | None = None,
    *,
    forgotten: Iterable[tuple[str, ...]] = (),
) -> tuple[Entry | Lexeme, ...]:
    """Propose new statements that let ``utterance`` parse to ``meaning`` (template GENLEX).

    Args:
        utterance: what the user said.
        meaning: the confirmed logical form.
        ctx: the base lexicon.
        learned: statements learned so far (in the parser while inducing, and their words
            may be re-learned when they led to a wrong reading).
        params: see :class:`LearnParams`.
        forgotten: phrases never to propose.

    Returns:
        the new statements (weight ``initial_weight``) that the best reading with the
        confirmed meaning uses; ``()`` when the utterance already parses to it, or when
        no candidate makes it parse.
    """
    p = params or LearnParams()
    target = normalize(meaning)
    h = ctx.hierarchy
    current = [e for s in learned for e in ctx.expand(s.statement)]
    learned_keys = {_entry_key(e) for e in current}
    result = ctx.parser(current, p.n_best).parse(utterance)
    if result.best is not None and meaning_matches(result.best.semantics, target, h):
        return ()
    banned = set(forgotten)
    known = {_entry_key(e) for e in ctx.entries} | learned_keys
    owners: dict[tuple[object, ...], Entry | Lexeme] = {}
    extra: list[LexicalEntry] = []
    for words in _ngrams(result.tokens, ctx.words, p.max_ngram, p.max_known_words):
        if words in banned:
            continue
        # While inducing, a longer phrase costs a little more, so that of two equally good
        # parses the one with the shorter (more general) new entry wins: "soda", not "a soda".
        tie_break = p.phrase_penalty * (len(words) - 1)
        for s in _candidate_statements(words, target, ctx, p):
            for e in ctx.expand(replace(s, weight=s.weight - tie_break)):
                k = _entry_key(e)
                if k in known or k in owners:
                    continue
                owners[k] = s
                extra.append(e)
    if not extra:
        return ()
    reading = _correct(ctx.parser(current + extra, p.n_best).parse(utterance), target, h)
    if reading is None:
        return ()
    kept: list[Entry | Lexeme] = []
    for e in _leaf_entries(reading):
        owner = owners.get(_entry_key(e))
        if owner is not None and owner not in kept:
            kept.append(owner)
    for s in list(kept):
        for sibling in _siblings(s, ctx, p):
            if all(_entry_key(e) not in known for e in ctx.expand(sibling)) and sibling not in kept:
                kept.append(sibling)
    return tuple(kept)


def _actions(term: Term) -> frozenset[Constant]:
    return frozenset(c for c in constants(term) if not _is_entity(c))


def _siblings(s: Entry | Lexeme, ctx: LearningContext, p: LearnParams) -> list[Entry]:
    """The other frames of the verbs a learned verb entry was copied from (same action constants).

    A new verb learned from "fetch java for bob" as ``(S/PP)/NP`` also gets the
    double-object frame ``(S/NP)/NP`` of ``bring``, so "fetch bob a java" parses too.
    """
    if not isinstance(s, Entry):
        return []
    acts = _actions(s.semantics)
    if not acts:
        return []
    sources = {e.tokens for e in ctx.entries if e.category == s.category and e.semantics == s.semantics}
    out: list[Entry] = []
    for e in ctx.entries:
        if e.tokens in sources and (e.category, e.semantics) != (s.category, s.semantics) and _actions(e.semantics) == acts:
            sib = Entry(s.words, e.category, e.semantics, p.initial_weight)
            if sib not in out and ctx.expand(sib):
                out.append(sib)
    return out


# --------------------------------------------------------------------------- weights


def _owners(ctx: LearningContext, weights: dict[tuple[object, ...], float], stmts: dict[tuple[object, ...], Entry | Lexeme]) -> tuple[list[LexicalEntry], dict[tuple[object, ...], tuple[object, ...]]]:
    entries: list[LexicalEntry] = []
    owner: dict[tuple[object, ...], tuple[object, ...]] = {}
    for k, s in stmts.items():
        for e in ctx.expand(replace(s, weight=weights[k])):
            ek = _entry_key(e)
            if ek not in owner:
                owner[ek] = k
                entries.append(e)
    return entries, owner


def train(
    pairs: Sequence[TrainingPair],
    ctx: LearningContext,
    learned: Sequence[LearnedStatement],
    params: LearnParams | None = None,
) -> tuple[tuple[LearnedStatement, ...], int]:
    """Perceptron weights, evidence counts and pruning for ``learned`` over ``pairs``.

    Returns:
        the surviving statements (new weights, evidence, supporting pair ids), in the
        given order, and how many pairs parse to their confirmed meaning afterwards.
    """
    p = params or LearnParams()
    h = ctx.hierarchy
    stmts = {s.key: s.statement for s in learned}
    weights = {s.key: s.weight for s in learned}
    # Only pairs with a learned word can change or be changed by learned weights.
    words = {w for s in learned for w in s.words}
    relevant = [pair for pair in pairs if words.intersection(tokenize(pair.utterance))]
    rng = random.Random(p.seed)
    for _ in range(p.epochs if stmts else 0):
        # One batch update per epoch: every pair is parsed with the same weights (so one
        # parser, with warm caches, serves the whole pass), then the summed steps are applied.
        rng.shuffle(relevant)
        entries, owner = _owners(ctx, weights, stmts)
        parser = ctx.parser(entries, p.n_best)
        delta: dict[tuple[object, ...], float] = {}
        for pair in relevant:
            result = parser.parse(pair.utterance)
            good = _correct(result, pair.meaning, h)
            if good is None:
                continue
            rival = next((r for r in result.readings if not meaning_matches(r.semantics, pair.meaning, h)), None)
            if rival is None or good.score - rival.score >= p.margin:
                continue
            for e in _leaf_entries(good):
                k = owner.get(_entry_key(e))
                if k is not None:
                    delta[k] = delta.get(k, 0.0) + p.learning_rate
            for e in _leaf_entries(rival):
                k = owner.get(_entry_key(e))
                if k is not None:
                    delta[k] = delta.get(k, 0.0) - p.learning_rate
        changed = False
        for k, d in delta.items():
            if abs(d) > 1e-12:
                new = min(p.max_weight, max(p.min_weight, weights[k] + d))
                changed = changed or new != weights[k]
                weights[k] = new
        if not changed:
            break
    # evidence: the pairs whose best reading is right and uses the statement
    entries, owner = _owners(ctx, weights, stmts)
    parser = ctx.parser(entries, p.n_best)
    support: dict[tuple[object, ...], list[str]] = {k: [] for k in stmts}
    right = 0
    for pair in pairs:
        best = parser.parse(pair.utterance).best
        if best is None or not meaning_matches(best.semantics, pair.meaning, h):
            continue
        right += 1
        for k in dict.fromkeys(owner[_entry_key(e)] for e in _leaf_entries(best) if _entry_key(e) in owner):
            support[k].append(pair.id)
    # A frame with no evidence of its own stays while another frame of the same verb has some.
    families = {
        (s.words, _actions(s.statement.semantics))
        for s in learned
        if support[s.key] and isinstance(s.statement, Entry) and _actions(s.statement.semantics)
    }
    out = []
    for s in learned:
        ids = support[s.key]
        family = isinstance(s.statement, Entry) and (s.words, _actions(s.statement.semantics)) in families
        if ids or family:
            out.append(LearnedStatement(replace(s.statement, weight=round(weights[s.key], 6)), len(ids), tuple(ids)))
    return tuple(out), right


# --------------------------------------------------------------------------- learn / forget


@dataclass(frozen=True, slots=True)
class LearnReport:
    """What one learning step did.

    Attributes:
        added: statements that are new in ``learned.ccg``.
        removed: statements that were pruned (or forgotten).
        learned: every learned statement afterwards.
        pairs: how many pairs were used.
        parsed_before, parsed_after: how many of them parsed to their confirmed meaning before and after.
        problems: lines of the pair store that were skipped, as ``path:line: message``.
        path: the ``learned.ccg`` written.
    """

    added: tuple[LearnedStatement, ...] = ()
    removed: tuple[LearnedStatement, ...] = ()
    learned: tuple[LearnedStatement, ...] = ()
    pairs: int = 0
    parsed_before: int = 0
    parsed_after: int = 0
    problems: tuple[str, ...] = ()
    path: str = ""

    @property
    def changed(self) -> bool:
        """True when statements were added or removed."""
        return bool(self.added or self.removed)


def _count_right(pairs: Sequence[TrainingPair], ctx: LearningContext, learned: Sequence[LearnedStatement], n_best: int) -> int:
    entries = [e for s in learned for e in ctx.expand(s.statement)]
    parser = ctx.parser(entries, n_best)
    right = 0
    for pair in pairs:
        best = parser.parse(pair.utterance).best
        if best is not None and meaning_matches(best.semantics, pair.meaning, ctx.hierarchy):
            right += 1
    return right


def learn(
    directory: str | os.PathLike[str],
    pairs: Sequence[TrainingPair],
    *,
    new: Sequence[TrainingPair] | None = None,
    reset: bool = False,
    params: LearnParams | None = None,
    problems: Sequence[str] = (),
    config: ParserConfig | None = None,
) -> LearnReport:
    """Learn from ``pairs`` into ``directory/learned.ccg`` (induction, perceptron, pruning; one locked step).

    Args:
        directory: the lexicon directory (e.g. ``WORKSPACE/lexicon``).
        pairs: every stored pair (the perceptron and the evidence run over all of them).
        new: the pairs to induce from (default: all of ``pairs``); the agent passes just the
            pair of the dialog that ended.
        reset: start from no learned statements (forgotten phrases stay forgotten).
        params: see :class:`LearnParams`.
        problems: pair-store problems to pass through into the report.
        config: the parser configuration.

    Raises:
        LearnError: no usable lexicon directory, or a result that would not load.
    """
    p = params or LearnParams()
    d = Path(directory)
    with file_lock(d / ".lock"):
        ctx = LearningContext.from_directory(d, config)
        old = read_learned(d)
        start = () if reset else old.statements
        before = _count_right(pairs, ctx, old.statements, p.n_best)
        current = list(start)
        for pair in pairs if new is None else new:
            for s in induce(pair.utterance, pair.meaning, ctx, current, p, forgotten=old.forgotten):
                current.append(LearnedStatement(s, 0, ()))
        kept, after = train(pairs, ctx, current, p)
        old_keys = {s.key for s in old.statements}
        new_keys = {s.key for s in kept}
        result = LearnedLexicon(kept, old.forgotten, old.foreign)
        _write_unlocked(d, result)
    return LearnReport(
        added=tuple(s for s in kept if s.key not in old_keys),
        removed=tuple(s for s in old.statements if s.key not in new_keys),
        learned=kept,
        pairs=len(pairs),
        parsed_before=before,
        parsed_after=after,
        problems=tuple(str(x) for x in problems),
        path=str(d / LEARNED_FILE),
    )


def forget(directory: str | os.PathLike[str], words: str | Sequence[str]) -> tuple[LearnedStatement, ...]:
    """Remove every learned statement for the phrase ``words`` and never learn it again.

    Returns:
        the removed statements (``()`` when there was none; the phrase is listed as forgotten anyway).

    Raises:
        LearnError: for a phrase without words.
    """
    phrase = tuple(tokenize(words if isinstance(words, str) else " ".join(words)))
    if not phrase:
        raise LearnError(f"expected a word or phrase to forget, found {words!r}")
    d = Path(directory)
    with file_lock(d / ".lock"):
        old = read_learned(d)
        removed = tuple(s for s in old.statements if s.words == phrase)
        forgotten = old.forgotten if phrase in old.forgotten else old.forgotten + (phrase,)
        kept = tuple(s for s in old.statements if s.words != phrase)
        _write_unlocked(d, LearnedLexicon(kept, forgotten, old.foreign))
    return removed
