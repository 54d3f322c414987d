"""Safe names: identifiers and quoted strings made from any text; hostile names stay inert or are refused."""

from __future__ import annotations

import clingo
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kb import KBError, KnowledgeBase, UnsafeNameError, make_identifier, normalize_surface
from kb.names import MAX_NAME_LENGTH, is_identifier, quote_string, unquote_string

ITEMS = ("apple", "coffee", "coke", "hamburger", "sandwich")
TASKS = ("delivery", "guidance", "navigation")


@pytest.mark.parametrize(
    ("surface", "identifier"),
    [
        ("Nate", "nate"),
        ("Mary Jane", "mary_jane"),
        ("Mr. O'Neil", "mr_o_neil"),
        ("Zoë", "zoe"),
        ("José Núñez", "jose_nunez"),
        ("Straße", "strasse"),
        ("7up", "recipient_7up"),
        ("王", "u738b"),
        ("аlice", "u0430_lice"),  # the first letter is Cyrillic
        ("ａｌｉｃｅ", "alice_2"),  # fullwidth: NFKC makes it "alice", which is taken
        ("ALICE", "alice_2"),
        ("none", "none_2"),
        ("not", "not_2"),
        ("x" * 60, "x" * 40),
    ],
)
def test_identifier_table(surface: str, identifier: str) -> None:
    """Each surface name maps to the identifier worked out by hand from the rules in kb.names."""
    assert make_identifier(normalize_surface(surface), "recipient", {"alice"}) == identifier
    assert is_identifier(identifier)


def test_collisions_count_up_deterministically() -> None:
    """Three people called Nate (asked for with another=True) become nate, nate_2, nate_3, the same way every time."""
    kb = KnowledgeBase.in_memory()
    ids = [kb.add_entity("recipient", name, another=True).identifier for name in ("Nate", "nate", "NATE")]
    assert ids == ["nate", "nate_2", "nate_3"]
    assert kb.add_entity("item", "Nate", another=True).identifier == "nate_4"


@pytest.mark.parametrize(
    "text",
    ['plain', 'say "hi"', "back\\slash", 'both \\" mixed', "%", "trailing \\"],
)
def test_quote_roundtrip_through_clingo(text: str) -> None:
    """quote_string gives a literal that clingo reads back as the same string, and unquote_string inverts it."""
    literal = quote_string(text)
    assert clingo.parse_term(literal).string == text
    assert unquote_string(literal) == text


HOSTILE = [
    # (name, stored surface or None when refused, message fragment when refused)
    ("bob). item(x", "bob). item(x", None),
    ("x :- y", "x :- y", None),
    ('"quoted"', '"quoted"', None),
    ('a") . item(evil). name(evil, "', 'a") . item(evil). name(evil, "', None),
    ("back\\slash\\", "back\\slash\\", None),
    ("% comment", "% comment", None),
    ("alice\nitem(evil).", None, "a line break"),  # a name is one line of data
    ("Zo\te", None, "a tab"),  # a tab inside is a paste of two fields, not a space typed
    ("\tNate\u00a0 Smith\r\n", "Nate Smith", None),  # white space at the ends goes, spaces inside become one
    ('#include "/etc/passwd".', '#include "/etc/passwd".', None),
    ("#script (python) import os #end.", "#script (python) import os #end.", None),
    (":- recipient(X).", ":- recipient(X).", None),
    ("аnna", "аnna", None),  # a Cyrillic а: stored as typed (a look-alike of a known name is a duplicate, test_names_drift)
    ("ａｌｉｃｅ ｓｍｉｔｈ", "alice smith", None),  # NFKC; plain "alice" is a name the KB already has
    ("Robert'); DROP TABLE kb;--", "Robert'); DROP TABLE kb;--", None),
    ("", None, "empty"),
    ("   \n\t ", None, "empty"),
    ("!!!", None, "no letter or digit"),
    ("%", None, "no letter or digit"),
    ("x" * 10_000, None, "at most"),
    ("x" * (MAX_NAME_LENGTH + 1), None, "at most"),
    ("bob\x00", None, "control"),
    ("bob\u202e", None, "format"),
    ("zero\u200bwidth", None, "format"),
]


