"""The shipped default domain, the request space derived by ASP, validation and queries."""

from __future__ import annotations

import pytest

from kb import Entity, Identifier, KnowledgeBase, Request, Term, UnknownEntityError, UnknownKindError

ITEMS = ("apple", "coffee", "coke", "hamburger", "sandwich")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
ROOMS = ("conference_room", "kitchen", "lab", "office")
#: Every destination in request order: people and rooms sort together by identifier.
DESTINATIONS = tuple(sorted(PEOPLE + ROOMS))


def _shipped_texts() -> dict[str, str]:
    import grammars

    return grammars.domain_files(".lp")


def test_default_domain_entities() -> None:
    """The default domain holds the tasks, items, people and rooms of DESIGN.md, under those identifiers."""
    kb = KnowledgeBase.in_memory()
    assert kb.tasks() == ("delivery", "guidance", "navigation")
    assert kb.items() == ITEMS
    assert kb.recipients() == PEOPLE
    assert kb.rooms() == ROOMS
    # 5 items x (5 people + 4 rooms) deliveries, 9 guidance, 9 navigation
    assert kb.counts() == {"task": 3, "item": 5, "recipient": 5, "room": 4, "roles": 2, "requests": 5 * 9 + 9 + 9}
    assert len(kb) == 17


def test_default_requests_sorted_and_complete() -> None:
    """requests() is every delivery (item x person or room), every guidance and every navigation (no item, to a
    person or room), in (task, item, recipient) order."""
    expected = [Request("delivery", i, d) for i in ITEMS for d in DESTINATIONS]
    expected += [Request(task, None, d) for task in ("guidance", "navigation") for d in DESTINATIONS]
    assert list(KnowledgeBase.in_memory().requests()) == expected


def test_entities_sorted_with_surface_forms() -> None:
    """entities(kind) is sorted by identifier and carries the name/2 surface form."""
    kb = KnowledgeBase.in_memory()
    assert kb.entities("recipient")[0] == Entity("recipient", "alice", "Alice")
    assert kb.entities("room")[0] == Entity("room", "conference_room", "conference room")
    assert kb.surface("conference_room") == "conference room"
    assert [e.kind for e in kb.entities()][:4] == ["task", "task", "task", "item"]


def test_unknown_kind_and_entity() -> None:
    """An unknown kind or identifier raises an error naming it."""
    kb = KnowledgeBase.in_memory()
    with pytest.raises(UnknownKindError, match="vehicle"):
        kb.entities("vehicle")
    with pytest.raises(UnknownEntityError, match="nobody"):
        kb.surface("nobody")


@pytest.mark.parametrize(
    ("request_", "fragments"),
    [
        (Request("delivery", "coffee", "alice"), ()),
        (Request("guidance", None, "bob"), ()),
        (Request("delivery", "pizza", "alice"), ("unknown item `pizza`",)),
        (Request("delivery", "coffee", "kitchen"), ()),
        (Request("navigation", None, "dave"), ()),
        (Request("navigation", None, "lab"), ()),
        (Request("guidance", None, "conference_room"), ()),
        (Request("delivery", "coffee", "nate"), ("unknown recipient or room `nate` (no fact recipient(nate) or room(nate))",)),
        (Request("guidance", "coffee", "bob"), ("task `guidance` takes no item",)),
        (Request("navigation", "coffee", "lab"), ("task `navigation` takes no item",)),
        (Request("delivery", None, "bob"), ("task `delivery` needs an item",)),
        (Request("dance", None, "bob"), ("unknown task `dance`",)),
        (Request("dance", None, "zed"), ("unknown task `dance`", "unknown destination `zed`")),
        (Request("delivery", "kitchen", "alice"), ("unknown item `kitchen`",)),
        (Request("delivery", "coffee", "apple"), ("task `delivery` does not go to an item (`apple`); it goes to a recipient or room",)),
        (Request("navigation", None, None), ("task `navigation` needs a destination",)),
        (Request("delivery", "pizza", "nate"), ("unknown item `pizza`", "unknown recipient or room `nate`")),
    ],
)
def test_validate_table(request_: Request, fragments: tuple[str, ...]) -> None:
    """validate() accepts the derived requests and names every missing fact of the others."""
    result = KnowledgeBase.in_memory().validate(request_)
    assert bool(result) is (not fragments)
    assert len(result.reasons) == len(fragments)
    for reason, fragment in zip(result.reasons, fragments):
        assert fragment in reason


