"""Alignment of unread words with the gaps of a confirmed request, against a small hand-built lexicon."""

from __future__ import annotations

import pytest

from ccgparse import LexicalEntry, TypeHierarchy, parse_category, parse_term
from lexicon.format import Entry, Lexeme, compile_entries, parse_lexicon
from lexicon.learn import LearnedStatement, LearningContext, LearnParams, align, induce, meaning_matches

TYPES = "th < e\npe < th\nsp < pe\nob < th\nit < ob\nta < e\n"
LEXICON = """\
template item_n(it) :- N : (lambda $0:it $0)
template item_np(it) :- NP : (lambda $0:it $0)
template person_np(pe) :- NP : (lambda $0:pe $0)
coffee :: coffee:it
coke :: coke:it
alice :: alice:pe
bob :: bob:pe
bring :- (S/PP)/NP : (lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))
bring :- (S/NP)/NP : (lambda $0:pe (lambda $1:it (delivery:<it,<pe,ta>> $1 $0)))
take :- (S/PP)/NP : (lambda $0:sp (lambda $1:th (guidance:<th,ta> $1)))
the :- NP/N : (lambda $0:th $0)
a :- NP/N : (lambda $0:th $0)
to :- PP/NP : (lambda $0:th $0)
for :- PP/NP : (lambda $0:pe $0)
me :- NP : me:sp
please :- S/S : (lambda $0:ta $0)
"""
BRING_PP = "(lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))"
BRING_NP = "(lambda $0:pe (lambda $1:it (delivery:<it,<pe,ta>> $1 $0)))"


def _ctx() -> LearningContext:
    h = TypeHierarchy.from_text(TYPES)
    file = parse_lexicon(LEXICON, path="mini.ccg")
    return LearningContext(compile_entries([file], h), h, file.templates)


def _d(item: str, person: str) -> object:
    return parse_term(f"(delivery:<it,<pe,ta>> {item}:it {person}:pe)")


def _entry(words: str, cat: str, sem: str) -> Entry:
    return Entry(tuple(words.split()), parse_category(cat), parse_term(sem), -0.5)


def _lexeme(words: str, const: str) -> Lexeme:
    return parse_lexicon(f"{words} :: {const} @ -0.5\n").lexemes[0]


def test_new_verb_gets_the_verb_frames_of_bring() -> None:
    """'fetch' with the delivery meaning becomes bring's (S/PP)/NP frame, and its double-object frame too."""
    got = induce("fetch coffee for bob", _d("coffee", "bob"), _ctx())  # type: ignore[arg-type]
    assert got == (_entry("fetch", "(S/PP)/NP", BRING_PP), _entry("fetch", "(S/NP)/NP", BRING_NP))


def test_entity_synonym_is_a_lexeme_through_the_item_templates() -> None:
    """'java' meaning coffee is learned as the lexeme java :: coffee:it (so it gets N and NP)."""
    got = induce("bring java to bob", _d("coffee", "bob"), _ctx())  # type: ignore[arg-type]
    assert got == (_lexeme("java", "coffee:it"),)


def test_soda_for_coke_with_a_new_verb_and_the_speaker() -> None:
    """'grab me a soda' confirmed as coke for alice: grab (double object, plus its PP frame) and soda :: coke."""
    got = induce("grab me a soda", _d("coke", "alice"), _ctx())  # type: ignore[arg-type]
    assert set(got) == {
        _entry("grab", "(S/NP)/NP", BRING_NP),
        _entry("grab", "(S/PP)/NP", BRING_PP),
        _lexeme("soda", "coke:it"),
    }


def test_multi_word_name_for_a_person() -> None:
    """'the big boss' meaning alice is the two-word lexeme 'big boss': a learned phrase never starts
    with an article (in this small lexicon, with no person N template, 'the' is left unread)."""
    got = induce("bring coffee to the big boss", _d("coffee", "alice"), _ctx())  # type: ignore[arg-type]
    assert got == (_lexeme("big boss", "alice:pe"),)


def test_phrases_hold_at_most_max_known_words_known_words() -> None:
    """With no known word allowed in a phrase, 'the big boss' cannot be learned; 'big boss' is (with 'the' skipped)."""
    got = induce("bring coffee to the big boss", _d("coffee", "alice"), _ctx(), params=LearnParams(max_known_words=0))  # type: ignore[arg-type]
    assert got == (_lexeme("big boss", "alice:pe"),)


def test_one_span_for_two_gaps_teaches_nothing() -> None:
    """'fetch java for bob': one unread span ('fetch java') would have to fill the verb and the item
    at once, so the alignment is ambiguous and nothing is learned."""
    found = align("fetch java for bob", _d("coffee", "bob"), _ctx())  # type: ignore[arg-type]
    assert found.statements == ()
    assert found.reason == "ambiguous: 1 span (fetch java) for 2 gaps (delivery, coffee)"


def test_two_spans_for_two_gaps_each_get_their_own_type() -> None:
    """'fetch coffee for bob' and 'bring java for bob' teach the verb and the item one at a time;
    'grab a coffee for bob' (the verb alone unread) gets both frames of bring."""
    assert set(induce("grab a coffee for bob", _d("coffee", "bob"), _ctx())) == {  # type: ignore[arg-type]
        _entry("grab", "(S/PP)/NP", BRING_PP), _entry("grab", "(S/NP)/NP", BRING_NP),
    }


def test_words_are_learned_as_the_tokenizer_sees_them() -> None:
    """Case and punctuation of the utterance do not reach the learned words."""
    got = induce("Bring JAVA to Bob!", _d("coffee", "bob"), _ctx())  # type: ignore[arg-type]
    assert got == (_lexeme("java", "coffee:it"),)