@pytest.mark.parametrize(("name", "stored", "fragment"), HOSTILE)
def test_hostile_names(name: str, stored: str | None, fragment: str | None) -> None:
    """A hostile name is stored as inert data (only its own atoms are new) or refused (nothing changes)."""
    kb = KnowledgeBase.in_memory()
    before = kb.answer_set()
    if stored is None:
        with pytest.raises(UnsafeNameError, match=fragment):
            kb.add_entity("recipient", name)
        assert isinstance(UnsafeNameError("x"), (KBError, ValueError))
        assert kb.answer_set() == before
        return
    entity = kb.add_entity("recipient", name)
    ident = entity.identifier
    assert entity.surface == stored and is_identifier(ident)
    # the new person is a destination of each of the three tasks: one delivery per item, one
    # guidance and one navigation (requests.lp: destination_kind(T, recipient) for all three)
    expected = {
        f"recipient({ident})",
        f"name({ident},{clingo.String(stored)})",
        f"entity(recipient,{ident})",
        f"request(guidance,none,{ident})",
        f"request(navigation,none,{ident})",
    } | {f"request(delivery,{item},{ident})" for item in ITEMS} | {f"destination({task},{ident})" for task in TASKS}
    after = kb.answer_set()
    assert after - before == expected
    assert before <= after
    assert kb.surface(ident) == stored
    # the stored text reads back to the same knowledge base
    reread = KnowledgeBase.in_memory({path.rsplit("/", 1)[1]: text for path, text in kb.sources().items()})
    assert reread == kb


def test_hostile_names_in_a_workspace_roundtrip(tmp_path) -> None:
    """Every accepted hostile name survives the entity file: a reload gives an equal KB."""
    kb = KnowledgeBase(tmp_path)
    for name, stored, _ in HOSTILE:
        if stored is not None:
            kb.add_entity("item", name)
    again = KnowledgeBase(tmp_path)
    assert again == kb
    assert sorted(e.surface for e in again.entities("item") if e.identifier not in ITEMS) == sorted(
        s for _, s, _ in HOSTILE if s is not None
    )


def test_remove_entity_removes_its_requests() -> None:
    """Removing a person removes exactly the requests that involve them."""
    kb = KnowledgeBase.in_memory()
    before = set(kb.requests())
    removed = kb.remove_entity("bob")
    assert removed.identifier == "bob" and "bob" not in kb.recipients()
    assert before - set(kb.requests()) == {r for r in before if r.recipient == "bob"}
    # 4 people + 4 rooms are left as destinations: 5 items x 8 deliveries, 8 guidance, 8 navigation
    assert len(kb.requests()) == 5 * 8 + 8 + 8
    assert kb.roles("bob") == ()


def test_rename_surface_keeps_identifier() -> None:
    """rename_entity with a new surface form changes name/2 only."""
    kb = KnowledgeBase.in_memory()
    requests = kb.requests()
    entity = kb.rename_entity("bob", "Robert")
    assert entity.identifier == "bob" and kb.surface("bob") == "Robert"
    assert kb.requests() == requests


def test_rename_identifier_requests_follow() -> None:
    """rename_entity with a new identifier moves every request of the old one to the new one."""
    kb = KnowledgeBase.in_memory()
    kb.rename_entity("coke", new_identifier="cola")
    assert "coke" not in kb.items() and kb.surface("cola") == "coke"
    destinations = {"alice", "bob", "carol", "dave", "ellen", "conference_room", "kitchen", "lab", "office"}
    assert {r.recipient for r in kb.requests() if r.item == "cola"} == destinations
    assert not any(r.item == "coke" for r in kb.requests())
    with pytest.raises(UnsafeNameError, match="already used"):
        kb.rename_entity("cola", new_identifier="alice")
    with pytest.raises(UnsafeNameError, match="not an identifier"):
        kb.rename_entity("cola", new_identifier="Cola). item(x")


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(max_size=40), st.sampled_from(("task", "item", "recipient", "room")))
def test_any_text_is_refused_or_becomes_exactly_two_facts(text: str, kind: str) -> None:
    """For any text: refused, or its entity line is exactly kind(id) and name(id, surface) to clingo, and reads back."""
    from kb import Entity
    from kb._store import parse_entities, render_entities

    try:
        surface = normalize_surface(text)
    except UnsafeNameError:
        return
    identifier = make_identifier(surface, kind, set())
    assert is_identifier(identifier)
    entity = Entity(kind, identifier, surface)
    line = entity.facts()
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], line)
    ctl.ground([("base", [])])
    atoms = sorted(str(a.symbol) for a in ctl.symbolic_atoms)
    assert atoms == sorted([f"{kind}({identifier})", f"name({identifier},{clingo.String(surface)})"])
    assert parse_entities(render_entities((entity,)), "domain.lp") == (entity,)
