"""Pronunciations in the recognizer's phone set (the CMU dictionary's 39 ARPAbet phones).

A word the recognizer's dictionary lacks gets one from espeak-ng's phonemes (:func:`from_ipa` maps
IPA to ARPAbet, longest symbol first), or, without espeak-ng or for a word espeak-ng spells, from
its letters (:func:`spelled`), each said as its name: "nate" as "N EY T" or "EH N EY T IY".

>>> from_ipa("nˈeɪt")
('N', 'EY', 'T')
>>> spelled("bo")
('B', 'IY', 'OW')
"""

from __future__ import annotations

import unicodedata

__all__ = ["ARPABET", "LETTERS", "from_ipa", "spelled"]

#: The phones of the CMU dictionary (without stress digits), which pocketsphinx's English model uses.
ARPABET = frozenset(
    "AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K L M N NG OW OY P R S SH T TH UH UW V W Y Z ZH".split()
)

#: How each letter's name is said, as when a name is spelled ("N A T E").
LETTERS: dict[str, tuple[str, ...]] = {
    letter: tuple(phones.split())
    for letter, phones in {
        "a": "EY", "b": "B IY", "c": "S IY", "d": "D IY", "e": "IY", "f": "EH F", "g": "JH IY",
        "h": "EY CH", "i": "AY", "j": "JH EY", "k": "K EY", "l": "EH L", "m": "EH M", "n": "EH N",
        "o": "OW", "p": "P IY", "q": "K Y UW", "r": "AA R", "s": "EH S", "t": "T IY", "u": "Y UW",
        "v": "V IY", "w": "D AH B AH L Y UW", "x": "EH K S", "y": "W AY", "z": "Z IY",
    }.items()
}

# IPA (as espeak-ng writes English) to ARPAbet; multi-character symbols are matched first.
_IPA: dict[str, tuple[str, ...]] = {
    "tʃ": ("CH",), "dʒ": ("JH",), "eɪ": ("EY",), "aɪ": ("AY",), "ɔɪ": ("OY",), "aʊ": ("AW",),
    "oʊ": ("OW",), "əʊ": ("OW",), "ɪə": ("IH", "R"), "ɛə": ("EH", "R"), "ʊə": ("UH", "R"),
    "ɑːɹ": ("AA", "R"), "ɔːɹ": ("AO", "R"), "ɜːɹ": ("ER",), "ɜː": ("ER",), "ɚ": ("ER",),
    "iə": ("IY", "AH"), "ɑː": ("AA",), "ɔː": ("AO",), "iː": ("IY",), "uː": ("UW",),
    "i": ("IY",), "ɪ": ("IH",), "ᵻ": ("IH",), "e": ("EH",), "ɛ": ("EH",), "æ": ("AE",), "a": ("AE",),
    "ɐ": ("AH",), "ə": ("AH",), "ʌ": ("AH",), "ɑ": ("AA",), "ɒ": ("AA",), "ɔ": ("AO",), "o": ("OW",),
    "ʊ": ("UH",), "u": ("UW",), "p": ("P",), "b": ("B",), "t": ("T",), "d": ("D",), "k": ("K",),
    "g": ("G",), "ɡ": ("G",), "f": ("F",), "v": ("V",), "θ": ("TH",), "ð": ("DH",), "s": ("S",),
    "z": ("Z",), "ʃ": ("SH",), "ʒ": ("ZH",), "h": ("HH",), "m": ("M",), "n": ("N",), "ŋ": ("NG",),
    "l": ("L",), "ɫ": ("L",), "ɹ": ("R",), "r": ("R",), "ɾ": ("T",), "w": ("W",), "j": ("Y",),
    "x": ("K",), "ʔ": (),
}
# Stress, length and syllable marks, and combining diacritics carry no phone of their own.
_IGNORED = frozenset("ˈˌː.‿-_ ")
_LONGEST = max(len(k) for k in _IPA)


def from_ipa(text: str) -> tuple[str, ...]:
    """ARPAbet phones for an IPA string as espeak-ng writes English.

    Raises:
        ValueError: for a symbol the table does not know, naming it and its position.
    """
    s = "".join(c for c in unicodedata.normalize("NFD", text) if not unicodedata.combining(c))
    phones: list[str] = []
    i = 0
    while i < len(s):
        if s[i] in _IGNORED:
            i += 1
            continue
        for size in range(min(_LONGEST, len(s) - i), 0, -1):
            chunk = s[i : i + size]
            # a length mark after a vowel is part of the vowel's symbol when the table has it
            if chunk in _IPA:
                phones.extend(_IPA[chunk])
                i += size
                break
        else:
            raise ValueError(f"IPA {text!r}: no ARPAbet phone for {s[i]!r} at position {i}")
    return tuple(phones)


def spelled(word: str) -> tuple[str, ...]:
    """The phones of ``word`` said letter by letter; characters that are no letter are skipped.

    Raises:
        ValueError: for a word without a letter a to z.
    """
    phones = tuple(p for c in word.lower() if c in LETTERS for p in LETTERS[c])
    if not phones:
        raise ValueError(f"{word!r}: no letter a to z to spell")
    return phones
