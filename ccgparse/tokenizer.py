"""Tokenization: text to the lower-case words the lexicon is matched against."""

from __future__ import annotations

import re
import unicodedata

from .errors import ParserInputError

__all__ = ["tokenize"]

# A word is a run of letters/digits, possibly with inner apostrophes or hyphens
# ("don't", "t-shirt"); everything else is punctuation and is dropped.
_WORD_RE = re.compile(r"[^\W_]+(?:['\-][^\W_]+)*")
_APOSTROPHES = str.maketrans({"\u2019": "'", "\u2018": "'", "\u02bc": "'", "`": "'", "\u2010": "-", "\u2011": "-"})


def tokenize(text: str) -> tuple[str, ...]:
    """Split ``text`` into lower-case word tokens.

    NFKC-normalises, maps typographic apostrophes to ``'``, treats control characters as
    spaces and drops invisible format characters, lower-cases (``casefold``), and drops
    punctuation; inner apostrophes and hyphens stay inside a word.

    Raises :class:`~ccgparse.errors.ParserInputError` if ``text`` is not a string.

    >>> tokenize("Please, bring Alice's coffee -- now!")
    ('please', 'bring', "alice's", 'coffee', 'now')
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
    return tuple(m.group(0).casefold() for m in _WORD_RE.finditer(text))
