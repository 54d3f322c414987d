"""Misspelled, split and unknown words: corrections as extra lexical edges, their costs and
reports, and partial readings.

Scores are worked out by hand: every entry and rule weight in LEX is 0, so a reading's
score is its correction costs (-0.4 per edit) plus its skip costs (-1.0 per skipped token).
Distances are counted by hand too (each insertion, deletion, substitution or swap of two
adjacent letters is one edit)."""

from __future__ import annotations

import dataclasses
import json

import pytest

from ccgparse import (
    Correction,
    Parser,
    ParserConfig,
    ParserConfigError,
    TypeHierarchy,
    chart_text,
    derivation_text,
    result_json,
)
from ccgparse.correction import SpellingIndex, edit_distance
from ccgparse.logic import Term
from test_ccgparse_parser import E, T  # entries and terms from their printed parts


H = TypeHierarchy.from_text("pe < th\nit < th\nro < th\n")

LEX = [
    E("alice", "NP", "alice:pe"),
    E("dave", "NP", "dave:pe"),
    E("bob", "NP", "bob:pe"),
    E("rob", "NP", "rob:pe"),
    E("coffee", "NP", "coffee:it"),
    E("sandwich", "NP", "sandwich:it"),
    E("hamburger", "NP", "hamburger:it"),
    E("cup", "NP", "cup:it"),
    E("board", "NP", "board:it"),
    E("cupboard", "NP", "cupboard:it"),
    E("conference room", "NP", "conference_room:ro"),
    E("sleeps", "S\\NP", "(lambda $0:pe (sleep:<pe,t> $0))"),
    E("bring", "(S/PP)/NP", "(lambda $0:it (lambda $1:th (deliver:<it,<th,t>> $0 $1)))"),
    E("to", "PP/NP", "(lambda $0:th $0)"),
    E("the", "NP/NP", "(lambda $0:th $0)"),
]
P = Parser(LEX, H)


def deliver(item: str, to: str) -> Term:
    return T(f"(deliver:<it,<th,t>> {item} {to})")


def fixes(corrections: tuple[Correction, ...]) -> list[tuple[int, int, str, str]]:
    """Corrections without their costs, for comparing against hand-written rows."""
    return [(c.start, c.end, c.typed, c.read_as) for c in corrections]


# --------------------------------------------------------------------------- one edit of each kind

EDITS = [
    # (text, the typed word, the word read, distance, the reading's meaning)
    ("alixe sleeps", "alixe", "alice", 1, "(sleep:<pe,t> alice:pe)"),  # substitution x for c
    ("allice sleeps", "allice", "alice", 1, "(sleep:<pe,t> alice:pe)"),  # an extra l typed
    ("alice slepps", "slepps", "sleeps", 1, "(sleep:<pe,t> alice:pe)"),  # substitution p for e
    ("bring coffe to alice", "coffe", "coffee", 1, "(deliver:<it,<th,t>> coffee:it alice:pe)"),  # an e missing
    ("alcie sleeps", "alcie", "alice", 1, "(sleep:<pe,t> alice:pe)"),  # c and i swapped
    ("bring teh coffee to bob", "teh", "the", 1, "(deliver:<it,<th,t>> coffee:it bob:pe)"),  # swapped, 3 letters
    ("bring sandwhich to alice", "sandwhich", "sandwich", 1, "(deliver:<it,<th,t>> sandwich:it alice:pe)"),
    # 6+ letters allow two edits: caffie -> coffee (a for o, i for e)
    ("bring caffie to alice", "caffie", "coffee", 2, "(deliver:<it,<th,t>> coffee:it alice:pe)"),
]


@pytest.mark.parametrize("text,typed,read_as,distance,meaning", EDITS)
def test_one_misspelled_word_is_read_as_the_lexicon_word(
    text: str, typed: str, read_as: str, distance: int, meaning: str
) -> None:
    """Substitution, insertion, deletion and transposition each count one edit; the full
    reading uses the correction and costs -0.4 per edit (nothing is skipped)."""
    r = P.parse(text)
    position = text.split().index(typed)
    assert r.best.semantics == T(meaning)
    assert fixes(r.corrections) == [(position, position + 1, typed, read_as)]
    assert r.corrections[0].cost == pytest.approx(-0.4 * distance)
    assert r.best.score == pytest.approx(-0.4 * distance)
    assert r.best.skipped == () and not r.partial


