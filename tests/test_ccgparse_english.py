"""Corrections that respect English: real words stay themselves, typos, very short tokens
and joined words are still read, and names stay names.

The shipped domain's rows are (utterance, expected request) pairs written from what the
person meant, not from the parser's output: "bring coffee to my friend hiroshi" asks for a
delivery and says nothing about finding anybody; "go t the lab" means "go to the lab". The
toy-lexicon tests work their scores out by hand as in ``tests/test_ccgparse_corrections.py``
(every weight 0, -0.4 per edit, -0.7 per edit of a very short token, -1.0 per skipped token).
"""

from __future__ import annotations

import pytest

import lexicon
from ccgparse import Parser, ParserConfig, ParserConfigError, TypeHierarchy
from ccgparse.category import parse_category
from ccgparse.correction import (
    category_class,
    could_be_initial,
    is_common_word,
    keeps_part_of_speech,
    short_candidates,
    split_token,
)
from test_ccgparse_parser import E, T

# --------------------------------------------------------------------------- the shipped domain

# (utterance, task, item, recipient or place, corrections of the best reading as typed -> read)
READ = [
    # typos of content words are not English words: corrected as before
    ("bring coffe to alice", "delivery", "coffee", "alice", ["coffe -> coffee"]),
    ("bring cofee to alice", "delivery", "coffee", "alice", ["cofee -> coffee"]),
    ("bring a sandwhich to bob", "delivery", "sandwich", "bob", ["sandwhich -> sandwich"]),
    ("bring coffee to alcie", "delivery", "coffee", "alice", ["alcie -> alice"]),
    ("bring coffe to alcie", "delivery", "coffee", "alice", ["coffe -> coffee", "alcie -> alice"]),
    ("bring coffee to the conferance room", "delivery", "coffee", "conference_room", ["conferance -> conference"]),
    # typos that web text uses often ("teh" 3.04, "tot" 3.16, "fro" 3.32) are below the threshold
    ("bring teh coffee to bob", "delivery", "coffee", "bob", ["teh -> the"]),
    ("take teh coke to dave", "delivery", "coke", "dave", ["teh -> the"]),
    ("bring coffee fro bob", "delivery", "coffee", "bob", ["fro -> for"]),
    # one or two letters: a short function word, where that gives the full reading
    ("go t the lab", "navigation", None, "lab", ["t -> to"]),
    ("g to the lab", "navigation", None, "lab", ["g -> go"]),
    ("go ot the lab", "navigation", None, "lab", ["ot -> to"]),
    ("bring coffee t alice", "delivery", "coffee", "alice", ["t -> to"]),
    ("take the coke o dave", "delivery", "coke", "dave", ["o -> to"]),
    # two lexicon words typed together
    ("go tothe lab", "navigation", None, "lab", ["tothe -> to the"]),
    ("bring coffee toalice", "delivery", "coffee", "alice", ["toalice -> to alice"]),
    ("bring coffee tobob", "delivery", "coffee", "bob", ["tobob -> to bob"]),
]


@pytest.mark.parametrize("text, task, item, recipient, corrections", READ, ids=[row[0] for row in READ])
def test_typos_short_tokens_and_joined_words_are_read(
    text: str, task: str, item: str | None, recipient: str, corrections: list[str]
) -> None:
    """Each row's best reading is the request meant, read through exactly the listed
    corrections and skipping nothing; the corrected tokens stay among the unknown words."""
    r = lexicon.parse(text)
    assert r.best is not None, r.diagnosis
    m = lexicon.read_meaning(r.best.semantics)
    assert (m.task, m.item, m.recipient) == (task, item, recipient)
    assert [str(c) for c in r.corrections] == corrections
    assert r.best.skipped == ()
    assert {c.typed for c in r.corrections} <= set(r.unknown_words)


def test_goto_is_a_navigation_either_way() -> None:
    """'goto' is left to the grammar: where the lexicon has it, it is read as it is; where it
    does not, it is 'go' and 'to' typed together. Either way the request is going to the lab."""
    r = lexicon.parse("goto the lab")
    m = lexicon.read_meaning(r.best.semantics)
    assert (m.task, m.recipient) == ("navigation", "lab") and r.best.skipped == ()
    assert [str(c) for c in r.corrections] in ([], ["goto -> go to"])


