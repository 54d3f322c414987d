"""The one reader of answers to the name prompt ("It seems I do not know the person... Please write their name").

:func:`read_name_answer` turns what the person wrote into a :class:`NameAnswer`:

* ``"name"``: the new name, as typed ("his name is Yusuf" -> ``Yusuf``). The grammar reads the
  answer: its answer frames ("her name is X", "it's called X", "call him X", "just X", "X
  please", "X, I think": the ``answers`` block of ``grammars/default/lexicon.ccg``) leave a
  reading that waits for an entity, and the span it could not read — unknown words, one run —
  is the name. An answer no frame reads is read by :func:`extract_name` (the start and end
  words of ``agent.yaml``'s ``name_fillers`` / ``name_trailers`` stripped, the unknown run kept,
  "Priya, with a y" read in its comma parts);
* ``"alias"``: a sentence about a thing the grammar knows ("joe means coffee", "it's a kind of
  coffee", "the boss is alice"): not a new name but, maybe, another word for it. ``words`` is
  the new word when the answer says it ("joe"), empty when the answer only says "it"
  (the dialog's unknown word is meant), ``target`` the known constant (``coffee``);
* ``"dont_know"``: the person cannot give the name ("i don't know", "no idea", "i don't know
  his name", "i don't know how to spell it"), unless another comma part gives it ("i forgot,
  it is hiroshi"), or will not (":data:`DECLINED`": "not telling", "i'd rather not say", "none of
  your business");
* ``"refused"``: what is no name, with the reason from the one list of never-names
  (:func:`kb.names.is_refused_name`, ``grammars/default/not_names.txt``) or from
  :func:`dialog.observe.name_problem`; an answer holding a character no name may hold (a tab or
  a line break inside, a control or format character: :func:`kb.names.character_problem`, the
  KB's own rule) is refused as a whole, before it is read; so is an answer that asks back ("why do
  you want to know", "who's asking?").

A name spelled out letter by letter ("Z-O-E", "z o e", "N.A.T.E.") is read as the word it spells
(``zoe``, ``nate``): :func:`join_spelled`.

The reader knows words and the grammar, not the KB: whether a name is a known entity (of the
asked kind or another) is the agent's to check, with the dialog's models.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeGuard

from ccgparse import tokenize
from ccgparse.logic import Application, Constant, Lambda, Variable
from dialog.observe import name_problem, opens_with_decline, opens_with_dont_know, opens_with_question, utterance_act
from kb.names import character_problem, is_refused_name, is_stray_word, stands_for_nothing

__all__ = [
    "ALIAS_PREDICATE",
    "DECLINED",
    "NameAnswer",
    "TITLES",
    "display_name",
    "extract_name",
    "join_spelled",
    "read_name_answer",
    "written",
]

#: The predicate of the lexicon's alias frames: ``(alias:<th,<th,t>> new known)``.
ALIAS_PREDICATE = "alias"

#: The reason of a ``"dont_know"`` answer that will not give the name ("not telling", "i'd rather
#: not say"): the dialog goes on without it at once.
DECLINED = "you would rather not say the name"

#: Titles said before a person's name ("dr okonkwo", "mrs lee"): the lexicon reads them as the
#: person, and a word after one is said where a person goes.
TITLES = frozenset({"dr", "doctor", "mr", "mister", "mrs", "ms", "miss", "prof", "professor"})

#: The readings of an answer the reader looks at, best first.
_READINGS = 5

NameAnswerKind = Literal["name", "alias", "dont_know", "refused"]


@dataclass(frozen=True, slots=True)
class NameAnswer:
    """What an answer at the name prompt says (see the module docstring).

    Attributes:
        kind: ``"name"``, ``"alias"``, ``"dont_know"`` or ``"refused"``.
        surface: the name or the alias word as the person typed it ("Yusuf", "joe"); ``""`` when
            there is none (an alias of "it": the word the dialog did not know).
        words: the parser tokens of ``surface``.
        target: for an alias, the known constant the answer names (``"coffee"``).
        reason: for a refusal, why (a sentence ending "not a name" or the like).
        how: how the answer was read: ``"frame"`` (a grammar frame), ``"stripped"``
            (:func:`extract_name`), ``"alias"`` or ``""``.
    """

    kind: NameAnswerKind
    surface: str = ""
    words: tuple[str, ...] = ()
    target: str = ""
    reason: str = ""
    how: str = ""


# --------------------------------------------------------------------------- spelled names

#: Single letters standing alone, each apart from the next by spaces, hyphens or dots: two or more
#: with a hyphen or a dot between them ("Z-O-E", "N.A.T.E.", "e-d"), three or more with spaces only
#: ("z o e"; "with a y" says how a name is spelled, it is no name). Never the "a" of "a coffee", nor
#: the "J" of "Mary J Blige".
_SPELLED = re.compile(r"(?<![\w'’-])[^\W\d_](?:(?:\s*[.-]\s*|\s+)[^\W\d_])+\.?(?![\w'’-])")


def _spelled(match: re.Match[str]) -> str:
    run = match.group(0)
    letters = [ch for ch in run if ch.isalpha()]
    if len(letters) < 3 and not any(ch in ".-" for ch in run.rstrip(".")):
        return run
    return "".join(letters).lower()


#: Where an answer at the name prompt takes itself back or spells what it said: the name is what
#: follows the last of these ("her name is Naet, sorry, Nate", "it is spelled N-A-T-E").
_TAKEN_BACK = re.compile(
    r"(?:\bsorry\b|\bi mean\b|\bi meant\b|\bno wait\b|\bactually\b|\b(?:it is |it's |it s |that is |that's |that s )?"
    r"(?:spelled|spelt)(?: as| like)?\b)[\s,:;.!-]*", re.IGNORECASE)


def _last_said(text: str) -> str:
    """``text`` from after its last self-correction or "spelled" (:data:`_TAKEN_BACK`), when something
    follows it; else ``text``.

    >>> _last_said("her name is Naet, sorry, Nate"), _last_said("it is spelled nate"), _last_said("Nate")
    ('Nate', 'nate', 'Nate')
    >>> _last_said("nate, sorry")
    'nate, sorry'
    """
    matches = list(_TAKEN_BACK.finditer(text))
    if not matches:
        return text
    rest = text[matches[-1].end():].strip()
    return rest if any(ch.isalpha() for ch in rest) else text


def join_spelled(text: str) -> str:
    """``text`` with each name spelled out letter by letter written as the word it spells, in lower
    case (spelling says no case).

    >>> join_spelled("Z-O-E"), join_spelled("her name is n a t e"), join_spelled("N.A.T.E."), join_spelled("a coffee")
    ('zoe', 'her name is nate', 'nate', 'a coffee')
    >>> join_spelled("Priya, with a y"), join_spelled("Mary J Blige"), join_spelled("E-D")
    ('Priya, with a y', 'Mary J Blige', 'ed')
    """
    return _SPELLED.sub(_spelled, text)


# --------------------------------------------------------------------------- how a name is shown

_LETTER_RUN = re.compile(r"[^\W\d_]+")


def display_name(surface: str, kind: str = "recipient") -> str:
    """``surface`` as the robot writes it: a person's name typed all in lower case or all in capitals
    in the usual capitalisation (each run of letters capitalised, so "o'brien" is "O'Brien"), an
    item's name typed all in capitals in lower case; a deliberate mixed case ("McKay", "DeShawn") and
    any item typed otherwise are kept as typed. A person's all-capitals word of one or two letters
    ("JJ") may be initials, an item's of up to three ("BLT") an acronym: kept.

    >>> display_name("nate"), display_name("NATE"), display_name("McKay"), display_name("o'brien")
    ('Nate', 'Nate', 'McKay', "O'Brien")
    >>> display_name("mary JANE"), display_name("JJ"), display_name("LATTE", "item"), display_name("BLT", "item")
    ('Mary Jane', 'JJ', 'latte', 'BLT')
    """

    def usual(word: str) -> str:
        return _LETTER_RUN.sub(lambda m: m.group(0)[:1].upper() + m.group(0)[1:].lower(), word)

    def shouted(word: str) -> bool:
        letters = [ch for ch in word if ch.isalpha()]
        return len(letters) > (2 if kind == "recipient" else 3) and word == word.upper() and word != word.lower()

    words = surface.split()
    if kind != "recipient":
        return " ".join(w.lower() if shouted(w) else w for w in words) if words else surface
    out = [usual(w) if w == w.lower() or shouted(w) else w for w in words]
    return " ".join(out) if out else surface


# --------------------------------------------------------------------------- the fallback: stripped words

_ALLOWED_NAME = re.compile(r"^[\w\s.,!?'’-]*$", re.UNICODE)
_TEXT_WORD = re.compile(r"[^\s.,!?]+")


def _never_in_a_name(word: str) -> bool:
    """A word that never ends a name (a yes or no, a filler, a joining word: the one list of never-names)."""
    return is_refused_name(word) is not None or is_stray_word(word)


def _after_word(text: str, word: str) -> str:
    """What follows the last occurrence of ``word`` in ``text`` (case-insensitive)."""
    at = text.lower().rfind(word.lower())
    return text[at + len(word):] if at >= 0 else ""


def extract_name(
    text: str,
    fillers: tuple[str, ...],
    trailers: tuple[str, ...],
    max_words: int,
    known_words: frozenset[str] | None = None,
    *,
    known_ending: bool = False,
) -> tuple[str, tuple[str, ...]] | None:
    """The name in an answer such as "his name is Nate." -> ``("Nate", ("nate",))``, else ``None``.

    Returns the surface form (the user's spelling, fillers and end punctuation stripped) and
    its parser tokens. With ``known_words`` (the grammar's words), an answer of several words
    whose unknown words form one run keeps just that run ("it is for Nate", "bring coffee to
    Nate" -> "Nate"); with ``known_ending`` (an item's name) the run goes on over known words to the
    end of the answer ("a flat white"), but not across punctuation, over a never-name (a yes, no,
    filler or a word that joins a sentence: "latte for alice"). ``None`` when nothing is left, the name
    has more than ``max_words`` words, has no letter, or contains characters other than letters,
    digits, spaces and ``. , ! ? ' -`` (so ASP or lexicon syntax is never taken as a name).
    """
    text = unicodedata.normalize("NFKC", text or "").strip()
    if not text or len(text) > 200 or not _ALLOWED_NAME.match(text) or "_" in text:
        return None
    words = _TEXT_WORD.findall(text)
    lowered = [w.lower() for w in words]
    changed = True
    while changed and lowered:
        changed = False
        for filler in sorted(fillers, key=lambda f: -len(f.split())):
            parts = filler.split()
            if parts and lowered[: len(parts)] == parts:
                words, lowered = words[len(parts) :], lowered[len(parts) :]
                changed = True
                break
        for trailer in sorted(trailers, key=lambda f: -len(f.split())):
            parts = trailer.split()
            if parts and lowered[-len(parts) :] == parts:
                words, lowered = words[: -len(parts)], lowered[: -len(parts)]
                changed = True
                break
    words = [w.strip("'’-") for w in words]
    words = [w for w in words if w]
    if known_words is not None and len(words) > 1:
        # a word is part of a name when the grammar does not know it and it is no never-name
        # ("my friend yusuf": "friend" says who he is)
        unknown = [not all(t in known_words for t in tokenize(w)) and not _never_in_a_name(w) for w in words]
        starts = [i for i, u in enumerate(unknown) if u and (i == 0 or not unknown[i - 1])]
        if len(starts) == 1:
            end = starts[0]
            while end < len(words) and unknown[end]:
                end += 1
            # a name may end in a word the grammar knows ("a flat white", "iced green tea"): the run
            # goes on to the end of the answer over such words, unless one never is part of a name
            # ("latte for alice", "priya from the lab")
            rest = [w.lower() for w in words[end:]]
            if (known_ending and rest and len(words) - starts[0] <= max_words
                    and not any(_never_in_a_name(w) for w in rest)
                    and not re.search(r"[,.;:!?]", _after_word(text, words[end - 1]).rstrip(" .!?"))):
                end = len(words)
            words = words[starts[0] : end]
    if not words or len(words) > max_words or not any(ch.isalpha() for w in words for ch in w):
        return _after_comma(text, fillers, trailers, max_words, known_words, known_ending)
    surface = " ".join(words)
    tokens = tokenize(surface)
    if not tokens or len(tokens) > max_words:
        return _after_comma(text, fillers, trailers, max_words, known_words, known_ending)
    return surface, tokens


def _after_comma(
    text: str, fillers: tuple[str, ...], trailers: tuple[str, ...], max_words: int, known_words: frozenset[str] | None,
    known_ending: bool = False,
) -> tuple[str, tuple[str, ...]] | None:
    """The name in the first or the last comma-separated part of an answer that has no name as a
    whole, the shorter part first ("Priya, with a y"; "i don't know how you spell it, croissant"),
    else ``None``; a part of one letter is no name ("with a y")."""
    if "," not in text:
        return None
    head, tail = text.split(",", 1)[0], text.rsplit(",", 1)[1]
    for part in sorted((head, tail), key=lambda t: len(t.split())):
        found = extract_name(part, fillers, trailers, max_words, known_words, known_ending=known_ending)
        if found is not None and sum(ch.isalpha() for ch in found[0]) >= 2:
            return found
    return None


# --------------------------------------------------------------------------- the grammar's frames


def _surface(text: str, tokens: Sequence[str], start: int, end: int) -> str | None:
    """The words of ``text`` (as typed) that the tokens ``start:end`` came from; ``None`` when a word
    of the text holds tokens both inside and outside the span ("i'd" split in the middle)."""
    words: list[str] = []
    at = 0
    for word in _TEXT_WORD.findall(text):
        parts = tokenize(word)
        lo, hi = at, at + len(parts)
        at = hi
        if not parts or hi <= start or lo >= end:
            continue
        if lo < start or hi > end:
            return None
        words.append(word.strip("'’-"))
    if at != len(tokens):
        return None  # the text's words do not give the parser's tokens: no safe surface
    surface = " ".join(w for w in words if w)
    return surface or None


def _run(positions: Sequence[int]) -> tuple[int, int] | None:
    """``(start, end)`` of ``positions`` when they are one contiguous run, else ``None``."""
    if not positions:
        return None
    ordered = sorted(positions)
    if ordered[-1] - ordered[0] + 1 != len(ordered):
        return None
    return ordered[0], ordered[-1] + 1


def _is_frame(term: Any) -> bool:
    """``(lambda $0:T $0)``: a frame that waits for the entity it names."""
    return isinstance(term, Lambda) and isinstance(term.body, Variable) and term.body == term.var


#: The semantic types of the things a word may stand for: people, items, rooms (never a yes or no,
#: a task, or a word that leaves its thing open).
_ENTITY_TYPES = frozenset({"pe", "it", "ro"})


def _is_entity(term: Any) -> TypeGuard[Constant]:
    """A constant of a person, an item or a room (``coffee:it``)."""
    return isinstance(term, Constant) and getattr(term.type, "name", None) in _ENTITY_TYPES


def _alias(term: Any) -> tuple[bool, str] | None:
    """``(waits for the new word, known constant)`` of an alias reading: ``(alias new known)``, or
    ``(lambda $0 (alias $0 known))``; ``(lambda $0:rf known)`` ("joe is coffee": the sentence
    waits for its subject). ``None`` for any other reading."""
    waits = False
    if isinstance(term, Lambda):
        waits, body = True, term.body
        if _is_entity(body):  # "joe is coffee", "the boss is alice" (never "Hiroshi, yes")
            return True, body.name
        if isinstance(body, Constant):
            return None
        term = body
    if not (isinstance(term, Application) and isinstance(term.function, Constant)
            and term.function.name == ALIAS_PREDICATE and len(term.args) == 2):
        return None
    new, known = term.args
    if not _is_entity(known):
        return None
    if waits and not isinstance(new, Variable):
        return None
    return waits, known.name


def _read_by_grammar(text: str, result: Any, max_words: int) -> NameAnswer | None:
    """The answer read through the grammar's frames: an alias sentence or a frame around a name."""
    tokens = tuple(getattr(result, "tokens", ()) or ())
    unknown = set(getattr(result, "unknown_words", ()) or ())
    for reading in tuple(getattr(result, "readings", ()) or ())[:_READINGS]:
        skipped = tuple(getattr(reading, "skipped", ()) or ())
        if getattr(reading, "corrections", ()):
            continue  # a name is never read through a typo correction
        term = reading.semantics
        alias = _alias(term)
        if alias is not None:
            waits, known = alias
            if not waits:
                if skipped:
                    continue
                return NameAnswer("alias", target=known, how="alias")
            # the new word is the skipped run before the rest ("joe means coffee"; "the boss is
            # alice": "the" is no part of it)
            span = _run(skipped)
            if span is None or span[0] != 0:
                continue
            named = [tokens[i] for i in range(*span) if not stands_for_nothing(tokens[i])]
            if not named or not all(w in unknown for w in named) or len(named) > max_words:
                continue
            start = span[0] + next(i for i, w in enumerate(tokens[span[0]:span[1]]) if not stands_for_nothing(w))
            surface = _surface(text, tokens, start, span[1])
            if surface is None:
                continue
            return NameAnswer("alias", surface, tuple(tokenize(surface)), target=known, how="alias")
        if _is_frame(term):
            span = _run(skipped)
            if span is None or span[1] - span[0] > max_words:
                continue
            run = tokens[span[0]:span[1]]
            if not all(w in unknown and not _never_in_a_name(w) for w in run):
                continue
            surface = _surface(text, tokens, *span)
            if surface is None:
                continue
            return NameAnswer("name", surface, tuple(tokenize(surface)), how="frame")
    return None


# --------------------------------------------------------------------------- the reader


def read_name_answer(
    text: str,
    grammar: Any = None,
    *,
    kind: str = "recipient",
    fillers: tuple[str, ...] = (),
    trailers: tuple[str, ...] = (),
    max_words: int = 3,
) -> NameAnswer:
    """Read an answer to the name prompt for an entity of ``kind`` ("recipient" or "item").

    Args:
        text: what the person wrote.
        grammar: the workspace's grammar (``parse(text, n=...)`` and ``words()``); ``None`` reads
            by stripped words alone.
        kind: the kind of entity asked for; an item's name may end in words the grammar knows
            ("a flat white").
        fillers, trailers: the words stripped from the start and the end of an answer no frame
            of the grammar reads (``agent.yaml``).
        max_words: the longest name, in words.

    Returns:
        a :class:`NameAnswer`; never raises for odd input (a parser failure reads by stripped words).

    >>> read_name_answer("i don't know his name").kind
    'dont_know'
    >>> read_name_answer("Priya, I think", fillers=(), trailers=("i think",)).surface
    'Priya'
    """
    text = unicodedata.normalize("NFKC", text if isinstance(text, str) else "")
    odd = character_problem(text)
    if odd is not None:
        return NameAnswer("refused", reason=odd)
    text = _last_said(join_spelled(text))
    tokens = tokenize(text)
    if utterance_act(text) == "no_information":
        return NameAnswer("dont_know", reason="you do not know the name")
    if opens_with_decline(tokens):
        return NameAnswer("dont_know", reason=DECLINED)
    if opens_with_question(tokens) and tokens[1:2] != ("about",):
        # "why do you want to know", "who is asking?": asked back, no name ("how about nate" is one)
        return NameAnswer("refused", reason=f"{text.strip()!r} is a question; I need the name to know whom you mean")
    whole = name_problem(tokens) if tokens else "there is no name in it"
    if whole is not None:
        if whole == "you do not know the name":
            return NameAnswer("dont_know", reason=whole)
        return NameAnswer("refused", reason=whole)
    line = text
    if opens_with_dont_know(tokens):
        # "i don't know how to spell it": no name in it ("spell" is no person), unless another part
        # of the answer gives one ("i don't know how you spell it, croissant")
        others = [part for part in text.split(",") if not opens_with_dont_know(tokenize(part))
                  and name_problem(tokenize(part)) is None]
        if not others:
            return NameAnswer("dont_know", reason="you do not know the name")
        line = ", ".join(others)  # "i forgot, it is hiroshi": the name is in the other part
    vocabulary: frozenset[str] | None = None
    result = None
    if grammar is not None:
        try:
            vocabulary = frozenset(grammar.words())
            result = grammar.parse(line, n=_READINGS)
        except Exception:  # an answer the parser cannot take is read by its words
            result = None
    if result is not None:
        read = _read_by_grammar(line, result, max_words)
        if read is not None and read.kind == "alias":
            return read
        if read is not None:
            # an item's name may go on over words the grammar knows ("it's called a flat white":
            # the frame leaves "flat"; the stripped reading keeps "flat white")
            if kind == "item":
                longer = extract_name(line, fillers, trailers, max_words, vocabulary, known_ending=True)
                if longer is not None and set(read.words) < set(longer[1]):
                    return NameAnswer("name", longer[0], tuple(longer[1]), how="stripped")
            return read
    found = extract_name(line, fillers, trailers, max_words, vocabulary, known_ending=kind == "item")
    if found is None:
        # "the": nothing is left once fillers are stripped; say why the words are no name
        problem = name_problem(tokens, vocabulary) if tokens else None
        return NameAnswer("refused", reason=problem or f"I found no name of at most {max_words} words, in letters")
    surface, words = found
    if all(is_stray_word(w) for w in words):
        return NameAnswer("refused", reason=is_refused_name(surface) or f"{surface!r} is no name")
    return NameAnswer("name", surface, tuple(words), how="stripped")


def written(name: str) -> str:
    """``name`` as the robot reads a spelling back: its letters in capitals, joined by hyphens.

    >>> written("nate"), written("Mary Ann")
    ('N-A-T-E', 'M-A-R-Y A-N-N')
    """
    return " ".join("-".join(c.upper() for c in word) for word in name.split())
