"""Reading misspelled and split words as words of the lexicon.

People type "coffe", "sandwhich", "alcie", "teh" and "ham burger". A token that no lexical
entry covers may be read as a word of the lexicon that is close to it, and two adjacent
tokens whose concatenation is a lexicon word may be read as that word. Each such reading is
a :class:`Correction`; the parser adds it to the chart as one more lexical edge with a cost
(it never replaces the typed word), so readings with and without it compete by score.

Closeness is the Damerau-Levenshtein distance in its optimal-string-alignment form (an
insertion, deletion, substitution or transposition of two adjacent letters each counts 1):
distance 1 for a typed word of 3 to 5 characters, up to 2 from 6 characters on
(:func:`max_distance`). Tokens with a digit are never corrected, and shorter tokens only by
the stricter rule for very short tokens below. A four-letter name such as "nate" is thus
never read as "dave" (distance 2).

Candidates come from a deletion-neighbourhood index (symmetric delete): every lexicon word
is stored under each string made by deleting up to two of its characters, a typed word looks
up its own deletions, and only the words found there have their distance computed.

>>> index = SpellingIndex({"coffee": 2, "coke": 2, "alice": 1, "the": 1})
>>> index.candidates("coffe", 3)
(('coffee', 1),)
>>> index.candidates("teh", 3), index.candidates("nate", 3)
((('the', 1),), ())
>>> edit_distance("alcie", "alice")
1

**Real English words.** A token that is not a lexicon word may still be a word of English:
"my friend hiroshi" is not "my find hiroshi", and "the new intern" is not "the new enter". A
token whose Zipf frequency in English (:func:`is_common_word`, from the maintained
``wordfreq`` lists) is at least :data:`COMMON_ZIPF` = 3.6 (about four uses per million words)
is a *common word*: it is read as a different lexicon word only when that gives the only
full reading (no reading that leaves it unread uses every other token) and keeps its part of
speech (:func:`keeps_part_of_speech`). The threshold sits between the typos people make
often enough to appear in web text and the real words of requests: "teh" 3.04, "tot" 3.16,
"fro" 3.32 and "somethin" 3.51 are below it and corrected as before, as are "coffe" 2.13,
"sandwhich" 1.97, "cofee" 1.49 and "alcie" (not listed, 0); "intern" 3.67, "form" 5.31 and
"friend" 5.37 are above it. A lower threshold would guard the typos above ("teh" is a word
only of web text); a higher one would leave "intern" unguarded. (The figures are wordfreq's
large list; the parser reads its ``small`` list, which has every word from Zipf 3 on with the
same figures and answers its first look-up some fifteen times sooner.)

*Part of speech* of the typed word comes from ``lemminflect``'s English lemma tables (an
offline resource shipped in its wheel): the universal tags it knows the word under, NOUN and
PROPN as ``noun``, VERB and AUX as ``verb``, ADJ as ``adj``, ADV as ``adv``; a common word
those open-class tables do not know ("from", "than", a name such as "nate") is ``function``.
The part of speech of the lexicon word comes from the categories of its entries
(:func:`category_class`): ``N``/``NP`` a noun, ``N/N`` and ``NP/NP`` an adjective, ``S/S``
and ``S\\S`` an adverb, any other functor with the result ``S`` a verb, everything else
(``PP/NP``, ``NP/N``, ``(NP\\NP)/NP``, an answer word ``S``, ...) a function word; a word
with one entry of a function word is a function word whatever its other entries (the
grammar lets "for" head "coffee for bob" with a verb's category). The part of speech is kept
when the two sets share a class: "friend" (noun) is never "find" (verb), "form" (noun,
verb) never "from" (function word); "intern" (noun, verb) could be "enter" (verb), but only
where that is the only full reading. Both lists are loaded on first use: wordfreq when an
unknown word first has a correction to weigh, lemminflect when such a word is first a common
one; starting the parser, or parsing words the lexicon has, never pays for them.

**Very short tokens and joined words.** Tokens under :data:`MIN_LENGTH` letters ("t", "g",
"ot") are read only as the lexicon's short function words (:func:`is_short_function_word`:
two or three letters, no entry a noun or an adjective), at distance 1 and a higher cost, and only
where that yields a full reading: "go t the lab", "g to the lab", "go ot the lab". A single
letter that could be the article "a", the pronoun "i" or an initial (it stands next to a word
the lexicon does not know, the name it would be the initial of) is never corrected. A token
that is two lexicon words typed together ("tothe") may be read as both
(:func:`split_token`), again only where that yields a full reading.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass

from .category import AtomicCategory, Category, ComplexCategory

__all__ = [
    "COMMON_ZIPF",
    "Correction",
    "LONG_WORD",
    "MIN_LENGTH",
    "SpellingIndex",
    "category_class",
    "corrected_matches",
    "could_be_initial",
    "edit_distance",
    "is_common_word",
    "is_short_function_word",
    "keeps_part_of_speech",
    "max_distance",
    "short_candidates",
    "split_token",
    "typed_classes",
    "word_zipf",
]

#: Tokens (and lexicon words) shorter than this are never corrected (nor offered) by the
#: spelling index; only :func:`short_candidates` reads them, as short function words.
MIN_LENGTH = 3
#: From this length on a typed word may be corrected at distance 2 (below it, distance 1 only).
LONG_WORD = 6
# the deepest deletion neighbourhood the index stores (the largest distance ever allowed)
_DEPTH = 2
# the per-token candidate cache is dropped when it grows past this (a long-running parser)
_CACHE_LIMIT = 50_000
#: Tokens at least this frequent in English (Zipf scale of ``wordfreq``) are common words.
COMMON_ZIPF = 3.6
#: The longest lexicon word a token under :data:`MIN_LENGTH` letters may be read as.
SHORT_MAX = 3
# lemminflect's open-class tags and the class each stands for
_UPOS_CLASS = {"NOUN": "noun", "PROPN": "noun", "VERB": "verb", "AUX": "verb", "ADJ": "adj", "ADV": "adv"}
# single letters that are words themselves, never a typo of another one
_LETTER_WORDS = frozenset({"a", "i"})


@dataclass(frozen=True, slots=True)
class Correction:
    """How a reading read typed tokens as a word of the lexicon.

    Attributes:
        start, end: the token indices it covers (half-open; two tokens for a split word).
        typed: the typed tokens joined by a space (``"coffe"``, ``"ham burger"``).
        read_as: the lexicon word they were read as (``"coffee"``, ``"hamburger"``).
        cost: what it added to the reading's score (``correction_cost`` per edit; negative).
    """

    start: int
    end: int
    typed: str
    read_as: str
    cost: float

    def __str__(self) -> str:
        return f"{self.typed} -> {self.read_as}"


def max_distance(token: str) -> int:
    """The largest edit distance at which ``token`` may be corrected: 0 (never) for a token
    shorter than :data:`MIN_LENGTH` or with a digit, 1 below :data:`LONG_WORD` characters, else 2.

    >>> max_distance("to"), max_distance("nate"), max_distance("sandwhich"), max_distance("r2d2x")
    (0, 1, 2, 0)
    """
    if len(token) < MIN_LENGTH or any(ch.isdigit() for ch in token):
        return 0
    return 1 if len(token) < LONG_WORD else 2


def edit_distance(a: str, b: str, limit: int | None = None) -> int:
    """The optimal-string-alignment Damerau-Levenshtein distance between ``a`` and ``b``.

    Insertions, deletions, substitutions and transpositions of adjacent characters each cost
    1 (a substring is not edited twice). With ``limit``, any distance above it is returned
    as ``limit + 1`` (the computation stops early).

    >>> edit_distance("coffe", "coffee"), edit_distance("teh", "the"), edit_distance("nate", "dave")
    (1, 1, 2)
    >>> edit_distance("kitchen", "chicken", limit=2)
    3
    """
    cap = limit if limit is not None else len(a) + len(b)
    if abs(len(a) - len(b)) > cap:
        return cap + 1
    before: list[int] | None = None
    prev = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        ca = a[i - 1]
        lowest = i
        for j in range(1, len(b) + 1):
            cb = b[j - 1]
            d = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb))
            if before is not None and j > 1 and ca == b[j - 2] and a[i - 2] == cb and ca != cb:
                d = min(d, before[j - 2] + 1)
            cur[j] = d
            if d < lowest:
                lowest = d
        if lowest > cap:
            return cap + 1
        before, prev = prev, cur
    return min(prev[len(b)], cap + 1)


def _deletions(word: str, depth: int) -> set[str]:
    """Every string made from ``word`` by deleting up to ``depth`` characters (``word`` included)."""
    out = {word}
    frontier = {word}
    for _ in range(depth):
        frontier = {w[:k] + w[k + 1:] for w in frontier for k in range(len(w))}
        out |= frontier
    return out


class SpellingIndex:
    """The words of a lexicon indexed for correction (built once per grammar, then queried).

    Args:
        frequencies: word -> how many lexical entries use it (the tie-breaker between
            candidates at one distance); words shorter than :data:`MIN_LENGTH` are left out.
    """

    __slots__ = ("frequency", "_by_deletion", "_cache")

    def __init__(self, frequencies: Mapping[str, int]) -> None:
        self.frequency: dict[str, int] = {w: int(n) for w, n in frequencies.items() if len(w) >= MIN_LENGTH}
        by_deletion: dict[str, list[str]] = {}
        for word in sorted(self.frequency):
            for key in _deletions(word, _DEPTH):
                by_deletion.setdefault(key, []).append(word)
        self._by_deletion = by_deletion
        self._cache: dict[tuple[str, int], tuple[tuple[str, int], ...]] = {}

    def __contains__(self, word: object) -> bool:
        return word in self.frequency

    def __len__(self) -> int:
        return len(self.frequency)

    def candidates(self, token: str, limit: int) -> tuple[tuple[str, int], ...]:
        """The lexicon words ``token`` may be read as, with their distances: at most ``limit``,
        nearest first, then the more frequent, then alphabetically. ``()`` for a token that is
        too short, has a digit, is itself a lexicon word, or has no word near enough."""
        key = (token, limit)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        reach = max_distance(token)
        found: dict[str, int] = {}
        if reach and token not in self.frequency:
            for variant in _deletions(token, reach):
                for word in self._by_deletion.get(variant, ()):
                    if word not in found:
                        found[word] = edit_distance(token, word, reach)
        ranked = sorted(((d, -self.frequency[w], w) for w, d in found.items() if d <= reach))
        res = tuple((w, d) for d, _f, w in ranked[:limit])
        if len(self._cache) > _CACHE_LIMIT:
            self._cache.clear()
        self._cache[key] = res
        return res

    def split(self, left: str, right: str) -> str | None:
        """The lexicon word that ``left`` and ``right`` typed apart make together, if any
        (``"ham"``, ``"burger"`` -> ``"hamburger"``); pieces with a digit are not joined."""
        if any(ch.isdigit() for ch in left + right):
            return None
        word = left + right
        return word if word in self.frequency else None


# --------------------------------------------------------------------------- real English words


@functools.lru_cache(maxsize=1)
def _zipf() -> Callable[..., float]:
    # imported here: the lists take a fifth of a second to load, and only a parse with an
    # unknown word of MIN_LENGTH letters or more ever asks for them
    from wordfreq import zipf_frequency

    return zipf_frequency  # type: ignore[no-any-return]


@functools.lru_cache(maxsize=1)
def _lemmas() -> Callable[[str], Mapping[str, tuple[str, ...]]]:
    # imported here for the same reason (its tables take about half a second)
    from lemminflect import getAllLemmas

    return getAllLemmas  # type: ignore[no-any-return]


@functools.lru_cache(maxsize=8192)
def word_zipf(token: str) -> float:
    """The Zipf frequency of ``token`` in English (0 for a word the lists do not have; 7 is "the").

    >>> word_zipf("does") > 5.6 > word_zipf("water") > word_zipf("kombucha")
    True
    """
    return float(_zipf()(token, "en", wordlist="small"))


@functools.lru_cache(maxsize=8192)
def is_common_word(token: str) -> bool:
    """Whether ``token`` is a common English word: :data:`MIN_LENGTH` letters or more, no
    digit, and a Zipf frequency in English of at least :data:`COMMON_ZIPF`.

    Shorter tokens are never common words here: one or two letters are frequent as initials
    and abbreviations, and the rule for them is :func:`short_candidates`.

    >>> is_common_word("friend"), is_common_word("intern"), is_common_word("teh"), is_common_word("coffe")
    (True, True, False, False)
    """
    if len(token) < MIN_LENGTH or any(ch.isdigit() for ch in token):
        return False
    return bool(_zipf()(token, "en", wordlist="small") >= COMMON_ZIPF)


@functools.lru_cache(maxsize=8192)
def typed_classes(token: str) -> frozenset[str]:
    """The parts of speech a typed English word may have: ``noun``, ``verb``, ``adj``, ``adv``
    from lemminflect's lemma tables, or ``{"function"}`` for a word those open-class tables do
    not know (a preposition, determiner, pronoun or conjunction, or a name).

    >>> sorted(typed_classes("friend")), sorted(typed_classes("intern")), sorted(typed_classes("from"))
    (['noun'], ['noun', 'verb'], ['function'])
    """
    found = frozenset(_UPOS_CLASS[tag] for tag in _lemmas()(token) if tag in _UPOS_CLASS)
    return found or frozenset({"function"})


def category_class(category: Category) -> str:
    """The part of speech a lexical category stands for: ``noun`` (``N``, ``NP``), ``adj``
    (``N/N``, ``NP/NP``), ``adv`` (``S/S``, ``S\\S``), ``verb`` (any other functor whose
    result is ``S``) or ``function`` (the rest: ``PP/NP``, ``NP/N``, ``(NP\\NP)/NP``, and
    ``S`` alone, the category of answer words and greetings such as "yes" and "hello").

    >>> from ccgparse.category import parse_category as c
    >>> [category_class(c(t)) for t in ("NP", "N/N", "S/S", "(S/PP)/NP", "PP/NP", "NP/N")]
    ['noun', 'adj', 'adv', 'verb', 'function', 'function']
    """
    if isinstance(category, AtomicCategory):
        return "noun" if category.name in ("N", "NP") else "function"
    if (
        isinstance(category, ComplexCategory)
        and isinstance(category.result, AtomicCategory)
        and category.result == category.argument
        and category.result.name in ("N", "NP", "S")
    ):
        return "adv" if category.result.name == "S" else "adj"
    result: Category = category
    while isinstance(result, ComplexCategory):
        result = result.result
    return "verb" if isinstance(result, AtomicCategory) and result.name == "S" else "function"


def keeps_part_of_speech(token: str, target: Collection[str]) -> bool:
    """Whether reading the typed word ``token`` as a lexicon word whose entries have the
    classes ``target`` (:func:`category_class`) keeps its part of speech: the word's
    :func:`typed_classes` and ``target`` share one.

    >>> keeps_part_of_speech("friend", {"verb"}), keeps_part_of_speech("intern", {"verb"})
    (False, True)
    """
    return not typed_classes(token).isdisjoint(target)


def is_short_function_word(word: str, classes: Collection[str]) -> bool:
    """Whether the lexicon word ``word`` (its entries of the classes ``classes``) is one a
    token under :data:`MIN_LENGTH` letters may be read as: two to :data:`SHORT_MAX` letters,
    and no entry a noun or an adjective (a name, an item or a room is never read from one or
    two letters).

    >>> is_short_function_word("to", {"function"}), is_short_function_word("bob", {"noun"})
    (True, False)
    """
    return 2 <= len(word) <= SHORT_MAX and not {"noun", "adj"} & set(classes)


def short_candidates(token: str, words: Mapping[str, int]) -> tuple[tuple[str, int], ...]:
    """The short function words that the token ``token`` of fewer than :data:`MIN_LENGTH`
    letters may be read as, with their distance (always 1): ``words`` maps each short function
    word to how many lexical entries use it, and the more used come first, then
    alphabetically. ``()`` for a longer token, one with a digit, or the words "a" and "i".

    >>> short_candidates("t", {"to": 9, "at": 2, "the": 5}), short_candidates("g", {"to": 9, "go": 4})
    ((('to', 1), ('at', 1)), (('go', 1),))
    >>> short_candidates("a", {"an": 1}), short_candidates("7", {"to": 1})
    ((), ())
    """
    if not token or len(token) >= MIN_LENGTH or token in _LETTER_WORDS or any(ch.isdigit() for ch in token):
        return ()
    near = [w for w in words if w != token and edit_distance(token, w, 1) == 1]
    return tuple((w, 1) for w in sorted(near, key=lambda w: (-words[w], w)))


def could_be_initial(tokens: Sequence[str], p: int, covered: Sequence[int]) -> bool:
    """Whether the token at ``p`` could be an initial: one letter next to a token no lexical
    entry covers (the name it would be the initial of: "j smith", "hiroshi t").

    >>> could_be_initial(("to", "j", "smith"), 1, (1, 0, 0)), could_be_initial(("go", "t", "the"), 1, (1, 0, 1))
    (True, False)
    """
    if len(tokens[p]) != 1:
        return False
    return (p > 0 and not covered[p - 1]) or (p + 1 < len(tokens) and not covered[p + 1])


def split_token(token: str, words: Collection[str]) -> tuple[tuple[str, str], ...]:
    """The ways to read ``token`` as two lexicon words ``words`` typed together, each of two
    letters or more, left piece shortest first; ``()`` for a token with a digit.

    >>> split_token("tothe", {"to", "the", "go"}), split_token("alice", {"al", "ice"}), split_token("lab", {"la"})
    ((('to', 'the'),), (('al', 'ice'),), ())
    """
    if any(ch.isdigit() for ch in token):
        return ()
    return tuple((token[:k], token[k:]) for k in range(2, len(token) - 1) if token[:k] in words and token[k:] in words)


#: A lexical match made through corrections: (start, end, entry index, cost, corrections).
CorrectedMatch = tuple[int, int, int, float, tuple[Correction, ...]]


def corrected_matches(
    tokens: Sequence[str],
    covered: Sequence[int],
    index: SpellingIndex,
    lex_index: Mapping[str, Sequence[tuple[tuple[str, ...], int]]],
    *,
    cost_per_edit: float,
    per_token: int,
    alternatives: Mapping[int, Sequence[tuple[str, float]]] | None = None,
) -> list[CorrectedMatch]:
    """The lexical matches that read tokens no entry covers as lexicon words.

    ``covered[p]`` is true for a token some entry matches exactly; only the others are
    corrected. ``lex_index`` maps an entry's first token to ``(entry tokens, entry index)``
    pairs. A match is a single-word entry read through one corrected token, a multi-word
    entry whose tokens are typed exactly or corrected ("conferance room"), or an entry whose
    first word was typed as two tokens ("ham burger") with any further words typed exactly;
    at least one of the two split tokens must be uncovered, so known words are never joined.
    Each correction costs ``cost_per_edit`` per edit (a split is one edit). ``alternatives``,
    when given, replaces the index's candidates: position -> ``(lexicon word, cost)`` pairs
    (the caller's choice of which tokens may be read as what, and at which cost).
    Deterministic: positions left to right, candidates in :meth:`SpellingIndex.candidates`
    order (or the order given).
    """
    ntok = len(tokens)
    if alternatives is None:
        alternatives = {}
        for p in range(ntok):
            if not covered[p]:
                found = index.candidates(tokens[p], per_token)
                if found:
                    alternatives[p] = tuple((w, cost_per_edit * d) for w, d in found)
    out: list[CorrectedMatch] = []
    if alternatives:
        for p in range(ntok):
            firsts = ((tokens[p], 0.0),) + tuple(alternatives.get(p, ()))
            for word, cost in firsts:
                for etoks, idx in lex_index.get(word, ()):
                    length = len(etoks)
                    if p + length > ntok or (length == 1 and not cost):
                        continue
                    fixes = [(p, word, cost)] if cost else []
                    for k in range(1, length):
                        typed, wanted = tokens[p + k], etoks[k]
                        if typed == wanted:
                            continue
                        c = next((c for w, c in alternatives.get(p + k, ()) if w == wanted), 0.0)
                        if not c:
                            break
                        fixes.append((p + k, wanted, c))
                    else:
                        if fixes:
                            corr = tuple(Correction(q, q + 1, tokens[q], w, c) for q, w, c in fixes)
                            out.append((p, p + length, idx, sum(x.cost for x in corr), corr))
    for p in range(ntok - 1):
        if covered[p] and covered[p + 1]:
            continue
        joined = index.split(tokens[p], tokens[p + 1])
        if joined is None:
            continue
        for etoks, idx in lex_index.get(joined, ()):
            length = len(etoks)
            if tuple(tokens[p + 2:p + 1 + length]) == etoks[1:]:
                fix = Correction(p, p + 2, f"{tokens[p]} {tokens[p + 1]}", joined, cost_per_edit)
                out.append((p, p + 1 + length, idx, fix.cost, (fix,)))
    return out
