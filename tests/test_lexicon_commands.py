"""The development set of typed commands (tests/data/commands.tsv), row by row.

Each row is a command as people type it to the robot of the shipped default domain,
with the request it asks for, written by hand: the task, the item and the
destination ("me" when it is the speaker, "-" when the command leaves it open).
The best reading of each command must give exactly that request.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import lexicon
from lexicon.reading import read_meaning

DATA = Path(__file__).parent / "data" / "commands.tsv"


def _rows() -> list[tuple[str, str, str, str]]:
    rows = []
    lines = [line for line in DATA.read_text(encoding="utf-8").splitlines() if line.strip() and not line.startswith("#")]
    assert lines[0].split("\t") == ["text", "task", "item", "recipient"]
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split("\t")
        assert len(fields) == 4, f"{DATA.name}: row {number} has {len(fields)} fields: {line!r}"
        rows.append((fields[0], fields[1], fields[2], fields[3]))
    return rows


ROWS = _rows()


def _request(text: str) -> tuple[str, str, str]:
    result = lexicon.parse(text)
    assert result.best is not None, result.diagnosis
    m = read_meaning(result.best.semantics)
    recipient = m.recipient or ("me" if m.speaker else "-")
    return (m.task or "-", m.item or "-", recipient)


def test_the_set_is_large_and_covers_every_task() -> None:
    """At least 300 rows, with deliveries, navigation and guidance, and no row twice."""
    texts = [r[0] for r in ROWS]
    assert len(ROWS) >= 300 and len(set(texts)) == len(texts)
    assert {r[1] for r in ROWS} >= {"delivery", "navigation", "guidance", "-"}


@pytest.mark.parametrize("text, task, item, recipient", ROWS, ids=[r[0] for r in ROWS])
def test_command_reads_as_its_request(text: str, task: str, item: str, recipient: str) -> None:
    """The best reading of the command is the request written beside it."""
    assert _request(text) == (task, item, recipient)


@pytest.mark.parametrize(
    "text, typed, read_as",
    [
        ("bring coffe to alice", "coffe", "coffee"),
        ("bring a sand wich to alice", "sand wich", "sandwich"),
        ("take teh apple to dave", "teh", "the"),
    ],
)
def test_misspelled_commands_say_what_they_corrected(text: str, typed: str, read_as: str) -> None:
    """A command read through a correction names it; the corrected reading is not partial."""
    result = lexicon.parse(text)
    assert [(c.typed, c.read_as) for c in result.corrections] == [(typed, read_as)]
    assert not result.partial


def test_a_reading_that_leaves_out_a_word_is_partial() -> None:
    """'go to conference room 3516' is read without the number: the result says partial and which word."""
    result = lexicon.parse("go to conference room 3516")
    assert result.partial and result.skipped_words == ("3516",)
    assert _request("go to conference room 3516") == ("navigation", "-", "conference_room")


def test_a_similar_new_name_is_not_corrected_away() -> None:
    """'nate' is two edits from 'dave' (4 letters: one edit at most), so it stays unknown for the dialog."""
    result = lexicon.parse("bring coffee to nate")
    assert result.unknown_words == ("nate",) and result.corrections == ()
    assert _request("bring coffee to nate") == ("delivery", "coffee", "-")