# (utterance, the real word or name that must stay unread, a request it must not become, or None)
UNREAD = [
    ("bring coffee to my friend hiroshi", "friend", "navigation"),
    ("bring coffee to my friend yusuf", "friend", "navigation"),
    ("please take the coffee to my friend", "friend", "navigation"),
    ("my friend wants a coffee", "friend", "navigation"),
    ("go to the kitchen with my friend", "friend", None),
    ("bring the coffee to the new intern", "intern", "navigation"),
    ("the intern needs a sandwich", "intern", "navigation"),
    ("bring an apple to the intern", "intern", "navigation"),
    ("bring the form to bob", "form", None),
    ("bring coffee form bob", "form", None),
    # names: a common name is not another known person, nor is an unusual one
    ("bring coffee to carl", "carl", None),
    ("bring coffee to nate", "nate", None),
    ("bring coffee to my friend nate", "nate", None),
    ("bring coffee to hiroshi", "hiroshi", None),
    ("bring coffee to yusuf", "yusuf", None),
    ("bring pop to nate", "nate", None),
    # a single letter next to an unknown word could be an initial
    ("bring coffee to j smith", "j", None),
]


@pytest.mark.parametrize("text, word, not_task", UNREAD, ids=[row[0] for row in UNREAD])
def test_real_words_and_names_stay_unknown_and_unread(text: str, word: str, not_task: str | None) -> None:
    """The word is listed among the unknown words, no reading of any rank reads it through a
    correction, the best reading leaves it out, and the request is not the one the word's
    correction would make (a navigation from 'friend' read as 'find')."""
    r = lexicon.parse(text)
    assert word in r.unknown_words
    assert all(c.typed.split()[0] != word for rd in r.readings for c in rd.corrections)
    assert r.best is not None and word in r.skipped_words
    if not_task is not None:
        assert lexicon.read_meaning(r.best.semantics).task != not_task


def test_a_name_is_never_read_as_a_known_person() -> None:
    """'nate' and 'carl' are names the robot does not know: no reading holds dave or carol."""
    for text, other in (("bring coffee to nate", "dave"), ("bring coffee to carl", "carol")):
        assert all(other not in str(rd.semantics) for rd in lexicon.parse(text).readings)


# --------------------------------------------------------------------------- the rules, one by one

COMMON = [
    # (token, common English word?) at the documented threshold of 3.6
    ("friend", True),
    ("intern", True),
    ("form", True),
    ("tot", False),
    ("teh", False),
    ("coffe", False),
    ("sandwhich", False),
    ("alcie", False),
    ("cofee", False),
    ("to", False),  # under three letters: the short-token rule, never this one
    ("b0b", False),
]


@pytest.mark.parametrize("token, common", COMMON)
def test_common_words_by_their_frequency(token: str, common: bool) -> None:
    """is_common_word: three letters or more, no digit, Zipf frequency >= 3.6."""
    assert is_common_word(token) is common


CATEGORY_CLASSES = [
    ("NP", "noun"),
    ("N", "noun"),
    ("N/N", "adj"),
    ("NP/NP", "adj"),
    ("S/S", "adv"),
    ("S\\S", "adv"),
    ("S/NP", "verb"),
    ("(S/PP)/NP", "verb"),
    ("(S/S)/NP", "verb"),
    ("PP/NP", "function"),
    ("NP/N", "function"),
    ("(NP\\NP)/NP", "function"),
    ("PP", "function"),
    ("S", "function"),  # "yes", "hello": answer words, not verbs
    ("S[to]/S", "verb"),  # a functor with the result S (the grammar's "to" is also PP/NP)
]


@pytest.mark.parametrize("category, cls", CATEGORY_CLASSES)
def test_the_part_of_speech_of_a_category(category: str, cls: str) -> None:
    """category_class: nouns, noun modifiers, sentence modifiers, verbs (result S) and the rest."""
    assert category_class(parse_category(category)) == cls


POS = [
    # (typed word, the lexicon word's classes, kept?)
    ("friend", {"verb"}, False),  # a noun is not 'find'
    ("intern", {"verb"}, True),  # 'intern' is also a verb
    ("form", {"function"}, False),  # not 'from' / 'for'
    ("lately", {"adv"}, True),
    ("than", {"function"}, True),  # unknown to the open-class tables: a function word
    ("nate", {"noun"}, False),  # a name those tables do not know is not another noun
]


