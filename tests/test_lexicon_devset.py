"""The issue's development set: every sentence parses, with the default domain, to the listed request."""

from __future__ import annotations

import pytest

import lexicon
from lexicon.reading import read_meaning

# text -> (task, item, recipient, answer, unknown words); "-" in the issue is None here.
DEVSET: list[tuple[str, str | None, str | None, str | None, str | None, tuple[str, ...]]] = [
    ("bring coffee to alice", "delivery", "coffee", "alice", None, ()),
    ("please bring a coffee to alice", "delivery", "coffee", "alice", None, ()),
    ("bring alice a coffee", "delivery", "coffee", "alice", None, ()),
    ("can you bring the sandwich to bob", "delivery", "sandwich", "bob", None, ()),
    ("deliver a hamburger to carol please", "delivery", "hamburger", "carol", None, ()),
    ("take the coke to dave", "delivery", "coke", "dave", None, ()),
    ("get ellen an apple", "delivery", "apple", "ellen", None, ()),
    ("i want you to bring an apple to bob", "delivery", "apple", "bob", None, ()),
    ("bring a coffee for carol", "delivery", "coffee", "carol", None, ()),
    ("could you please deliver coffee to ellen", "delivery", "coffee", "ellen", None, ()),
    ("take me to alice", "guidance", None, "alice", None, ()),
    ("please guide me to bob", "guidance", None, "bob", None, ()),
    ("bring coffee to alice right now", "delivery", "coffee", "alice", None, ()),
    ("coffee", None, "coffee", None, None, ()),
    ("a sandwich", None, "sandwich", None, None, ()),
    ("it is for dave", None, None, "dave", None, ()),
    ("for dave", None, None, "dave", None, ()),
    ("dave", None, None, "dave", None, ()),
    ("yes", None, None, None, "yes", ()),
    ("yeah", None, None, None, "yes", ()),
    ("sure", None, None, None, "yes", ()),
    ("correct", None, None, None, "yes", ()),
    ("no", None, None, None, "no", ()),
    ("nope", None, None, None, "no", ()),
    ("no it is not", None, None, None, "no", ()),
    ("bring pop to nate", "delivery", None, None, None, ("pop", "nate")),
]


@pytest.mark.parametrize("text, task, item, recipient, answer, unknown", DEVSET, ids=[row[0] for row in DEVSET])
def test_devset_sentence_reads_as_listed(
    text: str, task: str | None, item: str | None, recipient: str | None, answer: str | None, unknown: tuple[str, ...]
) -> None:
    """The best reading of each development sentence gives exactly the listed request / answer."""
    result = lexicon.parse(text)
    assert result.best is not None, result.diagnosis
    meaning = read_meaning(result.best.semantics)
    assert (meaning.task, meaning.item, meaning.recipient, meaning.answer) == (task, item, recipient, answer)
    assert result.unknown_words == unknown
    assert set(unknown) <= set(result.skipped_words)


@pytest.mark.parametrize("text", [row[0] for row in DEVSET if not row[5]])
def test_devset_sentence_uses_every_word(text: str) -> None:
    """Sentences made of known words are parsed without skipping any of them."""
    result = lexicon.parse(text)
    assert result.best is not None and result.best.skipped == ()


@pytest.mark.parametrize(
    "text",
    [
        "bring coffee to alice",
        "take the coke to dave",
        "take me to alice",
        "no it is not",
        "it is for dave",
    ],
)
def test_devset_best_meaning_is_the_only_full_reading(text: str) -> None:
    """Without skips, the sentence has exactly one meaning: type checking rules out the others
    (e.g. 'take the coke' cannot be guidance, whose object must be the speaker)."""
    result = lexicon.parse(text, n=50)
    full = {str(r.semantics) for r in result.readings if not r.skipped}
    assert len(full) == 1, full


def test_correction_reads_as_no_and_recipient() -> None:
    """'no it is for bob' is a no with the right recipient."""
    meaning = read_meaning(lexicon.parse("no it is for bob").best.semantics)  # type: ignore[union-attr]
    assert (meaning.answer, meaning.recipient, meaning.task) == ("no", "bob", None)


def test_room_guidance_and_multiword_room() -> None:
    """'take me to the conference room' is guidance to the multi-word room conference_room, its destination."""
    meaning = read_meaning(lexicon.parse("take me to the conference room").best.semantics)  # type: ignore[union-attr]
    assert (meaning.task, meaning.room, meaning.recipient) == ("guidance", "conference_room", "conference_room")


def test_get_me_names_the_speaker() -> None:
    """'get me a coffee' is a delivery of coffee to the speaker, who is no KB recipient."""
    meaning = read_meaning(lexicon.parse("get me a coffee").best.semantics)  # type: ignore[union-attr]
    assert (meaning.task, meaning.item, meaning.recipient, meaning.speaker) == ("delivery", "coffee", None, True)


def test_seventeen_token_command() -> None:
    """The benchmark's 17-token command parses, using every word, to the delivery it asks for."""
    result = lexicon.parse("i want you to bring a coffee from the kitchen to alice in the conference room please")
    assert len(result.tokens) == 17 and result.best is not None and not result.best.skipped
    meaning = read_meaning(result.best.semantics)
    assert (meaning.task, meaning.item, meaning.recipient, meaning.room) == ("delivery", "coffee", "alice", "kitchen")


@pytest.mark.parametrize(
    "text, answer, recipient, item",
    [
        ("yes please", "yes", None, None),
        ("no, bob", "no", "bob", None),
        ("no the sandwich", "no", None, "sandwich"),
        ("it's for bob", None, "bob", None),
        ("it's coffee", None, None, "coffee"),
        ("it is the coke", None, None, "coke"),
    ],
)
def test_common_short_answers(text: str, answer: str | None, recipient: str | None, item: str | None) -> None:
    """Short answers people give to the robot's questions read as the answer and entity they name."""
    result = lexicon.parse(text)
    assert result.best is not None and not result.best.skipped
    m = read_meaning(result.best.semantics)
    assert (m.answer, m.recipient, m.item, m.task) == (answer, recipient, item, None)
