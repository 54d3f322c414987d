'''Lexicon learning from confirmed dialogs: aligned, typed statements that need evidence before trust.

A training pair (:mod:`lexicon.pairs`) is an utterance and the meaning the
robot confirmed for it. Learning has three steps:

1. **Alignment** (:func:`align`). Parse the utterance with the base lexicon and
   the kept learned statements. When the line does not already read as the
   confirmed meaning, take the best reading that *agrees* with it (every task,
   item, person or room it reads, and every known entity word it skips, is one of
   the confirmed request's), and find

   - the *gaps*: the slots of the confirmed request (its task's action constant,
     its item, its recipient or room) that no word of the line says — if "alice"
     is read (or even only typed) as alice, the recipient is no gap;
   - the *spans*: the runs of tokens that reading skips, cut at every token that
     must never be learned (a known entity word, a yes/no word, a negation, a
     self-correction marker such as "wait" or "i mean", a lone letter or the
     residue of a contraction), keeping the runs that hold a word the lexicon
     does not know.

   With as many spans as gaps (at most three), each span is tried for each gap
   with the gap's own type: a task gap gets copies of the known verb entries of
   that task (and their sibling frames, so "scoot to the lab" also teaches "scoot
   into the lab"), an entity gap a lexeme of the entity's own constant and type
   (``big boss :: alice:pe``; a room stays ``ro``). A phrase holds every unknown
   word of its span and at most ``max_known_words`` known ones; a verb's span holds
   one unknown word ("hiya scoot" is a greeting and a verb, not a verb). An assignment
   holds when the best agreeing reading with the candidates reads every span
   through its candidate; of several, the one whose reading skips fewest tokens wins.
   Exactly one assignment must win; otherwise (two spans
   for one gap, one span for two gaps, fillers beside the gap, a line with a
   self-correction, a line the person corrected later) nothing is learned.
   Words without a constant (fillers, modifiers) are never learned: they fill no
   gap, and skipping them costs little.

2. **Evidence before trust.** An aligned statement starts *tentative*: stored
   with the ids of the pairs that aligned it, but not used by the parser. It is
   *kept* (written to ``learned.ccg``, so parsed) once ``min_dialogs`` distinct
   pairs aligned it, or at once when a person confirms it (:func:`confirm`, the
   agent's "Does 'scoot' mean go?"). A no (:func:`refuse`) drops it and it is
   never proposed again.

3. **Weights** (:func:`train`): a structured perceptron with a margin over all
   stored pairs for the kept statements, one batch step per epoch. Whenever a
   reading with the confirmed meaning exists but does not beat the best wrong
   reading by ``margin``, the learned entries of the right derivation gain
   ``learning_rate`` and those of the wrong one lose it. The shipped lexicon's
   weights are never touched. A kept statement's evidence is the pairs that
   aligned it and the pairs whose best reading is right and uses it; one that no
   stored pair supports any more (and that no person confirmed) is dropped.

Kept statements live in ``learned.ccg`` in the lexicon directory, each with a
trailing comment ``# learned evidence=N pairs=ID,... [confirmed]``; ``# forgotten:
WORDS`` lines list phrases never to learn again (:func:`forget`). Tentative and
refused statements are JSON lines in ``tentative.jsonl`` beside it. Both files
are rewritten whole with :func:`grammars.atomic_write` under the lexicon
directory's lock, ``learned.ccg`` only after it compiled together with the other
lexicon files (syntax and types), so the lexicon is never left invalid.

>>> from ccgparse import LexicalEntry, TypeHierarchy, parse_category as c, parse_term as t
>>> h = TypeHierarchy.from_text("pe < e\\nit < e\\nta < e\\n")
>>> base = [LexicalEntry(("bring",), c("(S/PP)/NP"), t("(lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))")),
...         LexicalEntry(("to",), c("PP/NP"), t("(lambda $0:pe $0)")),
...         LexicalEntry(("coffee",), c("NP"), t("coffee:it")), LexicalEntry(("bob",), c("NP"), t("bob:pe"))]
>>> ctx = LearningContext(tuple(base), h)
>>> coffee_for_bob = t("(delivery:<it,<pe,ta>> coffee:it bob:pe)")
>>> [str(s) for s in induce("fetch coffee to bob", coffee_for_bob, ctx)]
['fetch :- (S/PP)/NP : (lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1))) @ -0.5']
>>> [str(s) for s in induce("bring java to bob", coffee_for_bob, ctx)]
['java :- NP : coffee:it @ -0.5']
>>> align("bring java to bob kindly", coffee_for_bob, ctx).reason
'ambiguous: 2 spans (java; kindly) for 1 gap (coffee)'
>>> align("fetch java to bob", coffee_for_bob, ctx).reason
'ambiguous: 1 span (fetch java) for 2 gaps (delivery, coffee)'
'''

from __future__ import annotations

import itertools
import json
import os
import random
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

from ccgparse.errors import CCGParseError
from ccgparse.lexentry import LexicalEntry
from ccgparse.logic import AtomicType, Constant, FunctionType, Lambda, Term, TypeHierarchy, constants, normalize, type_of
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
    parse_lexicon,
    read_lexicon,
    read_types,
)
from lexicon.pairs import TrainingPair
from lexicon.reading import ANAPHOR_TYPES, OPEN_TYPES, ROLE_TYPES, read_meaning

__all__ = [
    "Alignment",
    "DETERMINERS",
    "LEARNED_FILE",
    "LearnError",
    "LearnParams",
    "LearnReport",
    "LearnedLexicon",
    "LearnedStatement",
    "LearningContext",
    "NEGATIONS",
    "SELF_CORRECTIONS",
    "SPEAKER_RELATIVE",
    "STATUSES",
    "TENTATIVE_FILE",
    "align",
    "confirm",
    "contradict",
    "forget",
    "induce",
    "learn",
    "meaning_matches",
    "read_learned",
    "refuse",
    "render_learned",
    "teach",
    "train",
    "write_learned",
]

