"""Safe ASP identifiers and strings made from any text a person may give as a name.

A surface name becomes an entity in two steps. :func:`normalize_surface` turns
the text into the stored surface form (NFKC, white space collapsed to single
spaces) or refuses it; :func:`make_identifier` turns that into an ASP constant
of the form ``[a-z][a-z0-9_]*`` that no other entity uses. Nothing of the text
reaches the program except through these two functions, so no name can add,
remove or change a fact or rule: the identifier has no punctuation at all, and
the surface form is a quoted string with ``\\`` and ``"`` escaped.

Rules, in order:

* NFKC normalisation (``ｆｕｌｌ`` becomes ``full``, ``ﬁ`` becomes ``fi``);
* white space at either end (a line's own newline, a tab) is dropped; every run of spaces
  inside (no-break and other space separators too) becomes one space;
* refused (:class:`~kb.errors.UnsafeNameError`, :func:`character_problem`): the empty name,
  a name longer than :data:`MAX_NAME_LENGTH` characters, a name holding control characters
  inside — a tab or a line break too: a name is one line of data, and a tab inside is a paste
  of two fields, never a space the person typed ("Zo\te" is not "Zo e") —, format (zero-width,
  bidirectional overrides), line-separator, surrogate, private-use or unassigned characters,
  and a name with no letter or digit at all;
* identifier: ASCII letters and digits lower-cased, accented letters reduced to
  their base letter (``é`` → ``e``; ``ß`` → ``ss``), other letters and digits
  written as ``u`` + their code point (``王`` → ``u738b``, Cyrillic ``а`` →
  ``u0430``, so a look-alike never turns into the name it imitates), anything
  else a separator ``_``; runs of ``_`` collapsed, cut to
  :data:`MAX_SLUG_LENGTH`; an identifier starting with a digit gets the kind as
  prefix (``7up`` → ``item_7up``);
* collisions (with another entity or a reserved word such as ``none``) are
  resolved deterministically by the first free suffix ``_2``, ``_3``, …

A name is also *checked for meaning* before it is kept (:func:`is_refused_name`): the words
people say at a name prompt instead of a name — a yes or no, a filler ("um"), a refusal
("i don't know"), a greeting or farewell, a word of the request itself ("to", "the",
"bring", "please"), a lone letter or the end of a contraction (the "d" of "i'd") — are
refused with the reason. The list is the shipped data file ``grammars/default/not_names.txt``,
the one list of never-names: the dialog's name prompt, the reading of unknown words and the KB
all ask :func:`is_refused_name` (each may word the refusal its own way with ``message``), and
:func:`is_stray_word` tells the pieces a tokenizer leaves of a contraction.

Two names are *the same name* when their :func:`name_key` is: case, punctuation, white space,
compatibility forms (NFKC) and the common look-alikes of Latin letters (Cyrillic ``А``, Greek ``Ο``)
do not tell names apart, so "Alice.", "(Bob)", " bob " and "ВОВ" (Cyrillic) are names the KB
already has. Accents do (``Zoë`` and ``Zoe`` may be two people), as do the words of a name.

A *role phrase* ("lab supervisor", "PR director") is stricter, since it becomes
words of the lexicon: :func:`normalize_role_phrase` accepts only letters, single
spaces between words and hyphens inside a word ("co-pilot"), at most
:data:`MAX_ROLE_WORDS` words of :data:`MAX_ROLE_LENGTH` characters in all.
"""

from __future__ import annotations

import functools
import re
import unicodedata
from collections.abc import Callable, Collection

import grammars
from kb.errors import UnsafeNameError

__all__ = [
    "CONTRACTION_REASON",
    "DESCRIPTION_REASON",
    "IDENTIFIER_PATTERN",
    "MAX_NAME_LENGTH",
    "MAX_ROLE_LENGTH",
    "MAX_ROLE_WORDS",
    "MAX_SLUG_LENGTH",
    "NOT_NAMES_FILE",
    "REFUSAL_MESSAGE",
    "RESERVED",
    "character_problem",
    "is_identifier",
    "is_refused_name",
    "is_stray_word",
    "looks_alike",
    "make_identifier",
    "mixes_scripts",
    "name_key",
    "normalize_role_phrase",
    "normalize_surface",
    "not_names",
    "quote_string",
    "slug",
    "stands_for_nothing",
    "unquote_string",
]