def test_a_swap_of_adjacent_letters_is_one_edit() -> None:
    """Damerau-Levenshtein, not plain Levenshtein: 'alcie' is one swap from 'alice' (two
    substitutions without swaps), so the 5-letter word is corrected at all."""
    assert edit_distance("alcie", "alice") == 1
    assert edit_distance("teh", "the") == 1
    assert edit_distance("nate", "dave") == 2


# --------------------------------------------------------------------------- what is never corrected

NOT_CORRECTED = [
    # (text, the unknown word left as it is, why)
    ("nate sleeps", "nate", "4 letters, two edits from dave (n->d, t->v): only one edit below 6 letters"),
    ("cofie sleeps", "cofie", "5 letters, two edits from coffee (f missing, i for e)"),
    ("bo sleeps", "bo", "2 letters: shorter than 3, although one edit from bob"),
    ("b0b sleeps", "b0b", "contains a digit, although one edit from bob"),
    ("tox sleeps", "tox", "one edit from 'to' only, and lexicon words under 3 letters are never offered"),
    ("xyzzy sleeps", "xyzzy", "nothing near"),
]


@pytest.mark.parametrize("text,word,why", NOT_CORRECTED)
def test_tokens_outside_the_limits_are_not_corrected(text: str, word: str, why: str) -> None:
    """A token too short, with a digit, or too far from every lexicon word stays unknown and
    is skipped: no reading of any rank uses a correction of it."""
    r = P.parse(text)
    assert word in r.unknown_words
    assert all(not rd.corrections for rd in r.readings), why
    assert r.best.semantics == T("(lambda $0:pe (sleep:<pe,t> $0))")
    assert r.best.skipped == (0,) and r.partial


def test_a_known_word_is_never_corrected() -> None:
    """'rob' is a lexicon word one edit from 'bob': it is read exactly, never as bob."""
    r = P.parse("rob sleeps")
    assert set(r.meanings) == {T("(sleep:<pe,t> rob:pe)"), T("rob:pe"), T("(lambda $0:pe (sleep:<pe,t> $0))")}
    assert all(not rd.corrections for rd in r.readings)
    assert r.unknown_words == ()


def test_a_sentence_without_unknown_words_has_no_correction_machinery() -> None:
    """All words known: no optional chart position, no corrected edge, and the spelling index
    of a fresh parser is not even built."""
    p = Parser(LEX, H)
    r = p.parse("bring coffee to alice")
    assert r.best.semantics == deliver("coffee:it", "alice:pe")
    assert r.chart.optional == () and r.chart.corrections == ()
    assert p._tables._spelling is None


def test_corrections_can_be_switched_off() -> None:
    """ParserConfig(corrections=False): 'alice sleps' leaves 'sleps' out, as before corrections."""
    r = P.with_config(ParserConfig(corrections=False)).parse("alice sleps")
    assert r.best.semantics == T("alice:pe")
    assert r.best.skipped == (1,) and r.corrections == ()


# --------------------------------------------------------------------------- candidates and ties


def test_tied_candidates_go_nearest_then_most_used_then_alphabetical() -> None:
    """'tob' is one edit from both bob and rob. Used by one entry each, alphabetical order
    puts bob first; a second entry for rob makes it the more frequent and first."""
    assert SpellingIndex({"bob": 1, "rob": 1}).candidates("tob", 3) == (("bob", 1), ("rob", 1))
    assert SpellingIndex({"bob": 1, "rob": 2}).candidates("tob", 3) == (("rob", 1), ("bob", 1))
    assert SpellingIndex({"bob": 1, "rob": 2, "robot": 5}).candidates("robt", 3) == (("robot", 1), ("rob", 1))