#: The file of kept learned statements inside a lexicon directory.
LEARNED_FILE = "learned.ccg"
#: The file of tentative and refused statements (JSON lines) beside it.
TENTATIVE_FILE = "tentative.jsonl"
#: What a learned statement can be: used by the parser, waiting for evidence, or refused by a person.
STATUSES = ("kept", "tentative", "refused")
#: Words and phrases by which a person takes back what they just said: a line holding one teaches
#: nothing ("bring alice a coffee, no wait, a coke": the coffee was never meant).
SELF_CORRECTIONS: tuple[tuple[str, ...], ...] = (
    ("no", "wait"), ("wait",), ("i", "mean"), ("actually",), ("sorry",), ("make", "that"), ("rather",), ("instead",),
)
#: Negations: never part of a learned phrase ("not the kitchen" is no name of the kitchen).
NEGATIONS = frozenset("no not never nope nah don't dont doesn't isn't aren't won't can't cannot without".split())
#: Words whose meaning depends on who speaks or who was named before: never part of a learned
#: phrase ("my buddy" confirmed as Bob is Bob for this speaker only; "her desk" for whoever "her" is).
SPEAKER_RELATIVE = frozenset("i me my mine you your yours he him his she her hers we us our ours they them their theirs".split())
#: Possessive determiners: the noun after one names someone only for this speaker ("my buddy").
_POSSESSIVES = frozenset("my your his her our their".split())
#: Articles: a learned phrase never starts with one (the lexicon's N templates take "the", "a").
_ARTICLES = frozenset("the a an some this that these those".split())
#: What a contraction leaves when the tokenizer splits it ("i'd" -> "i", "d").
_CONTRACTION_RESIDUE = frozenset("ll re ve nt".split())
#: Articles and possessive determiners: a noun after one describes someone or something ("the
#: intern", "my colleague"); a name does not take one.
DETERMINERS = _ARTICLES | _POSSESSIVES
_TYPES_FILE = "types.txt"
_MAX_WORD_LENGTH = 64
_MAX_GAPS = 3
_MARK = re.compile(r"#\s*learned\s+evidence=(\d+)(?:\s+pairs=([0-9A-Za-z_,-]*))?(?:\s+(confirmed))?")
_FORGOTTEN = re.compile(r"^#\s*forgotten:\s*(.*?)\s*$")
_MAX_PAIR_IDS = 12
_VERSION = 1

_HEADER = """\
# Words learned from confirmed dialogs (lexicon/learn.py).
# This file is rewritten by `ccgdialog lexicon learn` and after every confirmed dialog;
# `ccgdialog lexicon forget WORDS` removes a phrase and lists it below as forgotten.
# A statement whose line ends in "# learned evidence=N pairs=ID,..." is a learned one:
# N is the number of stored pairs that aligned it or that it helps parse, the ids are some
# of those pairs; "confirmed" means a person said yes to it. Statements still waiting for
# evidence are in tentative.jsonl. Lines without that mark are kept as they are.
"""


class LearnError(LexiconError, ValueError):
    """Learning could not write a valid lexicon, or its input is unusable (no lexicon directory ...)."""


@dataclass(frozen=True, slots=True)
class LearnParams:
    """Knobs of alignment and weight learning.

    Attributes:
        max_ngram: longest phrase (in words) a new statement may have.
        max_known_words: how many words the base lexicon knows a new phrase may hold ("big" of
            "big boss"); more lets a dialog teach phrases such as "to the janitor".
        min_dialogs: how many distinct pairs must align a statement before it is kept (used by
            the parser); a person's yes keeps it at once.
        initial_weight: weight of a new entry (low: below the shipped ones).
        learning_rate: perceptron step.
        margin: a pair is updated until its right reading beats the best wrong one by this much.
        phrase_penalty: while aligning, each word of a candidate phrase beyond the first lowers
            its weight by this much (the shorter of two equally good phrases wins).
        epochs: perceptron passes over the stored pairs.
        min_weight, max_weight: learned weights are clipped to this range.
        n_best: readings the parser returns when looking for the confirmed meaning.
        seed: seeds the order of the pairs in each epoch.
    """

    max_ngram: int = 3
    max_known_words: int = 1
    min_dialogs: int = 2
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
        if self.min_dialogs < 1:
            raise ValueError(f"expected min_dialogs >= 1, found {self.min_dialogs!r}")
        if not self.min_weight <= self.initial_weight <= self.max_weight:
            raise ValueError("expected min_weight <= initial_weight <= max_weight")


# --------------------------------------------------------------------------- learned statements


def _statement_key(s: Entry | Lexeme) -> tuple[object, ...]:
    if isinstance(s, Lexeme):
        return ("lexeme", s.words, s.constants)
    return ("entry", s.words, s.category, s.semantics)


def _family(s: Entry | Lexeme) -> tuple[tuple[str, ...], frozenset[Constant]]:
    """A phrase and what it means: its task constants for a verb (so all frames of one learned verb,
    "bring a coffee" with its open destination included, are one family), else its entities."""
    cs = s.constants if isinstance(s, Lexeme) else constants(s.semantics)
    tasks = frozenset(c for c in cs if isinstance(c.type, FunctionType))
    return s.words, tasks or frozenset(cs)


