"""Aligned, typed learning with evidence before trust, on the shipped lexicon (fresh workspace per row).

Each row is a confirmed dialog's first line and its confirmed request; the expected statements were
worked out by hand from the shipped lexicon (grammars/default/lexicon.ccg) and the rules of
lexicon/learn.py: which words the line's reading cannot read, which slots of the request no known
word says, and the type of the entity or the verb frames of the task that fill the gap.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dialog.learning import learn_from_dialog
from kb.request import Request
from lexicon.grammar import workspace_lexicon, workspace_lexicon_dir
from lexicon.learn import confirm, read_learned
from lexicon.pairs import PairStore
from lexicon.reading import read_meaning

# The navigation frames of "go" (lexicon.ccg: go :- S/PP, and S/NP for a dropped "to": "go the
# kitchen"), copied at the initial weight.
SCOOT = ["scoot :- S/PP : (lambda $0:de (navigation:<de,ta> $0)) @ -0.5",
         "scoot :- S/NP : (lambda $0:de (navigation:<de,ta> $0)) @ -0.5"]

# (first line, confirmed request, why nothing may be learned from it)
NOTHING = [
    # "café" is a word for coffee and "alice" a known name; the one gap is the verb, and two spans
    # ("puedes traerle un", "por favor") could be it, so neither is learned
    ("puedes traerle un café a alice por favor", Request("delivery", "coffee", "alice"), "ambiguous: 2 spans"),
    # the person takes the coffee back in the same line: nothing of it is learned ("no wait" never is)
    ("Could you bring Alice a coffee? No wait, a coke", Request("delivery", "coke", "alice"), "corrects itself"),
    # 'giv' and 'somethin' are read through corrections (give, something); 'hiya' and 'sandwhich' are
    # two unread spans for the one gap (the sandwich): either could be it, so neither is learned
    ("hiya, could you giv bob somethin to eat, maybe a sandwhich", Request("delivery", "sandwich", "bob"), "ambiguous: 2 spans"),
    # the grammar reads an owner's office as its owner: no gap ("owned by" is a frame, alice a known name)
    ("go to the office owned by alice", Request("navigation", None, "alice"), "already reads"),
    ("go to the office only", Request("navigation", None, "office"), "already reads"),
    # confirmed as the room, the line reads alice (another destination): no reading agrees
    ("go to the office owned by alice", Request("navigation", None, "office"), "no reading"),
    ("go to the kitchen, no the lab", Request("navigation", None, "lab"), "no reading"),
    # "i d really like" is a wish of the speaker, who may be anyone: nothing is unread, no stray 'd'
    ("i'd really like a hamburger", Request("delivery", "hamburger", "alice"), "already reads"),
    # one span "hiya scoot" (the comma is no token) for the verb: a new verb is one new word
    ("hiya, scoot to the lab", Request("navigation", None, "lab"), "no typed statement"),
    # whom "my buddy" names depends on who speaks: never a name of bob
    ("bring coffee to my buddy", Request("delivery", "coffee", "bob"), "no typed statement"),
    ("bring coffee to my old buddy", Request("delivery", "coffee", "bob"), "no typed statement"),
    # English says what an unread word is: "pronto" and "rapidly" are adverbs, never an item
    ("bring bob pronto", Request("delivery", "coffee", "bob"), "no typed statement"),
    ("bring java rapidly to bob", Request("delivery", "coffee", "bob"), "no typed statement"),
    # known words only: take is a delivery verb as well, nothing is unread
    ("take a coffee to alice", Request("delivery", "coffee", "alice"), "already reads"),
]


@pytest.mark.parametrize("line, request_, why", NOTHING, ids=[row[0] for row in NOTHING])
def test_a_line_that_shows_no_single_gap_teaches_nothing(tmp_path: Path, line: str, request_: Request, why: str) -> None:
    """The junk the old learner took from these lines (puedes :: alice, alice por favor :: coffee,
    no wait :: alice, somethin to = deliver, hiya as a filler, office owned :: alice:pe, office only
    :: office:pe, a stray 'd') is neither kept nor tentative: nothing is learned, for the reason given."""
    report = learn_from_dialog(tmp_path, line, request_)
    assert not report.problems
    assert report.added == () and report.tentative == ()
    (reason,) = [why_not for _, why_not in report.reasons]
    assert why in reason
    learned = read_learned(workspace_lexicon_dir(tmp_path))
    assert learned.statements == () and learned.tentative == ()


def test_a_corrected_first_line_teaches_nothing(tmp_path: Path) -> None:
    """A line the person corrected later in its dialog (the agent passes corrected=True) teaches
    nothing, although it would align alone, and is not stored as a pair (it is no example of the request)."""
    report = learn_from_dialog(tmp_path, "scoot to the lab", Request("navigation", None, "lab"), corrected=True)
    assert report.tentative == () and report.reasons[0][1] == "the person corrected this line later in the dialog"
    assert PairStore(tmp_path).load().pairs == ()


# (first line, confirmed request, the tentative statements by hand)
RIGHT = [
    # 'scoot' is the one unread word, the task the one slot no word says: go's frame
    ("scoot to the lab", Request("navigation", None, "lab"), SCOOT),
    # "a cup of" is a measure phrase, alice and get are read: joe is the item
    ("could alice get a cup of joe", Request("delivery", "coffee", "alice"), ["joe :: coffee:it @ -0.5"]),
    # take ... to is read as a delivery; boss is unknown and "big" only modifies items: the big boss is alice
    ("take a coffee to the big boss", Request("delivery", "coffee", "alice"), ["big boss :: alice:pe @ -0.5"]),
    # a room's new word gets the room's own type (ro), never a person's
    ("go to the workshop", Request("navigation", None, "lab"), ["workshop :: lab:ro @ -0.5"]),
]


@pytest.mark.parametrize("line, request_, expected", RIGHT, ids=[row[0] for row in RIGHT])
def test_one_dialog_leaves_the_right_statement_tentative(tmp_path: Path, line: str, request_: Request, expected: list[str]) -> None:
    """One confirmed dialog aligns exactly the expected statement; it is tentative (stored with its
    pair as evidence), not kept, and the parser does not use it yet."""
    before = workspace_lexicon(tmp_path).parse(line).best
    report = learn_from_dialog(tmp_path, line, request_)
    assert [str(s) for s in report.tentative] == expected and report.added == ()
    learned = read_learned(workspace_lexicon_dir(tmp_path))
    assert learned.statements == ()
    assert [(str(s), s.status, s.evidence, s.confirmed) for s in learned.tentative] == [(e, "tentative", 1, False) for e in expected]
    after = workspace_lexicon(tmp_path).parse(line).best
    assert (after and after.semantics) == (before and before.semantics)


@pytest.mark.parametrize("line, request_, expected", RIGHT, ids=[row[0] for row in RIGHT])
def test_a_second_dialog_keeps_it_and_the_line_reads_right(tmp_path: Path, line: str, request_: Request, expected: list[str]) -> None:
    """The same span aligned the same way in a second confirmed dialog: the statement is kept
    (learned.ccg, evidence 2, two distinct pairs) and the line's reading now says the gap's value,
    and nothing the request does not say."""
    learn_from_dialog(tmp_path, line, request_)
    report = learn_from_dialog(tmp_path, line, request_)
    assert sorted(str(s.statement.words) for s in report.added) == sorted(
        str(tuple(e.split(" :")[0].split())) for e in expected
    )
    kept = read_learned(workspace_lexicon_dir(tmp_path)).statements
    # the weights move once kept (the perceptron); the statements are the tentative ones
    assert sorted(str(k).split(" @ ")[0] for k in kept) == sorted(e.split(" @ ")[0] for e in expected)
    for k in kept:
        assert k.status == "kept" and k.evidence == 2 and len(set(k.pairs)) == 2 and not k.confirmed
    assert read_learned(workspace_lexicon_dir(tmp_path)).tentative == ()
    best = workspace_lexicon(tmp_path).parse(line).best
    assert best is not None
    m = read_meaning(best.semantics)
    said = {"task": m.task, "item": m.item, "recipient": m.recipient or m.room}
    wanted = {"task": request_.task, "item": request_.item, "recipient": request_.recipient}
    gap = {"scoot": "task", "joe": "item", "big boss": "recipient", "workshop": "recipient"}[expected[0].split(" :")[0]]
    assert said[gap] == wanted[gap]
    assert all(value is None or value == wanted[slot] for slot, value in said.items())


def test_scoot_kept_is_a_navigation_verb_in_new_sentences(tmp_path: Path) -> None:
    """After two 'scoot to the lab' dialogs, 'scoot to the kitchen' reads as navigation to the kitchen."""
    for _ in range(2):
        learn_from_dialog(tmp_path, "scoot to the lab", Request("navigation", None, "lab"))
    best = workspace_lexicon(tmp_path).parse("scoot to the kitchen").best
    assert best is not None and str(best.semantics) == "(navigation:<de,ta> kitchen:ro)"


def test_two_different_lines_are_two_pieces_of_evidence(tmp_path: Path) -> None:
    """'joe' aligned by two different lines (two dialogs) is kept; its evidence names both pairs."""
    a = learn_from_dialog(tmp_path, "could alice get a cup of joe", Request("delivery", "coffee", "alice"))
    b = learn_from_dialog(tmp_path, "bring bob a cup of joe", Request("delivery", "coffee", "bob"))
    assert [str(s) for s in a.tentative] == ["joe :: coffee:it @ -0.5"]
    assert [s.words for s in b.added] == [("joe",)]
    (kept,) = read_learned(workspace_lexicon_dir(tmp_path)).statements
    assert kept.evidence == 2 and len(kept.pairs) == 2


def test_a_known_name_is_never_learned_as_another_value(tmp_path: Path) -> None:
    """'bring coffee to alice' confirmed as bob: alice is read as alice, so no reading agrees and
    nothing (above all no 'alice :: bob') is learned, in any number of dialogs."""
    for _ in range(2):
        report = learn_from_dialog(tmp_path, "bring coffee to alice", Request("delivery", "coffee", "bob"))
        assert report.tentative == () and report.added == ()


def test_the_robot_asks_about_an_item_word_by_the_item_s_name(tmp_path: Path) -> None:
    """"could alice get a cup of joe": the unknown item word is asked for at once ("I don't know joe
    yet ..."); the person names the known coffee, so the robot asks "Is 'joe' another word for
    coffee?"; a yes, and the confirmed end, keep "joe :: coffee:it" as a statement a person confirmed.
    A no instead takes coffee as the answer and keeps nothing."""
    from dialog.agent import Agent, AliasQuestion

    agent = Agent(tmp_path / "yes", seed=0, params={"policy": "report"})
    agent.start()
    assert agent.respond("could alice get a cup of joe").text == "I don't know joe yet. Please write its name so I can learn it."
    assert agent.respond("it is coffee").text == "Is 'joe' another word for coffee?"
    assert isinstance(agent.pending, AliasQuestion) and agent.pending.slot == "item" and agent.pending.named
    assert agent.respond("yes").text == "Thank you, now I know that 'joe' means coffee. I will bring the coffee to Alice. Is that right?"
    final = agent.respond("yes")
    assert final.done and final.request == Request("delivery", "coffee", "alice")
    (kept,) = read_learned(workspace_lexicon_dir(tmp_path / "yes")).statements
    assert str(kept.statement).startswith("joe :: coffee:it") and kept.confirmed

    agent = Agent(tmp_path / "no", seed=0, params={"policy": "report"})
    agent.start()
    agent.respond("could alice get a cup of joe")
    agent.respond("it is coffee")
    assert agent.respond("no").text == "All right, coffee then. I will bring the coffee to Alice. Is that right?"
    final = agent.respond("yes")
    assert final.done and final.request == Request("delivery", "coffee", "alice")
    assert not any("joe" in str(s.statement) for s in read_learned(workspace_lexicon_dir(tmp_path / "no")).statements)


def test_a_first_line_the_person_corrected_in_the_dialog_teaches_nothing(tmp_path: Path) -> None:
    """"bring java to alice", then "no, it is for bob" at the report: the confirmed request is for bob,
    the first line said alice, so the agent passes corrected=True and java is not learned from it."""
    from dialog.agent import Agent

    answers = [  # (the robot's action starts with, the person's answer), first match wins
        ("report-delivery-coffee-bob", "yes"), ("report", "no, it is for bob"), ("confirm-item-coffee", "yes"),
        ("confirm-task-delivery", "yes"), ("confirm-recipient-bob", "yes"), ("confirm", "no"),
        ("ask-item", "coffee"), ("ask-recipient", "bob"), ("", "please bring a coffee to bob"),
    ]
    agent = Agent(tmp_path, seed=0, params={"policy": "report"})
    agent.start()
    response = agent.respond("bring java to alice")
    for _ in range(15):
        if response.done:
            break
        response = agent.respond(next(line for prefix, line in answers if response.action.startswith(prefix)))
    assert response.done and response.confirmed and response.request == Request("delivery", "coffee", "bob")
    assert agent.learning.reasons[0][1] == "the person corrected this line later in the dialog"
    learned = read_learned(workspace_lexicon_dir(tmp_path))
    assert learned.statements == () and learned.tentative == ()


def test_a_line_whose_slot_the_person_could_not_name_teaches_nothing(tmp_path: Path) -> None:
    """"bring a sandwich to the new intern", then "i don't know his name", then Bob: the intern is
    someone the robot was not told about, not Bob, so the line is not stored and teaches nothing."""
    report = learn_from_dialog(tmp_path, "bring a sandwich to the new intern", Request("delivery", "sandwich", "bob"),
                               unnamed=frozenset({"recipient"}))
    assert report.added == () and report.tentative == ()
    assert [why for _, why in report.reasons] == ["the person could not name the recipient of this line"]
    assert read_learned(workspace_lexicon_dir(tmp_path)).tentative == ()
    # the same line without the "i don't know" is an ordinary example: the new intern is Bob
    other = learn_from_dialog(tmp_path / "other", "bring a sandwich to the new intern", Request("delivery", "sandwich", "bob"))
    # ("new" is a word the grammar reads before any noun, so the unread word is "intern")
    assert [str(s) for s in other.tentative] == ["intern :: bob:pe @ -0.5"]


def test_a_phrase_shown_with_two_meanings_is_trusted_with_neither(tmp_path: Path) -> None:
    """'treat' confirmed as the apple, then as the sandwich, then as the apple again: the apple has the
    two dialogs that would keep it, but a word shown with two meanings is no word the robot can trust,
    so both stay tentative and the parser does not read 'treat'; a person's yes settles it."""
    learn_from_dialog(tmp_path, "bring a treat to bob", Request("delivery", "apple", "bob"))
    learn_from_dialog(tmp_path, "bring a treat to carol", Request("delivery", "sandwich", "carol"))
    third = learn_from_dialog(tmp_path, "bring a treat to dave", Request("delivery", "apple", "dave"))
    assert third.added == ()
    learned = read_learned(workspace_lexicon_dir(tmp_path))
    assert learned.statements == ()
    assert sorted((str(s.statement).split(" @")[0], s.evidence) for s in learned.tentative) == [
        ("treat :: apple:it", 2), ("treat :: sandwich:it", 1)]
    assert workspace_lexicon(tmp_path).parse("bring a treat to ellen").unknown_words == ("treat",)
    apple = next(s for s in learned.tentative if "apple" in str(s.statement))
    confirm(workspace_lexicon_dir(tmp_path), apple)
    assert [str(s.statement).split(" @")[0] for s in read_learned(workspace_lexicon_dir(tmp_path)).statements] == [
        "treat :: apple:it"]


def test_a_trusted_word_the_person_corrects_is_unlearned(tmp_path: Path) -> None:
    """'treat' kept as the apple (two dialogs); then 'bring a treat to ellen' is read as the apple, the
    person says no and confirms the sandwich: the line is corrected, so it teaches nothing, and the
    word it relied on, which nobody confirmed, is refused (never used or proposed again). A confirmed
    line that a kept word misreads is such a correction too, whoever flagged it."""
    for who in ("bob", "carol"):
        learn_from_dialog(tmp_path, f"bring a treat to {who}", Request("delivery", "apple", who))
    assert read_learned(workspace_lexicon_dir(tmp_path)).statements
    report = learn_from_dialog(tmp_path, "bring a treat to ellen", Request("delivery", "sandwich", "ellen"), corrected=True)
    assert [str(s.statement).split(" @")[0] for s in report.removed] == ["treat :: apple:it"]
    learned = read_learned(workspace_lexicon_dir(tmp_path))
    assert learned.statements == () and learned.tentative == ()
    assert [str(s.statement).split(" @")[0] for s in learned.refused] == ["treat :: apple:it"]
    assert workspace_lexicon(tmp_path).parse("bring a treat to bob").unknown_words == ("treat",)
    misread = tmp_path / "misread"
    for who in ("bob", "carol"):
        learn_from_dialog(misread, f"bring a treat to {who}", Request("delivery", "apple", who))
    report = learn_from_dialog(misread, "bring a treat to dave", Request("delivery", "sandwich", "dave"))
    assert [str(s.statement).split(" @")[0] for s in report.removed] == ["treat :: apple:it"]
    assert [str(s).split(" @")[0] for s in report.tentative] == ["treat :: sandwich:it"]
    # a confirmed word is the person's own: a correction does not take it back
    other = tmp_path / "other"
    learn_from_dialog(other, "bring a treat to bob", Request("delivery", "apple", "bob"))
    (word,) = read_learned(workspace_lexicon_dir(other)).tentative
    confirm(workspace_lexicon_dir(other), word)
    again = learn_from_dialog(other, "bring a treat to ellen", Request("delivery", "sandwich", "ellen"), corrected=True)
    assert again.removed == () and len(read_learned(workspace_lexicon_dir(other)).statements) == 1


def test_a_learned_verb_does_not_take_a_joined_typo_from_the_words_it_stands_for(tmp_path: Path) -> None:
    """'tote' learned as a delivery verb is one edit from 'tothe': "take the apple tothe kitchen" is
    still read by splitting 'tothe' into "to the" (a whole sentence), not as the verb 'tote' waiting
    for an argument (it read <delivery, -, kitchen> in the learning experiment before this)."""
    for who in ("bob", "carol"):
        learn_from_dialog(tmp_path, f"tote {who} a coke", Request("delivery", "coke", who))
    assert any(s.words == ("tote",) for s in read_learned(workspace_lexicon_dir(tmp_path)).statements)
    best = workspace_lexicon(tmp_path).parse("take the apple tothe kitchen").best
    assert best is not None and not best.skipped
    m = read_meaning(best.semantics)
    assert (m.task, m.item, m.room) == ("delivery", "apple", "kitchen")