def test_tied_readings_both_reach_the_chart_and_the_limit_keeps_the_first() -> None:
    """'tob sleeps': both corrections give a full reading at -0.4; with one candidate per
    token only bob (alphabetically first) is tried."""
    both = P.parse("tob sleeps")
    assert {rd.semantics for rd in both.readings if rd.score == pytest.approx(-0.4)} == {
        T("(sleep:<pe,t> bob:pe)"),
        T("(sleep:<pe,t> rob:pe)"),
    }
    one = P.with_config(ParserConfig(max_corrections_per_token=1)).parse("tob sleeps")
    assert {c.read_as for rd in one.readings for c in rd.corrections} == {"bob"}


# --------------------------------------------------------------------------- split words

SPLITS = [
    ("bring ham burger to alice", 1, "ham burger", "hamburger", "hamburger:it"),
    ("bring sand wich to bob", 1, "sand wich", "sandwich", "sandwich:it"),
]


@pytest.mark.parametrize("text,start,typed,joined,item", SPLITS)
def test_two_unknown_tokens_that_make_a_lexicon_word_are_read_as_it(
    text: str, start: int, typed: str, joined: str, item: str
) -> None:
    """Two adjacent unknown tokens whose concatenation is a lexicon word are one edit (-0.4)."""
    r = P.parse(text)
    assert r.best.semantics == deliver(item, text.split()[-1] + ":pe")
    assert fixes(r.corrections) == [(start, start + 2, typed, joined)]
    assert r.best.score == pytest.approx(-0.4)
    assert r.unknown_words == tuple(typed.split()) and not r.partial


def test_two_known_words_are_never_joined() -> None:
    """'cup board': both are lexicon words, so 'cupboard' is not offered in any reading (the
    unknown 'xyzzy' makes the parser look for corrections at all); the best reading skips
    'board' and 'xyzzy' (-2.0)."""
    r = P.parse("bring cup board to alice xyzzy")
    assert all(not rd.corrections for rd in r.readings)
    assert all("cupboard" not in str(rd.semantics) for rd in r.readings)
    assert r.best.semantics == deliver("cup:it", "alice:pe") and r.best.score == pytest.approx(-2.0)


def test_a_word_of_a_multi_word_entry_is_corrected_inside_it() -> None:
    """'conferance room': one edit (a for e) in the first word of the entry 'conference room'."""
    r = P.parse("bring coffee to the conferance room")
    assert r.best.semantics == deliver("coffee:it", "conference_room:ro")
    assert fixes(r.corrections) == [(4, 5, "conferance", "conference")]
    assert r.best.score == pytest.approx(-0.4)


# --------------------------------------------------------------------------- costs and partial readings


def test_costs_order_readings_distance_one_then_two_then_skipping() -> None:
    """With the defaults one edit (-0.4) beats two (-0.8), which beat skipping (-1.0): so a
    corrected full reading outranks the reading that leaves the word out, which stays lower."""
    cfg = ParserConfig()
    assert cfg.correction_cost > 2 * cfg.correction_cost > cfg.skip_cost
    one, two = P.parse("bring cofee to alice"), P.parse("bring caffie to alice")
    assert one.best.score == pytest.approx(-0.4) and two.best.score == pytest.approx(-0.8)
    r = P.parse("alice sleps")
    scores = {rd.semantics: (rd.score, rd.partial, rd.skipped) for rd in r.readings}
    assert scores[T("(sleep:<pe,t> alice:pe)")] == (pytest.approx(-0.4), False, ())
    assert scores[T("alice:pe")] == (pytest.approx(-1.0), True, (1,))
    assert r.best.semantics == T("(sleep:<pe,t> alice:pe)")


def test_a_correction_costlier_than_skipping_loses_to_the_skip() -> None:
    """correction_cost -1.5 per edit: reading 'sleps' as sleeps (-1.5) is worse than
    leaving it out (-1.0), so the best reading is alice alone."""
    r = P.with_config(ParserConfig(correction_cost=-1.5)).parse("alice sleps")
    assert r.best.semantics == T("alice:pe") and r.partial
    assert r.best.score == pytest.approx(-1.0)