def test_adding_a_person_adds_exactly_their_requests() -> None:
    """A new recipient adds one delivery per item, one guidance and one navigation, and changes no other request."""
    kb = KnowledgeBase.in_memory()
    before = set(kb.requests())
    nate = kb.add_entity("recipient", "Nate")
    after = set(kb.requests())
    assert before <= after
    assert after - before == {Request("delivery", i, "nate") for i in ITEMS} | {
        Request("guidance", None, "nate"),
        Request("navigation", None, "nate"),
    }
    assert nate == Entity("recipient", "nate", "Nate")
    assert kb.validate(Request("delivery", "coke", "nate"))


def test_adding_an_item_adds_one_delivery_per_person() -> None:
    """A new item adds a delivery to each of the nine destinations and nothing else; a new room is a
    destination of every task: one delivery per item, one guidance, one navigation."""
    kb = KnowledgeBase.in_memory()
    before = set(kb.requests())
    kb.add_entity("item", "Juice")
    assert set(kb.requests()) - before == {Request("delivery", "juice", d) for d in DESTINATIONS}
    with_juice = set(kb.requests())
    kb.add_entity("room", "Library")
    assert set(kb.requests()) - with_juice == {Request("delivery", i, "library") for i in (*ITEMS, "juice")} | {
        Request("guidance", None, "library"),
        Request("navigation", None, "library"),
    }
    # 6 items x 10 destinations + 10 guidance + 10 navigation
    assert len(kb.requests()) == 6 * 10 + 10 + 10


def test_user_rules_restrict_guidance() -> None:
    """A user file with offices and a rule excluding guidance to people without one changes requests()."""
    texts = _shipped_texts()
    texts["offices.lp"] = (
        "office(alice, lab). office(bob, office).\n"
        "has_office(R) :- office(R, _).\n"
        "excluded(guidance, none, R) :- recipient(R), not has_office(R).\n"
    )
    kb = KnowledgeBase.in_memory(texts)
    guidance = [r for r in kb.requests() if r.task == "guidance"]
    assert guidance == [Request("guidance", None, d) for d in DESTINATIONS if d in ("alice", "bob") or d in ROOMS]
    # 45 deliveries, guidance to alice, bob and the 4 rooms, 9 navigation
    assert len(kb.requests()) == 45 + 6 + 9
    kb.add_entity("recipient", "Nate")
    assert Request("guidance", None, "nate") not in kb.requests()
    # nate adds 5 deliveries and a navigation, no guidance
    assert len(kb.requests()) == 45 + 6 + 9 + 5 + 1
    reason = kb.validate(Request("guidance", None, "nate")).reasons[0]
    assert "excluded by a rule" in reason
    assert kb.atoms("office") == ((Identifier("alice"), Identifier("lab")), (Identifier("bob"), Identifier("office")))


def test_user_item_classes_derive_requests() -> None:
    """A user rule may derive items from classes: drink(X) facts make X an item and a delivery target."""
    texts = _shipped_texts()
    texts["drinks.lp"] = "drink(tea). drink(juice).\nitem(X) :- drink(X).\n"
    kb = KnowledgeBase.in_memory(texts)
    assert kb.items() == ("apple", "coffee", "coke", "hamburger", "juice", "sandwich", "tea")
    # 7 items x 9 destinations + 9 guidance + 9 navigation
    assert len(kb.requests()) == 7 * 9 + 9 + 9