def test_a_filler_beside_the_gap_makes_the_line_ambiguous() -> None:
    """'kindly bring java to bob': two unread spans ('kindly', 'java') for the one gap (the item):
    either could be the item's word, so nothing is learned, and no filler is ever learned."""
    found = align("kindly bring java to bob", _d("coffee", "bob"), _ctx())  # type: ignore[arg-type]
    assert found.statements == ()
    assert found.reason.startswith("ambiguous: 2 spans (kindly; java") and found.reason.endswith("for 1 gap (coffee)")


def test_a_skipped_word_that_does_not_matter_is_not_learned() -> None:
    """'kindly bring coffee to bob' already reads as the confirmed request (kindly skipped): nothing to learn."""
    assert induce("kindly bring coffee to bob", _d("coffee", "bob"), _ctx()) == ()  # type: ignore[arg-type]


def test_no_nonsense_when_a_known_verb_lacks_the_frame() -> None:
    """With bring's PP frame only, 'bring the big boss a java' cannot be explained by new words for the
    unknown ones alone; nothing is learned (no 'boss :- PP/NP' or 'a java :: alice')."""
    h = TypeHierarchy.from_text(TYPES)
    text = "\n".join(line for line in LEXICON.splitlines() if "(S/NP)/NP" not in line) + "\n"
    file = parse_lexicon(text, path="mini.ccg")
    ctx = LearningContext(compile_entries([file], h), h, file.templates)
    assert induce("bring the big boss a java", _d("coffee", "alice"), ctx) == ()  # type: ignore[arg-type]


def test_nothing_is_learned_when_the_utterance_already_parses() -> None:
    """A known request proposes nothing."""
    assert induce("bring coffee to bob", _d("coffee", "bob"), _ctx()) == ()  # type: ignore[arg-type]


def test_known_words_alone_are_never_given_new_entries() -> None:
    """'take coffee to bob' as a delivery: only known words, so 'take' is not given bring's frame."""
    assert induce("take coffee to bob", _d("coffee", "bob"), _ctx()) == ()  # type: ignore[arg-type]


def test_a_forgotten_phrase_is_not_proposed() -> None:
    """With 'java' forgotten, nothing else makes 'bring java to bob' parse, so nothing is learned."""
    got = induce("bring java to bob", _d("coffee", "bob"), _ctx(), forgotten=[("java",)])  # type: ignore[arg-type]
    assert got == ()


def test_no_entry_when_no_candidate_gives_the_confirmed_meaning() -> None:
    """A confirmed meaning the sentence cannot have (guidance to bob for 'bring java to bob') teaches nothing."""
    assert induce("bring java to bob", parse_term("(guidance:<th,ta> bob:pe)"), _ctx()) == ()


def test_a_tentative_wrong_word_does_not_block_the_right_one() -> None:
    """If 'java' is tentative as coke (not parsed), a pair with coffee proposes java :: coffee."""
    wrong = LearnedStatement(_lexeme("java", "coke:it"), 1, ("p0",), status="tentative")
    got = induce("bring java to bob", _d("coffee", "bob"), _ctx(), [wrong])  # type: ignore[arg-type]
    assert got == (_lexeme("java", "coffee:it"),)


def test_a_kept_word_read_as_another_value_teaches_nothing() -> None:
    """If 'java' is kept as coke, 'bring java to bob' confirmed as coffee reads an item the request
    does not have: no reading agrees, so nothing is learned (nothing is learned over a contradiction)."""
    wrong = LearnedStatement(_lexeme("java", "coke:it"), 2, ("p0", "p1"))
    found = align("bring java to bob", _d("coffee", "bob"), _ctx(), [wrong])  # type: ignore[arg-type]
    assert found.statements == () and found.reason == "no reading of the line agrees with the confirmed request"


def test_plain_entries_without_templates_copy_the_entity_entry() -> None:
    """With a lexicon of LexicalEntry objects only, 'java' copies coffee's NP entry."""
    h = TypeHierarchy.from_text(TYPES)
    c = parse_category
    base = (
        LexicalEntry(("bring",), c("(S/PP)/NP"), parse_term(BRING_PP)),
        LexicalEntry(("to",), c("PP/NP"), parse_term("(lambda $0:pe $0)")),
        LexicalEntry(("coffee",), c("NP"), parse_term("coffee:it")),
        LexicalEntry(("bob",), c("NP"), parse_term("bob:pe")),
    )
    got = induce("bring java to bob", _d("coffee", "bob"), LearningContext(base, h))  # type: ignore[arg-type]
    assert got == (_entry("java", "NP", "coffee:it"),)


@pytest.mark.parametrize(
    "reading, target, expected",
    [
        ("(delivery:<it,<pe,ta>> coffee:it bob:pe)", "(delivery:<it,<pe,ta>> coffee:it bob:pe)", True),
        ("(delivery:<it,<pe,ta>> coffee:it me:sp)", "(delivery:<it,<pe,ta>> coffee:it bob:pe)", True),
        ("(delivery:<it,<pe,ta>> coke:it me:sp)", "(delivery:<it,<pe,ta>> coffee:it bob:pe)", False),
        ("(delivery:<it,<pe,ta>> coffee:it alice:pe)", "(delivery:<it,<pe,ta>> coffee:it bob:pe)", False),
        ("(lambda $0:pe (delivery:<it,<pe,ta>> coffee:it $0))", "(delivery:<it,<pe,ta>> coffee:it bob:pe)", False),
    ],
)
def test_meaning_matches(reading: str, target: str, expected: bool) -> None:
    """Equal meanings match; 'me' stands for the confirmed recipient; partial or different requests do not."""
    h = TypeHierarchy.from_text(TYPES)
    assert meaning_matches(parse_term(reading), parse_term(target), h) is expected