def test_partial_flag_and_skipped_words() -> None:
    """A reading is partial when it skips a token that no correction covers; a corrected
    token is never in skipped but stays in unknown_words; with no reading partial is False."""
    full = P.parse("alice sleps")
    assert not full.partial and full.skipped_words == () and full.unknown_words == ("sleps",)
    part = P.parse("alice sleps xyzzy")
    assert part.partial and part.best.skipped == (2,) and part.skipped_words == ("xyzzy",)
    assert fixes(part.corrections) == [(1, 2, "sleps", "sleeps")]
    assert part.best.score == pytest.approx(-1.4)
    none = P.parse("xyzzy")
    assert none.readings == () and not none.partial and none.corrections == ()


def test_an_unknown_word_between_corrected_and_known_ones_is_passed_over() -> None:
    """'bring coffe xyzzy to alice': xyzzy is out of the chart, coffe corrected: one skip
    and one edit, -1.4, and the reading is partial."""
    r = P.parse("bring coffe xyzzy to alice")
    assert r.best.semantics == deliver("coffee:it", "alice:pe")
    assert r.best.score == pytest.approx(-1.4) and r.best.skipped == (2,)


def test_a_corrected_word_that_fits_nowhere_is_skipped_at_the_skip_cost() -> None:
    """'bring coffee alixe to bob': alixe -> alice gives no full reading, so the best reading
    passes over the optional position (-1.0) without a correction, as without corrections."""
    r = P.parse("bring coffee alixe to bob")
    assert r.best.semantics == deliver("coffee:it", "bob:pe")
    assert r.best.score == pytest.approx(-1.0) and r.best.corrections == () and r.best.skipped == (2,)


@pytest.mark.parametrize("text", ["bring coffee alixe to bob", "alixe bring coffee to bob", "bring coffee to bob alixe"])
def test_never_skipping_still_leaves_out_an_unused_corrected_token(text: str) -> None:
    """skipping='never' keeps only readings over every known word; the unknown 'alixe' (read
    as alice it fits nowhere) may be left out, inside or at either end, as before corrections."""
    r = P.with_config(ParserConfig(skipping="never")).parse(text)
    assert set(r.meanings) == {deliver("coffee:it", "bob:pe")}
    assert r.best.score == pytest.approx(-1.0) and r.best.skipped == (text.split().index("alixe"),)


# --------------------------------------------------------------------------- configuration

BAD_CONFIG = [
    ({"corrections": "yes"}, "corrections"),
    ({"correction_cost": 0.0}, "correction_cost"),
    ({"correction_cost": 0.3}, "correction_cost"),
    ({"correction_cost": float("nan")}, "correction_cost"),
    ({"correction_cost": "cheap"}, "correction_cost"),
    ({"max_corrections_per_token": 0}, "max_corrections_per_token"),
    ({"max_corrections_per_token": 1.5}, "max_corrections_per_token"),
    ({"max_corrections_per_token": True}, "max_corrections_per_token"),
]


@pytest.mark.parametrize("kw,field", BAD_CONFIG)
def test_bad_correction_settings_name_the_field(kw: dict[str, object], field: str) -> None:
    """Out-of-range correction settings raise ParserConfigError naming the field."""
    with pytest.raises(ParserConfigError, match=f"expected {field}"):
        ParserConfig(**kw)  # type: ignore[arg-type]