#: Longest surface name accepted, in characters after normalisation.
MAX_NAME_LENGTH = 100
#: Longest identifier stem before a collision suffix.
MAX_SLUG_LENGTH = 40
#: An identifier the knowledge base writes: a lower-case letter, then lower-case letters, digits and ``_``.
IDENTIFIER_PATTERN = re.compile(r"[a-z][a-z0-9_]*\Z")
#: Longest role phrase accepted, in characters after normalisation, and in words.
MAX_ROLE_LENGTH = 60
MAX_ROLE_WORDS = 5
#: Constants that can never name an entity: clingo's keyword ``not`` and the no-item marker ``none``.
RESERVED: frozenset[str] = frozenset({"not", "none"})

#: The shipped data file of words and phrases that are never names (see :func:`is_refused_name`).
NOT_NAMES_FILE = "not_names.txt"
#: The reason of the group of :data:`NOT_NAMES_FILE` that lists what a tokenizer leaves of a
#: contraction ("i'd" is read "i d"): :func:`is_stray_word` reads that group.
CONTRACTION_REASON = "the end of a contraction"
#: The reason of the group of :data:`NOT_NAMES_FILE` of words that say who a person is ("my friend",
#: "the new intern"): never a name, but a person the robot may not know.
DESCRIPTION_REASON = "a description of a person"
#: How :func:`is_refused_name` words a refusal by default: ``{text}`` is what was said, quoted,
#: and ``{reason}`` the reason of its group in :data:`NOT_NAMES_FILE`.
REFUSAL_MESSAGE = "{text} is {reason}, not a name"
# The group of the words that only join a request; a phrase of several never-names is refused with
# the reason of its first word of another group.
_JOINING_REASON = "a word I use in requests to join their parts"

_WHITESPACE = re.compile(r"\s+")
_SPACES = re.compile(r"[^\S\t\n\r\x0b\x0c\x1c-\x1f\x85\u2028\u2029]+")
_UNDERSCORES = re.compile(r"_+")
_REFUSED_CATEGORIES = {"Cc": "control", "Cf": "format", "Cs": "surrogate", "Co": "private-use", "Cn": "unassigned",
                       "Zl": "line-separator", "Zp": "paragraph-separator"}
#: What the control characters people meet are called, in a refusal.
_CONTROL_NAMES = {"\t": "a tab", "\n": "a line break", "\r": "a carriage return", "\x0b": "a vertical tab",
                  "\x0c": "a form feed", "\x1b": "an escape", "\x7f": "a delete", "\x00": "a NUL"}
# Letters NFKD does not decompose to ASCII but that have a customary ASCII spelling.
_SPECIAL = {"ß": "ss", "æ": "ae", "œ": "oe", "ø": "o", "ł": "l", "đ": "d", "ð": "d", "þ": "th", "ı": "i", "ħ": "h"}


def character_problem(text: str) -> str | None:
    """Why ``text`` (NFKC, its ends trimmed of white space) holds a character no name may hold, or
    ``None``: a control character inside (a tab and a line break too), a format, line-separator,
    surrogate, private-use or unassigned one. The one rule of the KB and the dialog's name prompt.

    >>> character_problem("Zoe\\n"), character_problem("Zo\\te")
    (None, 'the name holds a tab (the control character U+0009), which cannot be part of a name')
    """
    for char in unicodedata.normalize("NFKC", text).strip():
        category = unicodedata.category(char)
        if category in _REFUSED_CATEGORIES:
            what = f"the {_REFUSED_CATEGORIES[category]} character U+{ord(char):04X}"
            if char in _CONTROL_NAMES:
                what = f"{_CONTROL_NAMES[char]} ({what})"
            return f"the name holds {what}, which cannot be part of a name"
    return None


def normalize_surface(text: str) -> str:
    """Return the stored surface form of ``text`` or raise :class:`~kb.errors.UnsafeNameError`.

    >>> normalize_surface("  Nate\\u00a0 Smith\\n")
    'Nate Smith'
    """
    if not isinstance(text, str):
        raise UnsafeNameError(f"a name must be text, not {type(text).__name__}")
    surface = _SPACES.sub(" ", unicodedata.normalize("NFKC", text).strip())
    if not surface:
        raise UnsafeNameError("the name is empty")
    if len(surface) > MAX_NAME_LENGTH:
        raise UnsafeNameError(f"the name has {len(surface)} characters; at most {MAX_NAME_LENGTH} are allowed")
    problem = character_problem(surface)
    if problem is not None:
        raise UnsafeNameError(problem)
    if not any(char.isalnum() for char in surface):
        raise UnsafeNameError(f"the name {surface!r} has no letter or digit")
    return surface


