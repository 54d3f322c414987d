"""The learning experiment's own commands (tests/data/learning_commands.tsv): format, labels and split.

The file is read by the experiment's one reader (:func:`dialog.experiments.learning.read_commands`); the
expectations here come from the file's own header and from the shipped domain: every label names a task
or an entity of the default knowledge base, every new word is labelled with a value of its own row's
request, each word can be learned from the training half (a statement needs two dialogs before the robot
trusts it) and tested on the other half, and the controls stay few.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

import lexicon
from dialog.experiments.learning import CommandFileError, LabelledCommand, read_commands
from kb import KnowledgeBase
from lexicon.reading import read_meaning

DATA = Path(__file__).parent / "data" / "learning_commands.tsv"
ROWS = read_commands(DATA)
HEADER = "text\ttask\titem\trecipient\twords\tkind\thalf\n"


@pytest.fixture(scope="module")
def domain(tmp_path_factory: pytest.TempPathFactory) -> dict[str, frozenset[str]]:
    """The default domain's tasks, items, people and rooms, from a fresh knowledge base."""
    kb = KnowledgeBase(tmp_path_factory.mktemp("ws"))
    return {
        "tasks": frozenset(kb.tasks()),
        "items": frozenset(kb.items()),
        "people": frozenset(kb.recipients()),
        "rooms": frozenset(kb.rooms()),
    }


def _words(rows: tuple[LabelledCommand, ...], half: str | None = None) -> Counter[tuple[str, str]]:
    return Counter(w for r in rows if half is None or r.half == half for w in r.words)


def test_the_file_is_large_and_covers_every_task() -> None:
    """At least 240 commands, every one in a half, deliveries, navigation and guidance all present."""
    assert len(ROWS) >= 240
    assert {r.half for r in ROWS} == {"train", "test"}
    assert {r.task for r in ROWS} == {"delivery", "navigation", "guidance"}


def test_every_request_names_the_domain(domain: dict[str, frozenset[str]]) -> None:
    """Tasks, items and recipients are identifiers of the default KB; a delivery has an item, the others
    none; every request says where (a person, a room or the speaker)."""
    places = domain["people"] | domain["rooms"] | {"me"}
    for r in ROWS:
        assert r.task in domain["tasks"], r
        assert (r.item in domain["items"]) if r.task == "delivery" else (r.item == "-"), r
        assert r.recipient in places, r


def test_every_word_label_is_a_value_of_its_own_request(domain: dict[str, frozenset[str]]) -> None:
    """A verb's label is its row's task; a name's label is its row's item or recipient (so the label is
    what the confirmed dialog shows), and a phrase means one value throughout the file."""
    meaning: dict[str, str] = {}
    for r in ROWS:
        for phrase, value in r.words:
            if value in domain["tasks"]:
                assert value == r.task, r
            else:
                assert value in (r.item, r.recipient), r
            assert meaning.setdefault(phrase, value) == value, f"{phrase!r} means {meaning[phrase]} and {value}"


def test_every_word_can_be_learned_and_tested() -> None:
    """Each new word is in at least three commands: at least two in the training half, one in the test half."""
    train, test = _words(ROWS, "train"), _words(ROWS, "test")
    for word, n in _words(ROWS).items():
        assert n >= 3 and train[word] >= 2 and test[word] >= 1, (word, train[word], test[word])


def test_the_halves_are_about_even() -> None:
    """The split is in two: neither half has less than a third of the commands."""
    n_test = sum(r.half == "test" for r in ROWS)
    assert len(ROWS) / 3 <= n_test <= 2 * len(ROWS) / 3


def test_controls_are_at_most_a_tenth_and_carry_no_new_word() -> None:
    """Controls (phrasings the grammar reads) are at most 10% of the rows and teach nothing."""
    controls = [r for r in ROWS if r.control]
    assert 0 < len(controls) <= len(ROWS) / 10
    assert all(not r.words for r in controls)


@pytest.mark.parametrize("row", [r for r in ROWS if r.control], ids=[r.text for r in ROWS if r.control])
def test_a_control_reads_as_its_request_today(row: LabelledCommand) -> None:
    """The shipped grammar's best reading of a control is its request (what makes it a control)."""
    best = lexicon.parse(row.text).best
    assert best is not None
    m = read_meaning(best.semantics)
    assert (m.task or "-", m.item or "-", m.recipient or ("me" if m.speaker else "-")) == row.label


#: (file text, fragment of the message) for each mistake the reader must name.
BAD_FILES = [
    ("text\ttask\n", "expected a header"),
    ("text\ttask\titem\trecipient\thalf\n", "expected a header"),
    (HEADER + "scoot to the lab\tnavigation\t-\tlab\tscoot=navigation\tnew\n", "expected 7 tab-separated fields"),
    (HEADER + "scoot to the lab\tnavigation\t\tlab\tscoot=navigation\tnew\ttrain\n", "a field is empty"),
    (HEADER + "scoot to the lab\tnavigation\t-\tlab\tscoot\tnew\ttrain\n", "expected words as phrase=value"),
    (HEADER + "scoot to the lab\tnavigation\t-\tlab\tzip=navigation\tnew\ttrain\n", "is not in the text"),
    (HEADER + "scoot to the lab\tnavigation\t-\tlab\tscoot=navigation\told\ttrain\n", "expected kind new or control"),
    (HEADER + "scoot to the lab\tnavigation\t-\tlab\tscoot=navigation\tnew\tdev\n", "expected half train or test"),
    (HEADER + "go to the lab\tnavigation\t-\tlab\t-\tcontrol\ttrain\ngo to the lab\tnavigation\t-\tlab\t-\tcontrol\ttest\n",
     "is already line"),
    ("# only a comment\n", "no header line"),
]


@pytest.mark.parametrize("text, message", BAD_FILES, ids=[m for _, m in BAD_FILES])
def test_a_bad_command_file_is_named_with_its_line(tmp_path: Path, text: str, message: str) -> None:
    """Each mistake gives a message with the file and the line, never a traceback from inside."""
    path = tmp_path / "bad.tsv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(CommandFileError, match=message) as info:
        read_commands(path)
    assert str(info.value).startswith(str(path))


def test_the_development_set_reads_with_the_same_reader() -> None:
    """tests/data/commands.tsv (four columns) reads too: one reader for both files, no half, no words."""
    rows = read_commands(Path(__file__).parent / "data" / "commands.tsv")
    assert len(rows) >= 300 and all(r.half is None and not r.words and not r.control for r in rows)