def test_correction_is_a_frozen_slotted_value() -> None:
    """Correction is a frozen dataclass with slots; it prints as 'typed -> read_as'."""
    c = Correction(1, 2, "coffe", "coffee", -0.4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.read_as = "coke"  # type: ignore[misc]
    assert not hasattr(c, "__dict__")
    assert str(c) == "coffe -> coffee"


# --------------------------------------------------------------------------- output


def test_result_json_lists_corrections_and_partial() -> None:
    """result_json holds corrections (start, end, typed, read_as, cost) and partial for the
    result and each reading, and the corrected leaf says what it was read as."""
    r = P.parse("alice sleps xyzzy")
    data = json.loads(json.dumps(result_json(r)))
    expected = [{"start": 1, "end": 2, "typed": "sleps", "read_as": "sleeps", "cost": -0.4}]
    assert data["corrections"] == expected and data["partial"] is True
    best = data["readings"][0]
    assert best["corrections"] == expected and best["partial"] is True and best["skipped"] == [2]
    assert best["derivation"]["rule"] == "<"  # xyzzy is out of the chart: no skip node
    leaves = best["derivation"]["children"]
    assert [(leaf["words"], leaf.get("read_as")) for leaf in leaves] == [(["alice"], None), (["sleps"], "sleeps")]
    alone = next(item for item in data["readings"] if item["semantics"] == "alice:pe")
    assert alone["corrections"] == [] and alone["skipped"] == [1, 2]


def test_derivation_and_chart_show_the_typed_word_and_the_word_read() -> None:
    """The derivation column of a corrected leaf reads 'typed(read_as)'; the chart names the
    correction on the lexical origin; a split leaf spans both typed words."""
    r = P.parse("alice sleps")
    assert derivation_text(r.best.derivation).splitlines()[0] == "alice  sleps(sleeps)"
    assert "reading 'sleps' as 'sleeps' (-0.40)" in chart_text(r.chart)
    split = P.parse("bring ham burger to alice")
    assert derivation_text(split.best.derivation).splitlines()[0].split() == ["bring", "ham", "burger(hamburger)", "to", "alice"]


# --------------------------------------------------------------------------- the shipped default domain


def test_default_domain_reads_a_misspelled_item() -> None:
    """'bring coffe to alice' in the shipped domain is the delivery of coffee to alice, with
    exactly one correction, coffe -> coffee."""
    import lexicon

    r = lexicon.parse("bring coffe to alice")
    m = lexicon.read_meaning(r.best.semantics)
    assert (m.task, m.item, m.recipient) == ("delivery", "coffee", "alice")
    assert fixes(r.corrections) == [(1, 2, "coffe", "coffee")]
    assert "coffe" in r.unknown_words and not r.partial


def test_default_domain_reads_a_split_item() -> None:
    """'bring a ham burger to bob' is the delivery of a hamburger to bob (read through the
    split word, or through words of the lexicon if it has 'ham' and 'burger')."""
    import lexicon

    r = lexicon.parse("bring a ham burger to bob")
    m = lexicon.read_meaning(r.best.semantics)
    assert (m.task, m.item, m.recipient) == ("delivery", "hamburger", "bob")
    assert fixes(r.corrections) in ([], [(2, 4, "ham burger", "hamburger")])


def test_default_domain_never_corrects_an_unknown_name() -> None:
    """'bring pop to nate': nate is a name the robot does not know; no reading reads it as a
    lexicon word (dave is two edits away), and it stays among the unknown words."""
    import lexicon

    r = lexicon.parse("bring pop to nate")
    assert "nate" in r.unknown_words
    assert all(c.typed != "nate" for rd in r.readings for c in rd.corrections)
    assert all("dave" not in str(rd.semantics) for rd in r.readings)


def test_ccgparse_command_shows_corrections_and_partial(capsys: pytest.CaptureFixture[str]) -> None:
    """The ccgparse command prints 'corrected: coffe -> coffee' and, for a reading that skips a
    word, a 'partial:' line; --json carries the same corrections and partial flag."""
    from lexicon.cli import main

    assert main(["bring coffe to alice"]) == 0
    out = capsys.readouterr().out
    assert "corrected: coffe -> coffee" in out.splitlines()
    assert not any(line.startswith("partial:") for line in out.splitlines())
    assert main(["bring coffe to alice xyzzy"]) == 0
    out = capsys.readouterr().out
    assert "partial: the best reading leaves out 1 of 5 words" in out.splitlines()
    assert main(["bring coffe to alice", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["corrections"] == [{"start": 1, "end": 2, "typed": "coffe", "read_as": "coffee", "cost": -0.4}]
    assert data["partial"] is False and data["readings"][0]["corrections"] == data["corrections"]