_APOSTROPHES = str.maketrans("", "", "'\u2019\u2018\u02bc`\u00b4")
_EDGE_PUNCTUATION = re.compile(r"^[\W_]+|[\W_]+$")


def _phrase_key(text: str) -> str:
    """The form phrases are compared in: NFKC, case-folded, apostrophes dropped, punctuation at the ends cut."""
    folded = unicodedata.normalize("NFKC", text).casefold().translate(_APOSTROPHES)
    words = [_EDGE_PUNCTUATION.sub("", word) for word in _WHITESPACE.split(folded)]
    return " ".join(word for word in words if word)


_GROUP = re.compile(r"\[([^\]]+)\]\s*(?:except\s+(.+))?\Z")


@functools.lru_cache(maxsize=1)
def not_names() -> dict[str, tuple[str, frozenset[str]]]:
    """``{phrase: (reason, kinds it may still name)}`` of the words that are never names, from :data:`NOT_NAMES_FILE`.

    The phrases are in the compared form (lower case, no apostrophes): ``"i dont know"``.

    Raises:
        UnsafeNameError: a line of the file that is neither a phrase nor a ``[reason]`` line.
    """
    text = grammars.domain_file(NOT_NAMES_FILE)
    found: dict[str, tuple[str, frozenset[str]]] = {}
    group: tuple[str, frozenset[str]] | None = None
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("["):
            match = _GROUP.match(line)
            if match is None:
                raise UnsafeNameError(f"{NOT_NAMES_FILE}:{number}:1: expected `[reason]` or `[reason] except KIND ...`")
            group = (match.group(1).strip(), frozenset((match.group(2) or "").split()))
            continue
        if group is None:
            raise UnsafeNameError(f"{NOT_NAMES_FILE}:{number}:1: a phrase before the first [reason] line")
        found.setdefault(_phrase_key(line), group)
    return found


def is_refused_name(text: str, kind: str | None = None, *, message: str = REFUSAL_MESSAGE) -> str | None:
    """Why ``text`` is not a name (a yes or no, a filler, a refusal, a greeting, a word of the request,
    a lone letter); ``None`` if it may be one.

    The whole phrase is looked up in :func:`not_names` ignoring case, apostrophes and punctuation
    at the ends of words; a phrase made only of one-word entries ("yes please", "to the") is
    refused too, and so is a single letter ("d", what "i'd" leaves). ``kind`` is the kind of entity
    the name is for: the words of a request ("bring", "fetch") may name a ``task``; without a kind
    every entry counts. ``message`` words the refusal (see :data:`REFUSAL_MESSAGE`: ``{text}`` and
    ``{reason}``), so every caller uses this one list however it says no. Only the meaning is
    checked here: :func:`normalize_surface` checks the characters.

    >>> is_refused_name("I dont know.")
    "'I dont know.' is a refusal to answer, not a name"
    >>> is_refused_name("d", message="{reason}"), is_refused_name("J", message="{reason}")
    ('the end of a contraction', 'a single letter')
    >>> is_refused_name("Nate") is None, is_refused_name("Fetch", "task") is None
    (True, True)
    """
    if not isinstance(text, str):
        return None
    key = _phrase_key(text)
    if not key:
        return None
    shown = repr(_WHITESPACE.sub(" ", text).strip())
    table = not_names()
    if len(key) == 1 and key.isalpha() and key not in table:
        # what a contraction leaves ("i'd" is read "i d") or an initial on its own: never a whole name
        return message.format(text=shown, reason="a single letter")

    def refused(phrase: str) -> str | None:
        entry = table.get(phrase)
        if entry is None or (kind is not None and kind in entry[1]):
            return None
        return entry[0]

    reason = refused(key)
    if reason is None:
        words = key.split(" ")
        reasons = [refused(word) for word in words]
        if len(words) > 1 and all(reasons):
            # the first reason that says more than "a joining word": "the new intern" is a description
            said = [r for r in reasons if r != _JOINING_REASON]
            reason = said[0] if said else reasons[0]
    if reason is None:
        return None
    return message.format(text=shown, reason=reason)


def is_stray_word(word: str) -> bool:
    """Whether ``word`` (one parser token) is what a tokenizer leaves of a contraction or a lone letter
    ("i'd" is read "i d", "we'll" "we ll"): never a name, never evidence of an unknown entity.

    The contraction endings are the group :data:`CONTRACTION_REASON` of :data:`NOT_NAMES_FILE`.

    >>> is_stray_word("d"), is_stray_word("ll"), is_stray_word("re"), is_stray_word("nate")
    (True, True, True, False)
    """
    if not isinstance(word, str):
        return False
    key = _phrase_key(word)
    if not key:
        return False
    if len(key) == 1 and key.isalpha():
        return True
    entry = not_names().get(key)
    return entry is not None and entry[0] == CONTRACTION_REASON