@pytest.mark.parametrize("token, target, kept", POS)
def test_keeping_the_part_of_speech(token: str, target: set[str], kept: bool) -> None:
    """keeps_part_of_speech: the typed word's parts of speech meet the lexicon word's."""
    assert keeps_part_of_speech(token, target) is kept


SHORT = [
    # (token, short function words with the entries using each, the candidates in order)
    ("t", {"to": 5, "go": 3, "at": 1}, (("to", 1), ("at", 1))),  # most used first
    ("g", {"to": 5, "go": 3}, (("go", 1),)),  # 'g' -> 'to' is two edits
    ("ot", {"to": 5, "go": 3}, (("to", 1),)),  # a swap is one edit
    ("i", {"in": 2, "it": 2}, ()),  # the pronoun is a word
    ("a", {"at": 1, "an": 1}, ()),  # and so is the article
    ("2", {"to": 5}, ()),  # a digit
    ("tot", {"to": 5}, ()),  # three letters: the spelling index's rule, not this one
]


@pytest.mark.parametrize("token, words, expected", SHORT)
def test_short_candidates(token: str, words: dict[str, int], expected: tuple[tuple[str, int], ...]) -> None:
    """short_candidates: distance 1 only, the more used first, never 'a', 'i' or a digit."""
    assert short_candidates(token, words) == expected


INITIALS = [
    # (tokens, position, covered by an entry, could be an initial)
    (("bring", "j", "smith"), 1, (1, 0, 0), True),  # before an unknown word
    (("to", "hiroshi", "t"), 2, (1, 0, 0), True),  # after one
    (("go", "t", "the"), 1, (1, 0, 1), False),  # between known words
    (("go", "ot", "smith"), 1, (1, 0, 0), False),  # two letters are no initial
]


@pytest.mark.parametrize("tokens, p, covered, initial", INITIALS)
def test_a_single_letter_next_to_an_unknown_word_could_be_an_initial(
    tokens: tuple[str, ...], p: int, covered: tuple[int, ...], initial: bool
) -> None:
    """could_be_initial: one letter beside a token no entry covers."""
    assert could_be_initial(tokens, p, covered) is initial


SPLITS = [
    ("tothe", {"to", "the"}, (("to", "the"),)),
    ("tothe", {"to"}, ()),
    ("goto", {"go", "to", "got", "o"}, (("go", "to"),)),  # pieces of two letters or more
    ("to2the", {"to", "the"}, ()),
]


@pytest.mark.parametrize("token, words, expected", SPLITS)
def test_a_joined_token_splits_into_two_lexicon_words(
    token: str, words: set[str], expected: tuple[tuple[str, str], ...]
) -> None:
    """split_token: every cut into two listed words of two letters or more."""
    assert split_token(token, words) == expected


# --------------------------------------------------------------------------- a toy lexicon

H = TypeHierarchy.from_text("pe < th\nit < th\nro < th\n")
LEX = [
    E("alice", "NP", "alice:pe"),
    E("lab", "NP", "lab:ro"),
    E("sleeps", "S\\NP", "(lambda $0:pe (sleep:<pe,t> $0))"),
    E("later", "S\\S", "(lambda $0:t $0)"),
    E("please", "S/S", "(lambda $0:t $0)"),
    E("enter", "S/NP", "(lambda $0:ro (go:<ro,t> $0))"),
    E("find", "S/NP", "(lambda $0:ro (go:<ro,t> $0))"),
    E("go", "S/PP", "(lambda $0:ro (go:<ro,t> $0))"),
    E("to", "PP/NP", "(lambda $0:th $0)"),
]
P = Parser(LEX, H)
GO_LAB = T("(go:<ro,t> lab:ro)")


