"""How people send the robot somewhere, name the item twice and correct themselves, read by the shipped grammar.

Each row is an utterance with the request it asks for, worked out from the sentence itself (what a
person who says it wants), not from the parser's output: the task, the item, and the destination
("me" when it is the speaker, "-" when the sentence leaves the slot open or makes no request). Every
word of these sentences is a word of the grammar, so the best reading must read all of them, through
no typo correction. Rows in ``MUST_NOT_MISREAD`` guard against a reading that is wrong in a way the
phenomenon invites (an owner phrase read as a delivery, a ruled-out value read as the correction).
The section "going somewhere, the item named twice, self-corrections" of ``tests/data/commands.tsv``
holds rows of these tables, so the development set keeps them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import lexicon
from ccgparse.logic import AtomicType, Constant, parse_term
from dialog.manager import Reword
from dialog.model import build_dialog_model
from dialog.observe import interpret
from kb.request import Request
from lexicon.reading import read_meaning

Row = tuple[str, str, str, str]

# verbs of going, "goto", a dropped "to", being in a place
GOING: list[Row] = [
    ("rush to the kitchen", "navigation", "-", "kitchen"),
    ("hurry over to the lab", "navigation", "-", "lab"),
    ("dash to bob's office", "navigation", "-", "bob"),
    ("race to the conference room", "navigation", "-", "conference_room"),
    ("swing by the kitchen", "navigation", "-", "kitchen"),
    ("stop by alice's office", "navigation", "-", "alice"),
    ("drop by the lab", "navigation", "-", "lab"),
    ("pass by the conference room", "navigation", "-", "conference_room"),
    ("check on ellen", "navigation", "-", "ellen"),
    ("go check on dave", "navigation", "-", "dave"),
    ("pay a visit to carol", "navigation", "-", "carol"),
    ("proceed to the office", "navigation", "-", "office"),
    ("make your way to the kitchen please", "navigation", "-", "kitchen"),
    ("could you travel over to the lab", "navigation", "-", "lab"),
    ("stop at the kitchen", "navigation", "-", "kitchen"),
    ("wander over to ellen's desk", "navigation", "-", "ellen"),
    ("roll to the lab", "navigation", "-", "lab"),
    ("goto the lab", "navigation", "-", "lab"),
    ("goto bob's office", "navigation", "-", "bob"),
    ("please goto the kitchen", "navigation", "-", "kitchen"),
    ("go the kitchen", "navigation", "-", "kitchen"),
    # the one who gets it is the recipient
    ("could alice get a cup of coffee", "delivery", "coffee", "alice"),
    ("can dave get a sandwich please", "delivery", "sandwich", "dave"),
    # a verb of going with an object carries it there
    ("zip a coke over to carol", "delivery", "coke", "carol"),
    ("rush the coffee to bob", "delivery", "coffee", "bob"),
    ("race a sandwich to ellen", "delivery", "sandwich", "ellen"),
    ("zip to the kitchen", "navigation", "-", "kitchen"),
    ("head the lab", "navigation", "-", "lab"),
    ("go the conference room", "navigation", "-", "conference_room"),
    ("can you go the lab please", "navigation", "-", "lab"),
    ("be in the lab", "navigation", "-", "lab"),
    ("please be in the kitchen", "navigation", "-", "kitchen"),
    ("be at carol's office", "navigation", "-", "carol"),
    ("wait in the conference room", "navigation", "-", "conference_room"),
    ("go inside the kitchen", "navigation", "-", "kitchen"),
    ("get inside the lab", "navigation", "-", "lab"),
    ("go into the conference room", "navigation", "-", "conference_room"),
    ("get into the office", "navigation", "-", "office"),
    ("i need you in the lab", "navigation", "-", "lab"),
    ("step into the kitchen", "navigation", "-", "kitchen"),
    ("stay in the lab", "navigation", "-", "lab"),
    ("head on over to the lab", "navigation", "-", "lab"),
    ("get yourself to the kitchen", "navigation", "-", "kitchen"),
    ("go to the lab and wait there", "navigation", "-", "lab"),
    ("swing by bob's office and give him a coffee", "delivery", "coffee", "bob"),
    ("stop by the kitchen and get a coke for alice", "delivery", "coke", "alice"),
]

# offices named by their owner (the owner is where the robot goes), clipped room names
OWNERS: list[Row] = [
    ("go to the office that belongs to bob", "navigation", "-", "bob"),
    ("go to the office owned by alice", "navigation", "-", "alice"),
    ("go to the room where carol works", "navigation", "-", "carol"),
    ("go to the place where dave sits", "navigation", "-", "dave"),
    ("go to bob's room", "navigation", "-", "bob"),
    ("go to alice's desk", "navigation", "-", "alice"),
    ("go to ellen's place", "navigation", "-", "ellen"),
    ("go to the office of bob", "navigation", "-", "bob"),
    ("head to the office bob works in", "navigation", "-", "bob"),
    ("take me to the office owned by alice", "guidance", "-", "alice"),
    ("bring a coffee to the office that belongs to carol", "delivery", "coffee", "carol"),
    ("take the apple to the desk where dave sits", "delivery", "apple", "dave"),
    ("go to the office which belongs to ellen", "navigation", "-", "ellen"),
    ("go to the room of carol", "navigation", "-", "carol"),
    ("go to bob's", "navigation", "-", "bob"),
    ("visit the office that dave uses", "navigation", "-", "dave"),
    ("go to the desk belonging to alice", "navigation", "-", "alice"),
    ("go to conference", "navigation", "-", "conference_room"),
    ("go to the conference", "navigation", "-", "conference_room"),
    ("take me to the conf room", "guidance", "-", "conference_room"),
    ("bring a coke to the meeting room", "delivery", "coke", "conference_room"),
    ("go to the kitchenette", "navigation", "-", "kitchen"),
    ("bring coffee to the conference", "delivery", "coffee", "conference_room"),
]

# a remark after the request changes nothing in it
REMARKS: list[Row] = [
    ("go to the lab, thanks", "navigation", "-", "lab"),
    ("go to the kitchen, i will wait here", "navigation", "-", "kitchen"),
    ("head to bob's office, he is expecting you", "navigation", "-", "bob"),
    ("bring a coffee to alice, she is expecting you", "delivery", "coffee", "alice"),
    ("go to the lab, no rush", "navigation", "-", "lab"),
    ("take a sandwich to dave, thanks a lot", "delivery", "sandwich", "dave"),
    ("go to carol's office, she knows you are coming", "navigation", "-", "carol"),
    ("bring me a coke, i'll be here", "delivery", "coke", "me"),
    ("take the apple to ellen, it's urgent", "delivery", "apple", "ellen"),
    ("go to the conference room, see you there", "navigation", "-", "conference_room"),
]

# the item named a second time ("some", "one", "a cup", "it")
SECOND_MENTION: list[Row] = [
    ("i need some coffee, could you get me some", "delivery", "coffee", "me"),
    ("look for the apple and bring it to me", "delivery", "apple", "me"),
    ("find a coke and take it to bob", "delivery", "coke", "bob"),
    ("there is coffee in the kitchen, get some for alice", "delivery", "coffee", "alice"),
    ("grab a sandwich, then bring it to carol", "delivery", "sandwich", "carol"),
    ("search for a hamburger and give it to dave", "delivery", "hamburger", "dave"),
    ("buy a coke and bring it to ellen", "delivery", "coke", "ellen"),
    ("there's coffee in the kitchen, bring me a cup", "delivery", "coffee", "me"),
    ("alice wants a sandwich, could you bring her one", "delivery", "sandwich", "alice"),
    ("we'll need some coffee, please bring some to the lab", "delivery", "coffee", "lab"),
    ("i'd really like a coke, could you get me one", "delivery", "coke", "me"),
]

# self-corrections inside one line: the later value replaces the earlier one of its slot
CORRECTIONS: list[Row] = [
    ("Could you bring Alice a coffee? No wait, a coke", "delivery", "coke", "alice"),
    ("bring coffee to bob, i mean alice", "delivery", "coffee", "alice"),
    ("take a coke to carol, actually to dave", "delivery", "coke", "dave"),
    ("go to the lab, sorry, the kitchen", "navigation", "-", "kitchen"),
    ("bring alice a coffee, no wait, make that a sandwich", "delivery", "sandwich", "alice"),
    ("bring a coffee to bob. actually make that a coke", "delivery", "coke", "bob"),
    ("take me to the kitchen, i mean the lab", "guidance", "-", "lab"),
    ("bring a hamburger to dave, or rather to ellen", "delivery", "hamburger", "ellen"),
    ("get bob an apple, oh sorry, i meant a coke", "delivery", "coke", "bob"),
    ("go to the lab, no wait, go to the kitchen", "navigation", "-", "kitchen"),
    ("bring coffee to bob, no wait, bring it to alice", "delivery", "coffee", "alice"),
    ("bring the coffee to the kitchen, i mean to bob", "delivery", "coffee", "bob"),
    ("bring me a sandwich, no, an apple", "delivery", "apple", "me"),
    ("take a coke to alice, no wait, to carol, i mean dave", "delivery", "coke", "dave"),
    ("deliver a coffee to ellen, make it a coke", "delivery", "coke", "ellen"),
]

# wishes with an adverb or a contraction ("i'd" is the tokens "i d", "we'll" is "we ll")
WISHES: list[Row] = [
    ("i'd really like a hamburger", "delivery", "hamburger", "me"),
    ("i'd really love a coke", "delivery", "coke", "me"),
    ("we'll need a coffee for bob", "delivery", "coffee", "bob"),
    ("i would really like a sandwich", "delivery", "sandwich", "me"),
    ("i'd just love an apple", "delivery", "apple", "me"),
    ("i'd honestly like a coffee", "delivery", "coffee", "me"),
    ("i really need a coke", "delivery", "coke", "me"),
    ("alice would really love a hamburger", "delivery", "hamburger", "alice"),
    ("i just want a coffee", "delivery", "coffee", "me"),
    ("i'd like a coffee", "delivery", "coffee", "me"),
    ("i'd really appreciate a coffee", "delivery", "coffee", "me"),
    ("honestly i just want a coke", "delivery", "coke", "me"),
    ("i'll need a sandwich", "delivery", "sandwich", "me"),
]

# each of these invites a wrong reading, named in its comment
MUST_NOT_MISREAD: list[Row] = [
    ("the office that belongs to bob", "-", "-", "bob"),  # no delivery: it names a place, no request
    ("the room where carol works", "-", "-", "carol"),  # the person, not a room called "room"
    ("bring a coke to bob, not alice", "delivery", "coke", "bob"),  # "not alice" rules alice out
    ("bring coffee to alice instead of bob", "delivery", "coffee", "alice"),  # so does "instead of bob"
    ("take the coke to the kitchen, not the lab", "delivery", "coke", "kitchen"),
    ("bring alice's coffee to bob", "delivery", "coffee", "bob"),  # alice owns the coffee, bob gets it
    ("bring a coffee, i will wait here", "delivery", "coffee", "-"),  # "i will wait here" is no destination
    ("go to the lab, he is expecting you", "navigation", "-", "lab"),  # "he" is nobody the request names
    ("bring coffee to bob, i mean", "delivery", "coffee", "bob"),  # a correction that says nothing new
    ("take the coffee that belongs to alice to bob", "delivery", "coffee", "bob"),  # alice owns it, bob gets it
    ("bring me the coffee owned by bob", "delivery", "coffee", "me"),
]

ROWS: list[Row] = GOING + OWNERS + REMARKS + SECOND_MENTION + CORRECTIONS + WISHES + MUST_NOT_MISREAD

DEVSET = Path(__file__).parent / "data" / "commands.tsv"
DEVSET_SECTION = "# going somewhere, the item named twice, self-corrections"


def _request(text: str) -> tuple[str, str, str]:
    result = lexicon.parse(text)
    assert result.best is not None, result.diagnosis
    m = read_meaning(result.best.semantics)
    return (m.task or "-", m.item or "-", m.recipient or ("me" if m.speaker else "-"))


def test_the_tables_are_large_and_have_no_row_twice() -> None:
    """At least 80 rows over the phenomena, no utterance twice."""
    texts = [row[0] for row in ROWS]
    assert len(ROWS) >= 80 and len(set(texts)) == len(texts)


@pytest.mark.parametrize("text, task, item, recipient", ROWS, ids=[row[0] for row in ROWS])
def test_utterance_reads_as_its_request(text: str, task: str, item: str, recipient: str) -> None:
    """The best reading is the request written beside the utterance."""
    assert _request(text) == (task, item, recipient)


@pytest.mark.parametrize("text", [row[0] for row in ROWS if not row[0].endswith("i mean")])
def test_every_word_is_read(text: str) -> None:
    """The best reading reads every word, none through a typo correction: no unknown word, no stray
    "d" of "i'd", no correction word left over (the ``i mean`` row with nothing after it is the
    exception: its last words correct nothing, so they may be left out)."""
    result = lexicon.parse(text)
    assert result.best is not None
    assert (result.unknown_words, result.skipped_words, result.corrections) == ((), (), ())


@pytest.mark.parametrize(
    "text, owner",
    [
        ("the office owned by alice", "alice"),
        ("the office that belongs to bob", "bob"),
        ("the room where carol works", "carol"),
        ("the office dave works in", "dave"),
        ("the desk belonging to ellen", "ellen"),
    ],
)
def test_an_owner_phrase_means_the_person(text: str, owner: str) -> None:
    """An office named by its owner means the owner, typed as a person (``alice:pe``), never a room
    or the office itself."""
    result = lexicon.parse(text)
    assert result.best is not None and not result.best.skipped
    assert result.best.semantics == Constant(owner, AtomicType("pe"))


@pytest.mark.parametrize(
    "text",
    ["i'd really like a hamburger", "i'd really love a coke", "we'll need a coffee for bob", "we'd love a coffee"],
)
def test_a_contraction_leaves_no_stray_letter(text: str) -> None:
    """The clitic of a contraction ("d", "ll") is read with its wish, never left over as a word the
    dialog could take for a name."""
    result = lexicon.parse(text)
    clitics = {"d", "ll"}
    assert not clitics & set(result.unknown_words) and not clitics & set(result.skipped_words)


# answers with a correction word: (text, answer, entity), what the person answers
ANSWERS: list[tuple[str, str | None, str | None]] = [
    ("no wait", "no", None),  # still a no: the correction words take nothing
    ("no no", "no", None),
    ("no, bob", "no", "bob:pe"),
    ("no, not alice", "no", None),  # alice is ruled out, not given
    ("it is for bob, i mean alice", None, "alice:pe"),  # the answer corrected in the same line
    ("it is for bob, actually for carol", None, "carol:pe"),
    ("it's coffee, no wait, a coke", None, "coke:it"),
]


@pytest.mark.parametrize("text, answer, entity", ANSWERS, ids=[row[0] for row in ANSWERS])
def test_an_answer_with_a_correction_word_reads_as_meant(text: str, answer: str | None, entity: str | None) -> None:
    """A correction word alone never outscores the answer it comes with ("no wait" is a no), and an
    answer corrected in the same line is the later one."""
    result = lexicon.parse(text)
    assert result.best is not None
    m = read_meaning(result.best.semantics)
    assert (m.task, m.answer, str(m.entity) if m.entity else None) == (None, answer, entity)


# (logical form, (task, item, recipient, room, speaker)) worked out from what the correction says
READER: list[tuple[str, tuple[str | None, str | None, str | None, str | None, bool]]] = [
    # an item replaces the item
    ("(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it alice:pe) coke:it)",
     ("delivery", "coke", "alice", None, False)),
    # a person replaces the person
    ("(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it bob:pe) alice:pe)",
     ("delivery", "coffee", "alice", None, False)),
    # a room replaces a room, and is the room
    ("(instead:<ta,<th,ta>> (navigation:<de,ta> lab:ro) kitchen:ro)", ("navigation", None, "kitchen", "kitchen", False)),
    # a person replaces a room: the room the request named goes with it
    ("(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it kitchen:ro) bob:pe)",
     ("delivery", "coffee", "bob", None, False)),
    # the speaker replaces a person
    ("(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it bob:pe) me:sp)", ("delivery", "coffee", None, None, True)),
    # a person replaces the speaker
    ("(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it me:sp) dave:pe)", ("delivery", "coffee", "dave", None, False)),
    # two corrections: the last said (outermost) wins
    ("(instead:<ta,<th,ta>> (instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coke:it alice:pe) carol:pe) dave:pe)",
     ("delivery", "coke", "dave", None, False)),
    # the request said again replaces the request; its "it" still means the item said first
    ("(instead:<ta,<ta,ta>> (delivery:<it,<de,ta>> coffee:it bob:pe) (delivery:<it,<de,ta>> that_item:ai alice:pe))",
     ("delivery", "coffee", "alice", None, False)),
    ("(instead:<ta,<ta,ta>> (navigation:<de,ta> lab:ro) (guidance:<th,ta> carol:pe))", ("guidance", None, "carol", None, False)),
    # a correction inside a mention: the item of "find a coke and take it to bob, i mean dave"
    ("(mention:<ta,<th,ta>> (instead:<ta,<th,ta>> (delivery:<it,<de,ta>> that_item:ai bob:pe) dave:pe) coke:it)",
     ("delivery", "coke", "dave", None, False)),
    # an open placeholder corrects nothing
    ("(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it bob:pe) someone:up)", ("delivery", "coffee", "bob", None, False)),
]


@pytest.mark.parametrize("term, expected", READER, ids=[row[0] for row in READER])
def test_reader_applies_self_corrections(term: str, expected: tuple) -> None:
    """read_meaning applies each (instead ...) of a logical form to the request it corrects."""
    m = read_meaning(parse_term(term))
    assert (m.task, m.item, m.recipient, m.room, m.speaker) == expected


ITEMS = ("coffee", "coke", "hamburger", "sandwich", "apple")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
MODEL = build_dialog_model([Request("delivery", i, p) for i in ITEMS for p in PEOPLE])


@pytest.mark.parametrize(
    "text, said, corrected",
    [
        ("Could you bring Alice a coffee? No wait, a coke", ("item", "coffee"), ("item", "coke")),
        ("bring coffee to bob, i mean alice", ("recipient", "bob"), ("recipient", "alice")),
        ("take a coke to carol, actually to dave", ("recipient", "carol"), ("recipient", "dave")),
    ],
)
def test_the_dialog_observes_the_corrected_value(text: str, said: tuple[str, str], corrected: tuple[str, str]) -> None:
    """dialog.observe reads the corrected request: it observes the value said last and never the
    one the person took back."""
    out = interpret(Reword(True), lexicon.parse(text), MODEL, np.random.default_rng(0))
    observed = {MODEL.pomdp.observations[o.observation] for o in out.observations}
    value = MODEL.pomdp.observations
    assert value[MODEL.value_observation(*corrected)] in observed
    assert value[MODEL.value_observation(*said)] not in observed


def _devset_section() -> list[Row]:
    lines = DEVSET.read_text(encoding="utf-8").splitlines()
    start = lines.index(DEVSET_SECTION) + 1
    rows = []
    for line in lines[start:]:
        if line.startswith("# "):
            break
        if line.strip():
            text, task, item, recipient = line.split("\t")
            rows.append((text, task, item, recipient))
    return rows


def test_the_development_set_keeps_these_rows() -> None:
    """The development set's section of these phenomena has at least 40 rows, each one a row of
    these tables with the same request."""
    section = _devset_section()
    table = {row[0]: row for row in ROWS}
    assert len(section) >= 40
    assert [row for row in section if table.get(row[0]) != row] == []