# A word of a role phrase: letters, with single hyphens inside ("co-pilot"); no digits, no "_".
_ROLE_WORD = re.compile(r"[^\W\d_]+(?:-[^\W\d_]+)*\Z")


def normalize_role_phrase(text: str) -> str:
    """Return the stored form of a role phrase or raise :class:`~kb.errors.UnsafeNameError`.

    The phrase is NFKC-normalised and its spaces collapsed, like a name (a tab or a line break
    inside is refused, as in a name: :func:`character_problem`); then every
    word must be letters with at most single inner hyphens. Digits, apostrophes, quotes,
    brackets, dots, ``%``, ``:`` and every other sign are refused, so the phrase can be
    neither ASP nor lexicon syntax (whether a word is a function word of the language is
    for the layer that knows the lexicon to decide).

    >>> normalize_role_phrase("  Lab  Supervisor ")
    'Lab Supervisor'
    >>> normalize_role_phrase("co-pilot")
    'co-pilot'
    """
    phrase = normalize_surface(text)
    if len(phrase) > MAX_ROLE_LENGTH:
        raise UnsafeNameError(f"the role phrase has {len(phrase)} characters; at most {MAX_ROLE_LENGTH} are allowed")
    words = phrase.split(" ")
    if len(words) > MAX_ROLE_WORDS:
        raise UnsafeNameError(f"the role phrase has {len(words)} words; at most {MAX_ROLE_WORDS} are allowed")
    for word in words:
        if not _ROLE_WORD.match(word):
            raise UnsafeNameError(
                f"the role phrase {phrase!r} has the word {word!r}; a role phrase is letters, spaces between "
                "words and hyphens inside a word only"
            )
    return phrase


# Cyrillic and Greek letters that look like a Latin letter in common fonts, upper and lower case.
_CONFUSABLE_PAIRS = (
    "АA ВB ЕE ЅS ІI ЈJ КK МM НH ОO РP СC ТT ХX УY ҮY ԚQ ԜW Һh ӀI "
    "аa еe ѕs іi јj кk оo рp сc уy хx үy ԛq ԝw һh ӏl ԁd ɡg "
    "ΑA ΒB ΕE ΖZ ΗH ΙI ΚK ΜM ΝN ΟO ΡP ΤT ΥY ΧX "
    "αa ιi κk νv οo ρp υu χx ϲc ϳj"
)
_CONFUSABLES = str.maketrans({pair[0]: pair[1] for pair in _CONFUSABLE_PAIRS.split() if len(pair) == 2})
_NOT_WORD = re.compile(r"[\W_]+")


def name_key(text: str) -> str:
    """The form in which two names are the same name: what the KB's duplicate check compares.

    NFKC, the Cyrillic and Greek look-alikes of Latin letters read as those letters, case-folded,
    accents dropped (people type "jose" for José: one person, as the identifiers already say),
    apostrophes dropped ("O'Neil" is "ONeil"), every other run of punctuation and white space one
    space, none at the ends.

    >>> name_key("Alice."), name_key("(Bob)"), name_key(" bob "), name_key("\u0412\u041e\u0412")
    ('alice', 'bob', 'bob', 'bob')
    >>> name_key("Anne-Marie  O'Neil") == name_key("anne marie oneil"), name_key("Zoë") == name_key("Zoe")
    (True, True)
    """
    return _key(text, look_alikes=True)


def _key(text: str, *, look_alikes: bool) -> str:
    """:func:`name_key`, with or without reading the look-alikes of Latin letters as those letters."""
    if not isinstance(text, str):
        return ""
    folded = unicodedata.normalize("NFKC", text)
    folded = folded.translate(_CONFUSABLES).casefold().translate(_CONFUSABLES) if look_alikes else folded.casefold()
    bare = "".join(c for c in unicodedata.normalize("NFKD", folded) if not unicodedata.combining(c))
    return _NOT_WORD.sub(" ", unicodedata.normalize("NFC", bare).translate(_APOSTROPHES)).strip()