def test_a_common_word_is_not_corrected_when_a_reading_leaves_it_out() -> None:
    """'alice sleeps lately': 'lately' (an adverb) is two edits from 'later' (an adverb), but
    'alice sleeps' reads every other word, so the best reading skips it (-1.0); without the
    English rules the correction wins (-0.8)."""
    r = P.parse("alice sleeps lately")
    assert r.best.semantics == T("(sleep:<pe,t> alice:pe)")
    assert r.best.score == pytest.approx(-1.0) and r.corrections == () and r.best.skipped == (2,)
    old = P.with_config(ParserConfig(english_words=False)).parse("alice sleeps lately")
    assert [str(c) for c in old.corrections] == ["lately -> later"]
    assert old.best.score == pytest.approx(-0.8)


def test_a_common_word_is_corrected_when_that_is_the_only_full_reading() -> None:
    """'please intern lab': without 'intern' no reading spans 'please lab' (S/S next to NP),
    and 'intern' (also a verb) read as the verb 'enter' gives the only full reading. Two
    edits (i -> e, the last n dropped), so -0.8."""
    r = P.parse("please intern lab")
    assert r.best.semantics == GO_LAB and r.best.skipped == ()
    assert [str(c) for c in r.corrections] == ["intern -> enter"]
    assert r.best.score == pytest.approx(-0.8)


def test_a_common_word_alone_is_not_corrected() -> None:
    """'intern' alone: there is no other word, so the empty reading reads every other word
    and the common word is not read as 'enter'; without the English rules it is (-0.8)."""
    assert P.parse("intern").readings == ()
    old = P.with_config(ParserConfig(english_words=False)).parse("intern")
    assert [str(c) for c in old.corrections] == ["intern -> enter"] and old.best.score == pytest.approx(-0.8)


def test_a_common_noun_is_never_read_as_a_verb() -> None:
    """'please friend lab': 'friend' is two edits from the verb 'find' (r and e dropped), which
    would give the only full reading, but a noun is not a verb: it stays unknown and unread.
    Without the English rules it is read as 'find' (-0.8)."""
    r = P.parse("please friend lab")
    assert r.corrections == () and "friend" in r.unknown_words and r.best.semantics != GO_LAB
    old = P.with_config(ParserConfig(english_words=False)).parse("please friend lab")
    assert old.best.semantics == GO_LAB and [str(c) for c in old.corrections] == ["friend -> find"]
    assert old.best.score == pytest.approx(-0.8)


def test_a_very_short_token_is_read_only_into_a_full_reading() -> None:
    """'go t lab': 't' -> 'to' (one insertion at -0.7) gives the only full reading; 't sleeps'
    has no full reading through any short word, so 't' is left out."""
    r = P.parse("go t lab")
    assert r.best.semantics == GO_LAB and [str(c) for c in r.corrections] == ["t -> to"]
    assert r.best.score == pytest.approx(-0.7)
    alone = P.parse("alice t sleeps")
    assert alone.corrections == () and alone.best.skipped == (1,)


def test_a_joined_token_is_read_as_two_words() -> None:
    """'go tolab': 'to' and 'lab' typed together, one edit (-0.4) shared by the two halves,
    and one correction reported."""
    r = P.parse("go tolab")
    assert r.best.semantics == GO_LAB and [str(c) for c in r.corrections] == ["tolab -> to lab"]
    assert r.best.score == pytest.approx(-0.4) and r.best.skipped == ()


def test_the_english_rules_can_be_switched_off() -> None:
    """english_words=False: no short-token or joined-token readings. 'go t lab' then has no
    full reading ('go' takes a PP, not 'lab'): the best keeps one word and skips two (-2.0)."""
    r = P.with_config(ParserConfig(english_words=False)).parse("go t lab")
    assert r.corrections == () and 1 in r.best.skipped and len(r.best.skipped) == 2
    assert r.best.score == pytest.approx(-2.0)
    joined = P.with_config(ParserConfig(english_words=False)).parse("go tolab")
    assert joined.corrections == () and joined.best.skipped == (1,)


@pytest.mark.parametrize(
    "kw, field",
    [({"english_words": "yes"}, "english_words"), ({"short_correction_cost": 0.0}, "short_correction_cost"),
     ({"short_correction_cost": float("inf")}, "short_correction_cost")],
)
def test_bad_english_settings_name_the_field(kw: dict[str, object], field: str) -> None:
    """Out-of-range settings raise ParserConfigError naming the field."""
    with pytest.raises(ParserConfigError, match=f"expected {field}"):
        ParserConfig(**kw)  # type: ignore[arg-type]