@dataclass(frozen=True, slots=True)
class LearnedStatement:
    """A learned lexeme or entry with its evidence.

    Attributes:
        statement: the :class:`~lexicon.format.Lexeme` or :class:`~lexicon.format.Entry` (its weight included).
        evidence: how many distinct stored pairs support it (aligned it, or parse right with it).
        pairs: ids of (some of) those pairs.
        confirmed: a person said yes to it ("Does 'scoot' mean go?").
        status: ``"kept"`` (in ``learned.ccg``, used by the parser), ``"tentative"`` (waiting for
            evidence, not used) or ``"refused"`` (a person said no; never proposed again).
    """

    statement: Entry | Lexeme
    evidence: int = 0
    pairs: tuple[str, ...] = ()
    confirmed: bool = False
    status: str = "kept"

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"expected a status among {', '.join(STATUSES)}, found {self.status!r}")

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

    @property
    def family(self) -> tuple[tuple[str, ...], frozenset[Constant]]:
        """Its phrase and what it means: a verb's task constants (all its frames share them), else its entities."""
        return _family(self.statement)

    def render(self) -> str:
        """The statement's line in ``learned.ccg`` with its ``# learned`` mark."""
        ids = ",".join(self.pairs[:_MAX_PAIR_IDS])
        mark = f"# learned evidence={self.evidence}" + (f" pairs={ids}" if ids else "") + (" confirmed" if self.confirmed else "")
        return f"{self.statement}  {mark}"

    def to_json(self) -> str:
        """The statement as one JSON line of ``tentative.jsonl`` (without the line break)."""
        record = {
            "v": _VERSION,
            "status": self.status,
            "statement": str(self.statement),
            "evidence": self.evidence,
            "pairs": list(self.pairs),
            "confirmed": self.confirmed,
        }
        return json.dumps(record, ensure_ascii=False, sort_keys=True)

    def __str__(self) -> str:
        return str(self.statement)


@dataclass(frozen=True, slots=True)
class LearnedLexicon:
    """What learning keeps in a lexicon directory.

    Attributes:
        statements: the kept statements (``learned.ccg``; what the parser uses).
        forgotten: phrases never to learn again.
        foreign: other lines of ``learned.ccg``, kept verbatim.
        tentative: statements waiting for evidence (``tentative.jsonl``; not used by the parser).
        refused: statements a person said no to (never proposed again).
        problems: lines of ``tentative.jsonl`` that were skipped, as ``path:line: message``.
    """

    statements: tuple[LearnedStatement, ...] = ()
    forgotten: tuple[tuple[str, ...], ...] = ()
    foreign: tuple[str, ...] = ()
    tentative: tuple[LearnedStatement, ...] = ()
    refused: tuple[LearnedStatement, ...] = ()
    problems: tuple[str, ...] = field(default=(), compare=False)


def render_learned(learned: LearnedLexicon) -> str:
    """The text of ``learned.ccg`` for ``learned`` (header, forgotten phrases, kept statements, other lines)."""
    lines = [_HEADER.rstrip("\n")]
    lines += [f"# forgotten: {' '.join(words)}" for words in learned.forgotten]
    lines += list(learned.foreign)
    lines += [s.render() for s in learned.statements]
    return "\n".join(lines) + "\n"


def _render_tentative(learned: LearnedLexicon) -> str:
    return "".join(s.to_json() + "\n" for s in learned.tentative + learned.refused)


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
            statements.append(LearnedStatement(s, int(m.group(1)), ids, confirmed=bool(m.group(3))))
        else:
            foreign.append(line)
    return LearnedLexicon(tuple(statements), tuple(forgotten), tuple(foreign))


def _parse_tentative(text: str, path: str) -> tuple[list[LearnedStatement], list[str]]:
    """The statements of ``tentative.jsonl``; a line that is no valid record is skipped and reported."""
    out: list[LearnedStatement] = []
    problems: list[str] = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            if not isinstance(record, dict):
                raise ValueError("expected a JSON object")
            parsed = parse_lexicon(str(record["statement"]) + "\n", path=path).statements
            if len(parsed) != 1 or not isinstance(parsed[0], (Entry, Lexeme)):
                raise ValueError("expected one lexeme or entry in 'statement'")
            pairs = tuple(str(i) for i in record.get("pairs") or ())
            out.append(
                LearnedStatement(
                    parsed[0], int(record.get("evidence", len(pairs))), pairs, bool(record.get("confirmed", False)),
                    str(record.get("status", "tentative")),
                )
            )
        except (ValueError, KeyError, TypeError, LexiconError) as exc:
            problems.append(f"{path}:{number}: {exc}; line skipped")
    return out, problems


def read_learned(directory: str | os.PathLike[str]) -> LearnedLexicon:
    """Read what learning keeps in a lexicon directory (an empty :class:`LearnedLexicon` when nothing).

    ``learned.ccg`` holds the kept statements, ``tentative.jsonl`` the tentative and refused
    ones; a tentative statement that is also kept counts as kept.

    Raises:
        LexiconSyntaxError: if someone broke the syntax of ``learned.ccg`` (a bad line of
            ``tentative.jsonl`` is skipped and listed in ``problems`` instead).
    """
    d = Path(directory)
    path = d / LEARNED_FILE
    learned = LearnedLexicon()
    if path.is_file():
        with open(path, encoding="utf-8", newline="") as handle:
            learned = _parse_learned(handle.read(), str(path))
    extra = d / TENTATIVE_FILE
    if not extra.is_file():
        return learned
    records, problems = _parse_tentative(extra.read_bytes().decode("utf-8", errors="replace"), str(extra))
    kept = {s.key for s in learned.statements}
    tentative = tuple(s for s in records if s.status == "tentative" and s.key not in kept)
    refused = tuple(s for s in records if s.status == "refused")
    return replace(learned, tentative=tentative, refused=refused, problems=tuple(problems))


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
    # learned.ccg first: a crash between the two writes leaves a promoted statement in both files,
    # and a kept statement wins over its tentative copy when read.
    atomic_write(path, text)
    extra = directory / TENTATIVE_FILE
    body = _render_tentative(learned)
    if body or extra.exists():
        atomic_write(extra, body)