def looks_alike(text: str, name: str) -> bool:
    """Whether ``text`` is the name ``name`` only by letters of another script that look like its
    Latin ones ("Воb" with a Cyrillic В and о is Bob's :func:`name_key`, and is not Bob's name);
    accents, case and punctuation make no look-alike ("zoe" is Zoë).

    >>> looks_alike("\u0412\u043eb", "Bob"), looks_alike("zoe", "Zoë"), looks_alike("Bob", "Bob"), looks_alike("Rob", "Bob")
    (True, False, False, False)
    """
    return name_key(text) == name_key(name) and _key(text, look_alikes=False) != _key(name, look_alikes=False)


def mixes_scripts(word: str) -> bool:
    """Whether ``word`` mixes the letters of two scripts ("воb": Cyrillic в and о, Latin b), as a
    look-alike of a name does and no name people write does.

    >>> mixes_scripts("\u0432\u043eb"), mixes_scripts("josé"), mixes_scripts("Борис"), mixes_scripts("o'brien")
    (True, False, False, False)
    """
    return len({unicodedata.name(c, "?").split()[0] for c in word if c.isalpha()}) > 1


def _char_slug(char: str) -> str:
    if char.isascii():
        return char.lower() if char.isalnum() else "_"
    lower = char.lower()
    if lower in _SPECIAL:
        return _SPECIAL[lower]
    base = "".join(c for c in unicodedata.normalize("NFKD", lower) if c.isascii() and c.isalnum())
    if base:
        return base.lower()
    if char.isalnum():
        return f"_u{ord(char):04x}_"
    return "_"


def slug(surface: str, kind: str = "x") -> str:
    """Return the identifier stem of a normalised surface form (no collision handling).

    >>> slug("Mr. O'Neil"), slug("Zoë"), slug("7up", "item")
    ('mr_o_neil', 'zoe', 'item_7up')
    """
    stem = _UNDERSCORES.sub("_", "".join(_char_slug(c) for c in surface)).strip("_")
    if not stem:
        raise UnsafeNameError(f"the name {surface!r} has no letter or digit")
    if not stem[0].isalpha():
        stem = f"{kind}_{stem}"
    return stem[:MAX_SLUG_LENGTH].rstrip("_")


def make_identifier(surface: str, kind: str, taken: Collection[str] | Callable[[str], bool]) -> str:
    """Return a fresh identifier for ``surface``: its :func:`slug`, or the first free ``slug_N`` (N ≥ 2).

    ``taken`` is a collection of used identifiers or a predicate telling whether one is used;
    :data:`RESERVED` words always count as used.

    >>> make_identifier("Nate", "recipient", {"nate"})
    'nate_2'
    """
    is_taken = taken if callable(taken) else taken.__contains__
    stem = slug(surface, kind)
    candidate = stem
    number = 1
    while candidate in RESERVED or is_taken(candidate):
        number += 1
        candidate = f"{stem}_{number}"
    return candidate


def is_identifier(text: str) -> bool:
    """Whether ``text`` is an identifier the knowledge base may write (``[a-z][a-z0-9_]*``, not reserved)."""
    return isinstance(text, str) and bool(IDENTIFIER_PATTERN.match(text)) and text not in RESERVED


def quote_string(text: str) -> str:
    """Quote ``text`` as an ASP string literal, escaping ``\\``, ``"`` and newlines.

    >>> print(quote_string('say "hi" \\\\ bye'))
    "say \\"hi\\" \\\\ bye"
    """
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


_ESCAPE = re.compile(r"\\(.)")


def unquote_string(literal: str) -> str:
    """Invert :func:`quote_string`: ``'"a\\\\"b"'`` → ``'a"b'``."""
    body = literal[1:-1]
    return _ESCAPE.sub(lambda m: "\n" if m.group(1) == "n" else m.group(1), body)


def stands_for_nothing(word: str) -> bool:
    """Whether ``word`` (one parser token) can never stand for a person, an item or a room: what a
    contraction leaves, a lone letter, or a never-name other than a description of a person.

    A description ("the boss", "the new intern") is no name, yet it may be someone the robot does
    not know, or another word for someone it knows ("the boss is alice"); "hiya", "somethin",
    "the" and the "d" of "i'd" never are. The dialog weighs no such word as evidence of an unknown
    entity and never keeps one as a word for a thing.

    >>> stands_for_nothing("d"), stands_for_nothing("hiya"), stands_for_nothing("boss"), stands_for_nothing("joe")
    (True, True, False, False)
    """
    if is_stray_word(word):
        return True
    reason = is_refused_name(word, message="{reason}")
    return reason is not None and reason != DESCRIPTION_REASON
