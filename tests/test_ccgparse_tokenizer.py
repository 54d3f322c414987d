"""Tokenization: lower case, NFKC, punctuation, apostrophes, control characters."""

from __future__ import annotations

import pytest

from ccgparse import ParserInputError, tokenize


@pytest.mark.parametrize(
    "text,tokens",
    [
        ("Bring Coffee to ALICE.", ("bring", "coffee", "to", "alice")),
        ("please, bring -- a coffee!!", ("please", "bring", "a", "coffee")),
        ("don't bring alice's t-shirt", ("don't", "bring", "alice", "s", "t-shirt")),
        # a clitic is a token of its own, without its apostrophe, however it is typed
        ("let's go to ellen's office", ("let", "s", "go", "to", "ellen", "s", "office")),
        ("let 's go to ellen s office", ("let", "s", "go", "to", "ellen", "s", "office")),
        ("i'd like it, i'm sure we'll see, they've gone, you're here", ("i", "d", "like", "it", "i", "m", "sure", "we", "ll", "see", "they", "ve", "gone", "you", "re", "here")),
        ("o'brien's rock'n'roll", ("o'brien", "s", "rock'n'roll")),
        ("don\u2019t", ("don't",)),
        ("ｃｏｆｆｅｅ", ("coffee",)),
        ("\ufb01le", ("file",)),
        ("cof\u200bfee", ("coffee",)),
        ("bring\x00coffee\x07to\talice", ("bring", "coffee", "to", "alice")),
        ("Café CRÈME 東京", ("café", "crème", "東京")),
        ("", ()),
        ("  ...?!  ", ()),
        ("'quoted' - dash", ("quoted", "dash")),
        ("under_score", ("under", "score")),
    ],
)
def test_tokenize_table(text: str, tokens: tuple[str, ...]) -> None:
    """Each input splits into the hand-written tokens."""
    assert tokenize(text) == tokens


def test_long_token_and_many_words() -> None:
    """A 5,000-character token stays one token; 10,000 words give 10,000 tokens."""
    assert tokenize("x" * 5000) == ("x" * 5000,)
    assert len(tokenize("word " * 10_000)) == 10_000


def test_non_string_raises() -> None:
    """Bytes are refused with ParserInputError (a ValueError)."""
    with pytest.raises(ParserInputError, match="expected text"):
        tokenize(b"coffee")  # type: ignore[arg-type]
