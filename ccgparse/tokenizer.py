"""Tokenization: text to the lower-case words the lexicon is matched against."""

from __future__ import annotations

import re
import unicodedata

from .errors import ParserInputError

__all__ = ["CLITICS", "split_clitics", "tokenize"]

# A word is a run of letters/digits, possibly with inner apostrophes or hyphens
# ("don't", "t-shirt"); everything else is punctuation and is dropped.
_WORD_RE = re.compile(r"'?[^\W_]+(?:['\-][^\W_]+)*")
#: Clitics split off the word they are typed onto, written without their apostrophe, so that
#: "ellen's", "ellen 's" and "ellen s" (as some logs write it) all give the tokens ``ellen s``,
#: and "let's" / "let 's" give ``let s``. "n't" stays inside its word ("don't").
CLITICS: tuple[str, ...] = ("s", "d", "ll", "re", "ve", "m")
_CLITIC_RE = re.compile(r"^(.*[^\W_])'(" + "|".join(CLITICS) + r")$")
_APOSTROPHES = str.maketrans({"\u2019": "'", "\u2018": "'", "\u02bc": "'", "`": "'", "\u2010": "-", "\u2011": "-"})


def split_clitics(word: str) -> tuple[str, ...]:
    """Split a trailing clitic (``'s``, ``'d``, ``'ll``, ``'re``, ``'ve``, ``'m``) off one word.

    The clitic loses its apostrophe; a word without one comes back alone; a leading
    apostrophe is dropped (``'s`` typed apart is ``s``).

    >>> split_clitics("alice's"), split_clitics("i'd"), split_clitics("o'brien"), split_clitics("'s")
    (('alice', 's'), ('i', 'd'), ("o'brien",), ('s',))
    """
    word = word.lstrip("'")
    m = _CLITIC_RE.match(word)
    if m is None:
        return (word,) if word else ()
    return (*split_clitics(m.group(1)), m.group(2))


def tokenize(text: str) -> tuple[str, ...]:
    """Split ``text`` into lower-case word tokens.

    NFKC-normalises, maps typographic apostrophes to ``'``, treats control characters as
    spaces and drops invisible format characters, lower-cases (``casefold``), and drops
    punctuation; inner apostrophes and hyphens stay inside a word, except that a clitic
    (:data:`CLITICS`) becomes a token of its own without its apostrophe.

    Raises :class:`~ccgparse.errors.ParserInputError` if ``text`` is not a string.

    >>> tokenize("Please, bring Alice's coffee -- now!")
    ('please', 'bring', 'alice', 's', 'coffee', 'now')
    >>> tokenize("let 's go to ellen s office"), tokenize("don't")
    (('let', 's', 'go', 'to', 'ellen', 's', 'office'), ("don't",))
    >>> tokenize("  ?!  ")
    ()
    """
    if not isinstance(text, str):
        raise ParserInputError(f"expected text (str) to parse, found {type(text).__name__}")
    text = unicodedata.normalize("NFKC", text).translate(_APOSTROPHES)
    if not text.isprintable():
        text = "".join(
            " " if unicodedata.category(ch) == "Cc" else ("" if unicodedata.category(ch) in ("Cf", "Cs", "Co", "Cn") else ch)
            for ch in text
        )
    out: list[str] = []
    for m in _WORD_RE.finditer(text):
        word = m.group(0).casefold()
        if "'" in word:
            out.extend(split_clitics(word))
        else:
            out.append(word)
    return tuple(out)
