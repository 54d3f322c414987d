"""Reading misspelled and split words as words of the lexicon.

People type "coffe", "sandwhich", "alcie", "teh" and "ham burger". A token that no lexical
entry covers may be read as a word of the lexicon that is close to it, and two adjacent
tokens whose concatenation is a lexicon word may be read as that word. Each such reading is
a :class:`Correction`; the parser adds it to the chart as one more lexical edge with a cost
(it never replaces the typed word), so readings with and without it compete by score.

Closeness is the Damerau-Levenshtein distance in its optimal-string-alignment form (an
insertion, deletion, substitution or transposition of two adjacent letters each counts 1):
distance 1 for a typed word of 3 to 5 characters, up to 2 from 6 characters on
(:func:`max_distance`). Shorter tokens and tokens with a digit are never corrected. A
four-letter name such as "nate" is thus never read as "dave" (distance 2).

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
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = [
    "Correction",
    "LONG_WORD",
    "MIN_LENGTH",
    "SpellingIndex",
    "corrected_matches",
    "edit_distance",
    "max_distance",
]

#: Tokens (and lexicon words) shorter than this are never corrected (nor offered).
MIN_LENGTH = 3
#: From this length on a typed word may be corrected at distance 2 (below it, distance 1 only).
LONG_WORD = 6
# the deepest deletion neighbourhood the index stores (the largest distance ever allowed)
_DEPTH = 2
# the per-token candidate cache is dropped when it grows past this (a long-running parser)
_CACHE_LIMIT = 50_000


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
) -> list[CorrectedMatch]:
    """The lexical matches that read tokens no entry covers as lexicon words.

    ``covered[p]`` is true for a token some entry matches exactly; only the others are
    corrected. ``lex_index`` maps an entry's first token to ``(entry tokens, entry index)``
    pairs. A match is a single-word entry read through one corrected token, a multi-word
    entry whose tokens are typed exactly or corrected ("conferance room"), or an entry whose
    first word was typed as two tokens ("ham burger") with any further words typed exactly;
    at least one of the two split tokens must be uncovered, so known words are never joined.
    Each correction costs ``cost_per_edit`` per edit (a split is one edit). Deterministic:
    positions left to right, candidates in :meth:`SpellingIndex.candidates` order.
    """
    ntok = len(tokens)
    alternatives: dict[int, tuple[tuple[str, int], ...]] = {}
    for p in range(ntok):
        if not covered[p]:
            found = index.candidates(tokens[p], per_token)
            if found:
                alternatives[p] = found
    out: list[CorrectedMatch] = []
    if alternatives:
        for p in range(ntok):
            firsts = ((tokens[p], 0),) + alternatives.get(p, ())
            for word, distance in firsts:
                for etoks, idx in lex_index.get(word, ()):
                    length = len(etoks)
                    if p + length > ntok or (length == 1 and distance == 0):
                        continue
                    fixes = [(p, word, distance)] if distance else []
                    for k in range(1, length):
                        typed, wanted = tokens[p + k], etoks[k]
                        if typed == wanted:
                            continue
                        d = next((d for w, d in alternatives.get(p + k, ()) if w == wanted), 0)
                        if not d:
                            break
                        fixes.append((p + k, wanted, d))
                    else:
                        if fixes:
                            corr = tuple(Correction(q, q + 1, tokens[q], w, cost_per_edit * d) for q, w, d in fixes)
                            out.append((p, p + length, idx, sum(c.cost for c in corr), corr))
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