def test_a_new_task_has_requests_only_where_its_facts_send_it() -> None:
    """A task added at run time has no request until a user file gives it a destination kind; it carries
    no item unless a user file says carries_item(T)."""
    kb = KnowledgeBase.in_memory()
    kb.add_entity("task", "Fetch")
    assert not [r for r in kb.requests() if r.task == "fetch"]
    assert "task `fetch` has no destination kind" in kb.validate(Request("fetch", None, "bob")).reasons[0]
    texts = {path.rsplit("/", 1)[1]: text for path, text in kb.sources().items()}
    texts["fetch.lp"] = "destination_kind(fetch, recipient).\n"
    kb = KnowledgeBase.in_memory(texts)
    assert {r for r in kb.requests() if r.task == "fetch"} == {Request("fetch", None, p) for p in PEOPLE}


def test_atoms_typed_values() -> None:
    """atoms() converts numbers, strings, constants, tuples and compound terms to Python values."""
    texts = _shipped_texts()
    texts["facts.lp"] = 'weight(coffee, 250). label(coffee, "hot \\"drink\\""). pair((a, 1)). at(f(x, -3)).\n'
    kb = KnowledgeBase.in_memory(texts)
    assert kb.atoms("weight") == ((Identifier("coffee"), 250),)
    (label,) = kb.atoms("label", 2)
    assert label == ("coffee", 'hot "drink"') and isinstance(label[0], Identifier) and not isinstance(label[1], Identifier)
    assert kb.atoms("pair") == (((Identifier("a"), 1),),)
    assert kb.atoms("at") == ((Term("f", (Identifier("x"), -3)),),)
    assert kb.atoms("nothing") == ()
    assert len(kb.atoms("request", 3)) == 63


def test_synthetic_domain() -> None:
    """synthetic(n, m) builds n items, m people and n*m deliveries, with guidance when asked for."""
    kb = KnowledgeBase.synthetic(4, 3)
    assert kb.items() == ("item_1", "item_2", "item_3", "item_4")
    assert kb.recipients() == ("person_1", "person_2", "person_3")
    assert len(kb.requests()) == 12
    assert kb.workspace is None
    both = KnowledgeBase.synthetic(2, 2, tasks=("delivery", "guidance"), n_rooms=1)
    # 2 items x (2 people + 1 room) deliveries, 3 guidance
    assert len(both.requests()) == 2 * 3 + 3 and both.rooms() == ("room_1",)


def test_in_memory_touches_no_disk(tmp_path, monkeypatch) -> None:
    """An in-memory KB writes nothing: not to the default workspace, not to the current directory."""
    import os

    monkeypatch.setenv("CCGDIALOG_WORKSPACE", str(tmp_path / "ws"))
    monkeypatch.chdir(tmp_path)
    kb = KnowledgeBase.synthetic(3, 3)
    kb.add_entity("recipient", "Nate")
    kb.remove_entity("item_1")
    kb.rename_entity("person_2", "Pat")
    assert os.listdir(tmp_path) == []


def test_equality_and_fingerprint() -> None:
    """Two KBs with the same program are equal and share a fingerprint; a change makes them differ."""
    first, second = KnowledgeBase.in_memory(), KnowledgeBase.in_memory()
    assert first == second and first.fingerprint() == second.fingerprint()
    second.add_entity("item", "tea")
    assert first != second and first.fingerprint() != second.fingerprint()


def test_user_file_in_workspace_takes_part(tmp_path) -> None:
    """A .lp file dropped into WORKSPACE/kb/ joins the program on the next load."""
    KnowledgeBase(tmp_path)
    (tmp_path / "kb" / "offices.lp").write_text(
        "office(alice, lab).\nexcluded(guidance, none, R) :- recipient(R), not office(R, _).\n", encoding="utf-8"
    )
    kb = KnowledgeBase(tmp_path)
    assert [r for r in kb.requests() if r.task == "guidance"] == [Request("guidance", None, d) for d in DESTINATIONS if d in ("alice", *ROOMS)]
    # 45 deliveries, guidance to alice and the 4 rooms, 9 navigation
    assert len(kb.requests()) == 45 + 5 + 9