def write_learned(directory: str | os.PathLike[str], learned: LearnedLexicon) -> None:
    """Write ``learned.ccg`` and ``tentative.jsonl`` (validated with the other files of ``directory``,
    atomic, under its lock).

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


# --------------------------------------------------------------------------- alignment


@lru_cache(maxsize=4096)
def _is_entity(c: Constant) -> bool:
    return not isinstance(c.type, FunctionType) and str(c.type) != "t"


#: The slots of a request an entity constant can fill (the roles of :data:`lexicon.reading.ROLE_TYPES`).
_SLOT_ROLES = frozenset({"recipient", "item", "room"})


def _role(c: Constant, h: TypeHierarchy) -> str | None:
    """What an entity constant is, by its type: ``"speaker"``, ``"recipient"``, ``"item"``, ``"room"``,
    ``"answer"``, or ``None`` for an open or anaphoric one ("someone", "it") and any other."""
    if not _is_entity(c):
        return None
    special = [name for name, _ in ANAPHOR_TYPES] + list(OPEN_TYPES)
    if any(h.is_subtype(c.type, AtomicType(name)) for name in special):
        return None
    for name, role in ROLE_TYPES:
        if h.is_subtype(c.type, AtomicType(name)):
            return role
    return None


@dataclass(frozen=True, slots=True)
class _Words:
    """What the lexicon says about single tokens, for alignment."""

    known: frozenset[str]  # every token some entry covers
    values: dict[str, frozenset[Constant]]  # token -> the entities (of a slot role) or tasks it names
    answers: frozenset[str]  # tokens of yes/no entries


def _words(ctx: LearningContext, current: Sequence[LexicalEntry]) -> _Words:
    key = ("words-of", tuple(current))
    hit = ctx._cache.get(key)
    if isinstance(hit, _Words):
        return hit
    values: dict[str, set[Constant]] = {}
    answers: set[str] = set()
    for e in tuple(ctx.entries) + tuple(current):
        cs = constants(e.semantics)
        if len(e.tokens) == 1 and any(not _is_entity(c) for c in cs):
            # a verb ("bring"): a word of its tasks, even where a reading skips it
            values.setdefault(e.tokens[0], set()).update(c for c in cs if not _is_entity(c))
            continue
        if not cs or not all(_is_entity(c) for c in cs):
            continue
        for c in cs:
            role = _role(c, ctx.hierarchy)
            if role == "answer":
                answers.update(e.tokens)
            elif role in _SLOT_ROLES:
                for tok in e.tokens:
                    values.setdefault(tok, set()).add(c)
    known = ctx.words | frozenset(t for e in current for t in e.tokens)
    out = _Words(known, {k: frozenset(v) for k, v in values.items()}, frozenset(answers))
    ctx._cache[key] = out
    return out


def _blocked(token: str, words: _Words) -> str | None:
    """Why ``token`` may never be part of a learned phrase, or ``None``."""
    if token in words.values:
        return "a known name or verb"
    if token in words.answers:
        return "a yes or no"
    if token in NEGATIONS:
        return "a negation"
    if any(token in marker for marker in SELF_CORRECTIONS):
        return "a self-correction"
    if token in SPEAKER_RELATIVE:
        return "a word that depends on who speaks"
    if len(token) == 1 or token in _CONTRACTION_RESIDUE:
        return "a lone letter"
    if len(token) > _MAX_WORD_LENGTH or not any(ch.isalpha() for ch in token):
        return "no word"
    return None


def _fits_part_of_speech(phrase: tuple[str, ...], entity: bool) -> bool:
    """Whether English lets ``phrase`` fill a gap of its kind: no word of it is only an adverb or an
    adjective of manner ("pronto", "rapidly", "later"), a name's last word may be a noun, and a verb
    may be a verb or a noun (people verb nouns: "ferry", "courier"). A word the part-of-speech tables
    do not know (a name, slang: "joe", "schlep") may be anything.

    >>> _fits_part_of_speech(("pronto",), True), _fits_part_of_speech(("java",), True), _fits_part_of_speech(("scoot",), False)
    (False, True, True)
    """
    from ccgparse.correction import typed_classes

    def known(word: str) -> frozenset[str]:
        classes = typed_classes(word)
        return frozenset() if classes == {"function"} else classes

    for word in phrase:
        classes = known(word)
        if "adv" in classes and not classes & {"noun", "verb"}:
            return False
    head = known(phrase[-1])
    if not head:
        return True
    return "noun" in head if entity else bool(head & {"verb", "noun"})


def _after_possessive(i: int, tokens: tuple[str, ...]) -> bool:
    """Whether token ``i`` is the noun (or an adjective's noun) of a possessive ("my buddy", "her new
    boss"); "give her a soda" is no possessive (an article comes between)."""
    if i >= 1 and tokens[i - 1] in _POSSESSIVES:
        return True
    return i >= 2 and tokens[i - 2] in _POSSESSIVES and tokens[i - 1] not in _ARTICLES


def _self_correction(tokens: tuple[str, ...]) -> tuple[str, ...] | None:
    return next((marker for marker in SELF_CORRECTIONS if _holds(tokens, marker)), None)


def _leaf_entries(reading: Reading) -> list[LexicalEntry]:
    return [d.entry for d in reading.derivation.leaves() if d.rule == "lex" and d.entry is not None]


def _agrees(
    reading: Reading, tokens: tuple[str, ...], allowed: frozenset[Constant], words: _Words, h: TypeHierarchy
) -> tuple[frozenset[Constant], bool] | None:
    """``(constants the reading's words say, whether it names the speaker)`` when every task and entity
    it reads, and every known name it skips, is one of ``allowed``; else ``None``."""
    read: set[Constant] = set()
    speaker = False
    for e in _leaf_entries(reading):
        for c in constants(e.semantics):
            if not _is_entity(c):
                if c not in allowed:  # another task ("take" read as mention)
                    return None
                read.add(c)
                continue
            role = _role(c, h)
            if role == "speaker":
                speaker = True
            elif role in _SLOT_ROLES:
                if c not in allowed:  # another item, person or room
                    return None
                read.add(c)
    for i in reading.skipped:
        named = words.values.get(tokens[i])
        if named:
            if not named & allowed:  # "alice" skipped in a request for bob, "find" in a delivery
                return None
            read.update(named & allowed)
    return frozenset(read), speaker


@dataclass(frozen=True, slots=True)
class Alignment:
    """What :func:`align` found in one line.

    Attributes:
        statements: what the line teaches (``()`` when it teaches nothing).
        reason: ``"aligned"``, or why nothing is learned.
        gaps: the confirmed request's constants that no word of the line says.
        spans: the unread spans that could fill them.
    """

    statements: tuple[Entry | Lexeme, ...] = ()
    reason: str = ""
    gaps: tuple[Constant, ...] = ()
    spans: tuple[tuple[str, ...], ...] = ()


def _phrases(
    piece: Sequence[int], tokens: tuple[str, ...], words: _Words, p: LearnParams, left: int = 0
) -> list[tuple[str, ...]]:
    """Sub-spans of ``piece`` holding every unknown word of it (at most ``max_known_words`` known ones),
    reaching up to ``left`` tokens further left ("big" of "the big boss", which a reading read alone)."""
    unknown = [i for i in piece if tokens[i] not in words.known]
    lo, hi = unknown[0], unknown[-1] + 1
    out: list[tuple[str, ...]] = []
    for start in range(piece[0] - left, lo + 1):
        for end in range(hi, piece[-1] + 2):
            phrase = tokens[start:end]
            if phrase[0] in _ARTICLES and len(phrase) > 1:
                continue  # "the janitor" is "the" and a word for the janitor, read by the N template
            if len(phrase) <= p.max_ngram and sum(w in words.known for w in phrase) <= p.max_known_words:
                out.append(phrase)
    return out


def _typed(words: tuple[str, ...], gap: Constant, allowed: frozenset[Constant], ctx: LearningContext, w0: float) -> list[Entry | Lexeme]:
    """The statements that let ``words`` mean ``gap`` with its own type: a lexeme of the entity (its
    entries' copies when no template fits), or copies of the known verb entries of the task."""
    if _is_entity(gap):
        lexeme = Lexeme(words, (gap,), w0)
        if ctx.expand(lexeme):
            return [lexeme]
        return [Entry(words, e.category, e.semantics, w0) for e in ctx.entries if constants(e.semantics) == (gap,)]
    out: list[Entry | Lexeme] = []
    for e in ctx.entries:
        cs = constants(e.semantics)
        if gap in cs and all(c in allowed for c in cs):
            s = Entry(words, e.category, e.semantics, w0)
            if s not in out:
                out.append(s)
    return out


def _holds(phrase: tuple[str, ...], part: tuple[str, ...]) -> bool:
    n = len(part)
    return any(phrase[i : i + n] == part for i in range(len(phrase) - n + 1))


def _show(c: Constant) -> str:
    return c.name


def align(
    utterance: str,
    meaning: Term,
    ctx: LearningContext,
    learned: Sequence[LearnedStatement] = (),
    params: LearnParams | None = None,
    *,
    forgotten: Iterable[tuple[str, ...]] = (),
    refused: Iterable[LearnedStatement] = (),
) -> Alignment:
    """Align the unread words of ``utterance`` with the gaps of the confirmed ``meaning`` (see the module docstring).

    Args:
        utterance: what the person said.
        meaning: the confirmed logical form.
        ctx: the base lexicon.
        learned: learned statements; the kept ones are in the parser while aligning.
        params: see :class:`LearnParams`.
        forgotten: phrases never to propose (nor any phrase that holds one).
        refused: statements a person refused (their phrase is never proposed for that meaning again).

    Returns:
        an :class:`Alignment`: the statements (weight ``initial_weight``) the line teaches, or
        none and why.
    """
    p = params or LearnParams()
    target = normalize(meaning)
    h = ctx.hierarchy
    current = [e for s in learned if s.status == "kept" for e in ctx.expand(s.statement)]
    result = ctx.parser(current, p.n_best).parse(utterance)
    tokens = result.tokens
    if result.best is not None and meaning_matches(result.best.semantics, target, h):
        return Alignment(reason="the line already reads as the confirmed request")
    marker = _self_correction(tokens)
    if marker is not None:
        return Alignment(reason=f"the line corrects itself ({' '.join(marker)!r})")
    allowed = frozenset(constants(target))
    slots = [c for c in constants(target) if not _is_entity(c) or _role(c, h) in _SLOT_ROLES]
    words = _words(ctx, current)
    base: tuple[Reading | None, frozenset[Constant], bool] | None = None
    for reading in result.readings:
        agreed = _agrees(reading, tokens, allowed, words, h)
        if agreed is not None:
            base = (reading, *agreed)
            break
    if base is None and result.readings:
        return Alignment(reason="no reading of the line agrees with the confirmed request")
    reading0, said, speaker = base if base is not None else (None, frozenset(), False)
    skipped = sorted(reading0.skipped) if reading0 is not None else list(range(len(tokens)))
    if reading0 is None:  # no reading at all: the known names the line holds must agree too
        for tok in tokens:
            named = words.values.get(tok)
            if named and not named & allowed:
                return Alignment(reason="the line names another thing than the confirmed request")
            said = said | (named or frozenset()) & allowed
    gaps = tuple(
        c for c in slots
        if c not in said and not (speaker and _role(c, h) == "recipient")
    )
    if not gaps:
        return Alignment(reason="every slot of the request is said by a known word; the unread words fill no gap")
    pieces: list[list[int]] = []
    run: list[int] = []
    for i in skipped:
        if run and i != run[-1] + 1:
            pieces.append(run)
            run = []
        if _blocked(tokens[i], words) is not None:
            if run:
                pieces.append(run)
            run = []
            continue
        run.append(i)
    if run:
        pieces.append(run)
    pieces = [piece for piece in pieces if any(tokens[i] not in words.known for i in piece)]
    spans = tuple(tuple(tokens[i] for i in piece) for piece in pieces)
    shown = f"{len(pieces)} span{'s' if len(pieces) != 1 else ''} ({'; '.join(' '.join(s) for s in spans) or 'none'}) " \
            f"for {len(gaps)} gap{'s' if len(gaps) != 1 else ''} ({', '.join(_show(c) for c in gaps)})"
    if len(pieces) != len(gaps) or len(gaps) > _MAX_GAPS:
        return Alignment(reason=f"ambiguous: {shown}", gaps=gaps, spans=spans)
    banned = set(forgotten)
    refused_families = {s.family for s in refused}
    known = {_entry_key(e) for e in ctx.entries} | {_entry_key(e) for e in current}
    found: list[tuple[int, tuple[Entry | Lexeme, ...]]] = []  # (tokens the reading skips, statements)
    for order in itertools.permutations(gaps):
        owners: dict[tuple[object, ...], tuple[int, Entry | Lexeme]] = {}
        extra: list[LexicalEntry] = []
        for k, (piece, gap) in enumerate(zip(pieces, order)):
            if not _is_entity(gap) and sum(tokens[i] not in words.known for i in piece) > 1:
                continue  # a new verb is one new word ("zip over"); "hiya scoot" holds a filler too
            # A name may take in the plain words just before it that the first reading read ("the big
            # [boss]": "big boss"); a verb never does ("please [scoot]" is no verb "please scoot").
            left = 0
            if _is_entity(gap) and _after_possessive(piece[0], tokens):
                continue  # "my buddy", "her new boss": whom it names depends on who speaks
            if _is_entity(gap):
                while left < p.max_known_words and piece[0] - left - 1 >= 0:
                    prev = piece[0] - left - 1
                    if prev in skipped or tokens[prev] not in words.known or _blocked(tokens[prev], words) is not None:
                        break
                    left += 1
            for phrase in _phrases(piece, tokens, words, p, left):
                if any(_holds(phrase, f) for f in banned):  # "java" forgotten: no "java to" either
                    continue
                # A longer phrase costs a little more, so that of two equally good readings the one
                # with the shorter new statement wins: "soda", not "a soda".
                tie_break = p.phrase_penalty * (len(phrase) - 1)
                if not _fits_part_of_speech(phrase, _is_entity(gap)):
                    continue  # "pronto" is no item, "rapidly" no verb: English says what they are
                for s in _typed(phrase, gap, allowed, ctx, p.initial_weight):
                    meant = _family(s)[1]
                    if any(_holds(phrase, w) and meant == c for w, c in refused_families):
                        continue  # "soda" refused as coke: no "a soda" as coke either
                    for e in ctx.expand(replace(s, weight=s.weight - tie_break)):
                        ek = _entry_key(e)
                        if ek not in known and ek not in owners:
                            owners[ek] = (k, s)
                            extra.append(e)
        if len({k for k, _ in owners.values()}) < len(pieces):
            continue
        parsed = ctx.parser(current + extra, p.n_best).parse(utterance)
        for reading in parsed.readings:
            agreed = _agrees(reading, tokens, allowed, words, h)
            if agreed is None:
                continue
            used: dict[int, list[Entry | Lexeme]] = {}
            for e in _leaf_entries(reading):
                owner = owners.get(_entry_key(e))
                if owner is not None and owner[1] not in used.setdefault(owner[0], []):
                    used[owner[0]].append(owner[1])
            if len(used) == len(pieces) and all(len(v) == 1 for v in used.values()):
                found.append((len(reading.skipped), tuple(used[k][0] for k in range(len(pieces)))))
            break  # only the best agreeing reading counts
    if not found:
        return Alignment(reason=f"no typed statement for {shown} gives a reading that agrees", gaps=gaps, spans=spans)
    # Of two ways to fill the gaps, the one whose reading reads more of the line wins ("bring a
    # [soda] to the [top dog]" reads "a" and "to"; soda as the person and top dog as the item
    # would skip both); a tie is ambiguous.
    fewest = min(n for n, _ in found)
    best = {statements for n, statements in found if n == fewest}
    if len(best) > 1:
        return Alignment(reason=f"ambiguous: {shown} align in {len(best)} ways", gaps=gaps, spans=spans)
    kept = list(best.pop())
    for s in list(kept):
        for sibling in _siblings(s, ctx, p):
            if sibling not in kept and _family(sibling) not in refused_families and all(
                _entry_key(e) not in known for e in ctx.expand(sibling)
            ):
                kept.append(sibling)
    return Alignment(tuple(kept), "aligned", gaps, spans)


def induce(
    utterance: str,
    meaning: Term,
    ctx: LearningContext,
    learned: Sequence[LearnedStatement] = (),
    params: LearnParams | None = None,
    *,
    forgotten: Iterable[tuple[str, ...]] = (),
    refused: Iterable[LearnedStatement] = (),
) -> tuple[Entry | Lexeme, ...]:
    """The statements :func:`align` finds for ``utterance`` and ``meaning`` (``()`` when it teaches nothing).

    Takes the arguments of :func:`align`.
    """
    return align(utterance, meaning, ctx, learned, params, forgotten=forgotten, refused=refused).statements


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
    """Perceptron weights, evidence counts and pruning for the kept statements ``learned`` over ``pairs``.

    A statement's evidence is the stored pairs among its :attr:`LearnedStatement.pairs` (those that
    aligned it) and the pairs whose best reading is right and uses it; without any (and without
    a person's yes) it is dropped.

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
    # Evidence: the stored pairs that aligned a statement and those whose best reading is right and
    # uses it. A frame with no evidence of its own stays while another frame of the same verb has
    # some; a statement a person confirmed always stays.
    stored = {pair.id for pair in pairs}
    for s in learned:
        support[s.key] = list(dict.fromkeys([i for i in s.pairs if i in stored] + support[s.key]))
    families = {
        (s.words, _actions(s.statement.semantics))
        for s in learned
        if support[s.key] and isinstance(s.statement, Entry) and _actions(s.statement.semantics)
    }
    out = []
    for s in learned:
        ids = support[s.key]
        family = isinstance(s.statement, Entry) and (s.words, _actions(s.statement.semantics)) in families
        if ids or family or s.confirmed:
            statement = replace(s.statement, weight=round(weights[s.key], 6))
            out.append(LearnedStatement(statement, len(ids), tuple(ids), confirmed=s.confirmed))
    return tuple(out), right


# --------------------------------------------------------------------------- learn / confirm / forget


@dataclass(frozen=True, slots=True)
class LearnReport:
    """What one learning step did.

    Attributes:
        added: statements that became kept in this step (now in ``learned.ccg``, used by the parser).
        removed: kept statements that were pruned (or forgotten).
        learned: every kept statement afterwards.
        tentative: the tentative statements this step aligned (new ones, or old ones with more
            evidence that is still not enough).
        pairs: how many pairs were used.
        parsed_before, parsed_after: how many of them parsed to their confirmed meaning before and after.
        problems: lines of the pair store (or of ``tentative.jsonl``) that were skipped, as ``path:line: message``.
        path: the ``learned.ccg`` written.
        reasons: for each pair learned from, ``(pair id, why it taught what it taught)``.
    """

    added: tuple[LearnedStatement, ...] = ()
    removed: tuple[LearnedStatement, ...] = ()
    learned: tuple[LearnedStatement, ...] = ()
    tentative: tuple[LearnedStatement, ...] = ()
    pairs: int = 0
    parsed_before: int = 0
    parsed_after: int = 0
    problems: tuple[str, ...] = ()
    path: str = ""
    reasons: tuple[tuple[str, str], ...] = ()

    @property
    def changed(self) -> bool:
        """True when kept statements were added or removed."""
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
    """Learn from ``pairs`` into ``directory`` (alignment, evidence, perceptron, pruning; one locked step).

    Every statement a new pair aligns gets that pair as evidence; a tentative statement with
    ``min_dialogs`` distinct pairs becomes kept.

    Args:
        directory: the lexicon directory (e.g. ``WORKSPACE/lexicon``).
        pairs: every stored pair (the perceptron and the evidence run over all of them).
        new: the pairs to align (default: all of ``pairs``); the agent passes just the
            pair of the dialog that ended.
        reset: start from no learned statements, kept or tentative (forgotten phrases stay
            forgotten, refused statements refused).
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
        kept = [] if reset else list(old.statements)
        tentative = {} if reset else {s.key: s for s in old.tentative}
        before = _count_right(pairs, ctx, old.statements, p.n_best)
        touched: list[tuple[object, ...]] = []
        reasons: list[tuple[str, str]] = []
        for pair in pairs if new is None else new:
            found = align(pair.utterance, pair.meaning, ctx, kept, p, forgotten=old.forgotten, refused=old.refused)
            reasons.append((pair.id, found.reason))
            kept_keys = {s.key for s in kept}
            for s in found.statements:
                k = _statement_key(s)
                if k in kept_keys:
                    continue
                prior = tentative.get(k)
                ids = prior.pairs if prior is not None else ()
                if pair.id not in ids:
                    ids = ids + (pair.id,)
                tentative[k] = LearnedStatement(s, len(ids), ids, prior.confirmed if prior else False, "tentative")
                if k not in touched:
                    touched.append(k)
            # A phrase confirmed dialogs showed with two meanings ("treat" as the apple twice and the
            # sandwich once) is trusted with neither until a person says which: a kept statement a
            # person did not confirm goes back to waiting when another meaning of its phrase turns up.
            for held in list(kept):
                if not held.confirmed and _contested(held, tentative.values(), kept):
                    kept.remove(held)
                    tentative[held.key] = replace(held, status="tentative")
            # Evidence before trust: a statement aligned by enough distinct dialogs is kept (used by the
            # parser), unless its phrase has another meaning too.
            for k, waiting in list(tentative.items()):
                if waiting.evidence >= p.min_dialogs and not _contested(waiting, tentative.values(), kept):
                    kept.append(replace(waiting, status="kept"))
                    del tentative[k]
        trained, after = train(pairs, ctx, kept, p)
        old_keys = {s.key for s in old.statements}
        new_keys = {s.key for s in trained}
        result = LearnedLexicon(trained, old.forgotten, old.foreign, tuple(tentative.values()), old.refused)
        _write_unlocked(d, result)
    return LearnReport(
        added=tuple(s for s in trained if s.key not in old_keys),
        removed=tuple(s for s in old.statements if s.key not in new_keys),
        learned=trained,
        tentative=tuple(tentative[k] for k in touched if k in tentative),
        pairs=len(pairs),
        parsed_before=before,
        parsed_after=after,
        problems=tuple(str(x) for x in problems) + old.problems,
        path=str(d / LEARNED_FILE),
        reasons=tuple(reasons),
    )


def _contested(statement: LearnedStatement, *others: Iterable[LearnedStatement]) -> bool:
    """Whether another statement of the same phrase means something else (another entity or task)."""
    words, meaning = statement.family
    return any(o.words == words and o.family[1] != meaning for group in others for o in group)


def contradict(directory: str | os.PathLike[str], utterance: str, meaning: Term) -> tuple[LearnedStatement, ...]:
    """A person corrected a reading of ``utterance`` to ``meaning``: the kept statements nobody confirmed
    whose phrase the line holds and whose meaning ``meaning`` does not have are refused (never used or
    proposed again), so a wrong word the robot trusted is unlearned by talking.

    ("bring a treat to ellen" read with a learned ``treat :: apple:it``, the person said no and
    confirmed the sandwich: ``treat`` as the apple is refused.)

    Returns:
        the statements refused.

    Raises:
        LearnError: if the lexicon would not load afterwards (nothing is written then).
    """
    tokens = tuple(tokenize(utterance))
    wanted = frozenset(constants(meaning))
    d = Path(directory)
    with file_lock(d / ".lock"):
        old = read_learned(d)
        dropped = tuple(
            s for s in old.statements
            if _holds(tokens, s.words) and not s.confirmed and not (s.family[1] & wanted)
        )
        if dropped:
            _write_unlocked(d, _refused(old, dropped))
    return dropped


def _refused(old: LearnedLexicon, dropped: Sequence[LearnedStatement]) -> LearnedLexicon:
    """``old`` with the phrases and meanings (all frames) of ``dropped`` taken out of the kept and
    tentative statements and listed as refused (each once)."""
    families = {s.family for s in dropped}
    seen = {r.key for r in old.refused}
    refused = list(old.refused)
    for s in dropped:
        if s.key not in seen:
            seen.add(s.key)
            refused.append(replace(s, status="refused", confirmed=False))
    return replace(
        old,
        statements=tuple(s for s in old.statements if s.family not in families),
        tentative=tuple(s for s in old.tentative if s.family not in families),
        refused=tuple(refused),
    )


def _family_of(statement: LearnedStatement | Entry | Lexeme) -> tuple[tuple[str, ...], frozenset[Constant]]:
    return statement.family if isinstance(statement, LearnedStatement) else _family(statement)


def confirm(directory: str | os.PathLike[str], statement: LearnedStatement | Entry | Lexeme) -> tuple[LearnedStatement, ...]:
    """A person said yes to ``statement``: it and the other frames of its phrase and meaning are kept at once.

    Args:
        directory: the lexicon directory.
        statement: a tentative (or kept) statement; every tentative statement with its phrase and
            constants (the frames of one learned verb) is confirmed with it.

    Returns:
        the statements now kept as confirmed by a person (``()`` when none matched).

    Raises:
        LearnError: if the lexicon would not load with them (nothing is written then).
    """
    d = Path(directory)
    with file_lock(d / ".lock"):
        new, confirmed = _confirmed(read_learned(d), _family_of(statement))
        if confirmed:
            _write_unlocked(d, new)
    return confirmed


def _confirmed(
    old: LearnedLexicon, family: tuple[tuple[str, ...], frozenset[Constant]]
) -> tuple[LearnedLexicon, tuple[LearnedStatement, ...]]:
    """``old`` with every kept or tentative statement of ``family`` kept as confirmed by a person, and
    those statements (``()``, and ``old`` as it is, when none has that family)."""
    moved = tuple(replace(s, status="kept", confirmed=True) for s in old.tentative if s.family == family)
    kept = [replace(s, confirmed=True) if s.family == family else s for s in old.statements]
    marked = tuple(s for s in kept if s.family == family)
    if not moved and not marked:
        return old, ()
    rest = tuple(s for s in old.tentative if s.family != family)
    return replace(old, statements=tuple(kept) + moved, tentative=rest), marked + moved


def teach(directory: str | os.PathLike[str], statement: Entry | Lexeme) -> tuple[LearnedStatement, ...]:
    """A person taught ``statement`` in so many words ("joe means coffee", then a yes to "Is 'joe' another
    word for coffee?"): it is kept at once as confirmed by a person, like a tentative one :func:`confirm`
    keeps. A phrase the workspace forgot, or refused with that meaning, is not taught again.

    Returns:
        the statements now kept as confirmed (``()`` for a forgotten or refused phrase).

    Raises:
        LearnError: if the lexicon would not load with it (nothing is written then).
    """
    family = _family(statement)
    d = Path(directory)
    with file_lock(d / ".lock"):
        old = read_learned(d)
        if any(_holds(statement.words, f) for f in old.forgotten) or any(r.family == family for r in old.refused):
            return ()
        new, confirmed = _confirmed(old, family)
        if not confirmed:
            confirmed = (LearnedStatement(statement, 0, (), True, "kept"),)
            rest = tuple(s for s in old.tentative if s.words != statement.words)  # its other meanings wait no more
            new = replace(old, statements=old.statements + confirmed, tentative=rest)
        _write_unlocked(d, new)
    return confirmed


def refuse(directory: str | os.PathLike[str], statement: LearnedStatement | Entry | Lexeme) -> tuple[LearnedStatement, ...]:
    """A person said no to ``statement``: its phrase and meaning (all frames) are dropped and never proposed again.

    Returns:
        the statements dropped (tentative or kept), now listed as refused.

    Raises:
        LearnError: if the lexicon would not load afterwards (nothing is written then).
    """
    family = _family_of(statement)
    d = Path(directory)
    with file_lock(d / ".lock"):
        old = read_learned(d)
        dropped = tuple(s for s in old.tentative + old.statements if s.family == family)
        if dropped:
            new = _refused(old, dropped)
        else:  # a statement the workspace no longer holds: it is still never proposed again
            own = statement if isinstance(statement, LearnedStatement) else LearnedStatement(statement)
            new = _refused(old, (own,))
        _write_unlocked(d, new)
    return dropped


def forget(directory: str | os.PathLike[str], words: str | Sequence[str]) -> tuple[LearnedStatement, ...]:
    """Remove every learned statement for the phrase ``words``, kept or tentative, and never learn it again.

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
        removed = tuple(s for s in old.statements + old.tentative if s.words == phrase)
        forgotten = old.forgotten if phrase in old.forgotten else old.forgotten + (phrase,)
        _write_unlocked(
            d,
            replace(
                old,
                statements=tuple(s for s in old.statements if s.words != phrase),
                tentative=tuple(s for s in old.tentative if s.words != phrase),
                forgotten=forgotten,
            ),
        )
    return removed
