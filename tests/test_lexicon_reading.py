"""Reading requests, answers and entities off logical forms by constant types."""

from __future__ import annotations

import pytest

from ccgparse.logic import Constant, TypeHierarchy, parse_term, parse_type
from lexicon.reading import Meaning, read_meaning

# logical form -> (task, item, recipient, answer, entity, room, speaker)
SHAPES: list[tuple[str, tuple[object, ...]]] = [
    ("(delivery:<it,<pe,ta>> coffee:it alice:pe)", ("delivery", "coffee", "alice", None, None, None, False)),
    ("(guidance:<th,ta> bob:pe)", ("guidance", None, "bob", None, None, None, False)),
    ("(guidance:<th,ta> kitchen:ro)", ("guidance", None, "kitchen", None, None, "kitchen", False)),
    ("(navigation:<de,ta> kitchen:ro)", ("navigation", None, "kitchen", None, None, "kitchen", False)),
    ("(delivery:<it,<de,ta>> coffee:it lab:ro)", ("delivery", "coffee", "lab", None, None, "lab", False)),
    # a partial request still waiting for its arguments ("bring" alone)
    ("(lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))", ("delivery", None, None, None, None, None, False)),
    ("(lambda $0:pe (delivery:<it,<pe,ta>> coffee:it $0))", ("delivery", "coffee", None, None, None, None, False)),
    ("(delivery:<it,<pe,ta>> coffee:it me:sp)", ("delivery", "coffee", None, None, None, None, True)),
    ("coffee:it", (None, "coffee", None, None, "coffee:it", None, False)),
    ("dave:pe", (None, None, "dave", None, "dave:pe", None, False)),
    ("lab:ro", (None, None, "lab", None, "lab:ro", "lab", False)),
    # pronouns mean what the utterance names of their kind; placeholders fill nothing
    (
        "(mention:<ta,<th,ta>> (delivery:<it,<de,ta>> sandwich:it that_person:ap) alice:pe)",
        ("delivery", "sandwich", "alice", None, None, None, False),
    ),
    (
        "(mention:<ta,<th,ta>> (delivery:<it,<de,ta>> that_item:ai me:sp) hamburger:it)",
        ("delivery", "hamburger", None, None, None, None, True),
    ),
    ("(delivery:<it,<de,ta>> that_item:ai bob:pe)", ("delivery", None, "bob", None, None, None, False)),
    ("(delivery:<it,<de,ta>> something:ui someone:up)", ("delivery", None, None, None, None, None, False)),
    ("(delivery:<it,<de,ta>> coffee:it somewhere:ud)", ("delivery", "coffee", None, None, None, None, False)),
    # the speaker's request names another person only as context: it stays the speaker's
    (
        "(mention:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it me:sp) alice:pe)",
        ("delivery", "coffee", None, None, None, None, True),
    ),
    # an answer that describes one thing is that thing
    ("(owned_by:<it,<pe,it>> coffee:it alice:pe)", (None, "coffee", None, None, "coffee:it", None, False)),
    ("yes:yn", (None, None, None, "yes", None, None, False)),
    ("no:yn", (None, None, None, "no", None, None, False)),
    ("(and no:yn bob:pe)", (None, None, "bob", "no", "bob:pe", None, False)),
    ("(lambda $0:rf bob:pe)", (None, None, "bob", None, "bob:pe", None, False)),
    # a coordination: the first of each role wins
    (
        "(and (delivery:<it,<pe,ta>> coffee:it alice:pe) (delivery:<it,<pe,ta>> coke:it bob:pe))",
        ("delivery", "coffee", "alice", None, None, None, False),
    ),
    # locations said about the item and the person keep the request readable
    (
        "(delivery:<it,<pe,ta>> (from:<it,<ro,it>> coffee:it kitchen:ro) (in:<pe,<ro,pe>> alice:pe lab:ro))",
        ("delivery", "coffee", "alice", None, None, "kitchen", False),
    ),
    # a task without an item, with an item mentioned ("take a coffee to my friend"): the item is said
    (
        "(lambda $0:de (mention:<ta,<th,ta>> (navigation:<de,ta> $0) coffee:it))",
        ("navigation", "coffee", None, None, None, None, False),
    ),
    ("(navigation:<de,ta> lab:ro)", ("navigation", None, "lab", None, None, "lab", False)),
    # constants of no role read as nothing
    ("pronoun:rf", (None, None, None, None, None, None, False)),
    ("(lambda $0:ta $0)", (None, None, None, None, None, None, False)),
    ("(want:<pe,t> alice:pe)", (None, None, "alice", None, "alice:pe", None, False)),
]


@pytest.mark.parametrize("text, expected", SHAPES, ids=[s[0] for s in SHAPES])
def test_read_meaning_of_each_shape(text: str, expected: tuple[object, ...]) -> None:
    """Every LF shape of the domain reads into the expected fields."""
    m = read_meaning(parse_term(text))
    entity = str(m.entity) if m.entity is not None else None
    assert (m.task, m.item, m.recipient, m.answer, entity, m.room, m.speaker) == expected


def test_learned_subtype_reads_by_hierarchy() -> None:
    """With a hierarchy where drink < it, a drink constant is an item."""
    h = TypeHierarchy.from_text("th < e\nob < th\nit < ob\ndrink < it\npe < th\nta < e\n")
    m = read_meaning(parse_term("(delivery:<it,<pe,ta>> juice:drink nate:pe)"), h)
    assert (m.task, m.item, m.recipient) == ("delivery", "juice", "nate")


def test_entity_is_the_typed_constant() -> None:
    """The entity of a short answer keeps its type, for the dialog's slot choice."""
    assert read_meaning(parse_term("bob:pe")).entity == Constant("bob", parse_type("pe"))


def test_meaning_prints_as_request() -> None:
    """A Meaning prints as <task, item, recipient>, '-' for a missing slot."""
    assert str(Meaning("guidance", None, "bob")) == "<guidance, -, bob>"
    assert str(Meaning(answer="no", recipient="bob")) == "<-, -, bob> no"
    assert str(Meaning()) == "-" and Meaning().empty


def test_not_a_term_is_a_type_error() -> None:
    """read_meaning refuses a non-term with TypeError."""
    with pytest.raises(TypeError):
        read_meaning("coffee:it")  # type: ignore[arg-type]
