"""Tasks as data (carries_item/1, destination_kind/2, one general rule) and roles (role/2) in the KB."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

import grammars
from kb import (
    KBSyntaxError,
    KnowledgeBase,
    NotEditableError,
    Request,
    Role,
    TaskSpec,
    UnknownEntityError,
    UnsafeNameError,
    normalize_role_phrase,
)
from kb import cli

ITEMS = ("apple", "coffee", "coke", "hamburger", "sandwich")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
ROOMS = ("conference_room", "kitchen", "lab", "office")


def _texts(**extra: str) -> dict[str, str]:
    texts = grammars.domain_files(".lp")
    texts.update({f"{name}.lp": text for name, text in extra.items()})
    return texts


def _reloaded(kb: KnowledgeBase) -> KnowledgeBase:
    return KnowledgeBase.in_memory({path.rsplit("/", 1)[1]: text for path, text in kb.sources().items()})


# --------------------------------------------------------------------------- tasks


def test_shipped_tasks_are_described_by_facts() -> None:
    """delivery carries an item, guidance and navigation do not; all three go to people and rooms."""
    kb = KnowledgeBase.in_memory()
    assert kb.task_specs() == (
        TaskSpec("delivery", True, ("recipient", "room")),
        TaskSpec("guidance", False, ("recipient", "room")),
        TaskSpec("navigation", False, ("recipient", "room")),
    )
    assert kb.surface("navigation") == "navigation"
    assert kb.task_warnings() == ()


def test_navigation_requests() -> None:
    """navigation has one request per person and per room, with no item: "go to dave", "walk to the lab"."""
    kb = KnowledgeBase.in_memory()
    navigation = {r for r in kb.requests() if r.task == "navigation"}
    assert navigation == {Request("navigation", None, d) for d in PEOPLE + ROOMS}
    assert kb.validate(Request("navigation", None, "dave")) and kb.validate(Request("navigation", None, "lab"))


def test_a_workspace_task_from_facts_alone() -> None:
    """A user file with a task's facts adds its requests with no code change: cleaning goes to rooms only,
    watering carries an item to rooms only; the shipped requests stay as they were."""
    shipped = set(KnowledgeBase.in_memory().requests())
    kb = KnowledgeBase.in_memory(
        _texts(
            mine='task(cleaning). name(cleaning, "cleaning"). destination_kind(cleaning, room).\n'
            'task(watering). name(watering, "watering"). carries_item(watering). destination_kind(watering, room).\n'
        )
    )
    added = set(kb.requests()) - shipped
    assert added == {Request("cleaning", None, r) for r in ROOMS} | {Request("watering", i, r) for i in ITEMS for r in ROOMS}
    assert set(kb.requests()) >= shipped
    assert kb.task_spec("watering") == TaskSpec("watering", True, ("room",))
    reason = kb.validate(Request("cleaning", None, "bob")).reasons
    assert reason == ("task `cleaning` does not go to a recipient (`bob`); it goes to a room",)


def test_a_task_can_stop_going_to_rooms() -> None:
    """Excluding rooms for delivery in a user file leaves deliveries to people only (45 -> 25)."""
    kb = KnowledgeBase.in_memory(_texts(people_only="excluded(delivery, I, R) :- item(I), room(R).\n"))
    deliveries = [r for r in kb.requests() if r.task == "delivery"]
    assert len(deliveries) == 5 * 5 and all(r.recipient in PEOPLE for r in deliveries)
    assert "excluded by a rule" in kb.validate(Request("delivery", "coffee", "kitchen")).reasons[0]


def test_new_people_and_rooms_stay_incremental_and_exact() -> None:
    """Adding a person, a room, a task and a role grounds incrementally and equals a full reload."""
    kb = KnowledgeBase.in_memory()
    kb.add_entity("recipient", "Nate")
    kb.add_entity("room", "Library")
    kb.add_role("nate", "night porter")
    assert kb.incremental
    kb.add_entity("task", "Errand")
    fresh = _reloaded(kb)
    assert fresh == kb and fresh.requests() == kb.requests()
    assert Request("navigation", None, "library") in kb.requests() and Request("delivery", "apple", "nate") in kb.requests()


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        ("task(errand).\n", "task `errand` has no destination_kind/2 fact"),
        ("task(errand). destination_kind(errand, recipients).\n", "`recipients` is not an entity kind"),
    ],
)
def test_task_warnings(extra: str, fragment: str) -> None:
    """A task with no destination kind, or a misspelt kind, is a warning (clingo sees nothing wrong)."""
    kb = KnowledgeBase.in_memory(_texts(mine=extra))
    assert not [r for r in kb.requests() if r.task == "errand"]
    (warning,) = kb.task_warnings()
    assert fragment in warning


def test_task_spec_of_an_unknown_task() -> None:
    """task_spec names the missing task."""
    with pytest.raises(UnknownEntityError, match="no task `dance`"):
        KnowledgeBase.in_memory().task_spec("dance")


# --------------------------------------------------------------------------- roles


def test_shipped_roles() -> None:
    """The default domain ships two roles: Bob is the lab supervisor, Carol the PR director."""
    assert KnowledgeBase.in_memory().roles() == (
        Role("bob", "lab_supervisor", "lab supervisor"),
        Role("carol", "pr_director", "PR director"),
    )


def test_add_role_persists_and_follows_the_person(tmp_path: Path) -> None:
    """A role survives a reload, follows a new identifier of its person and goes with the person."""
    kb = KnowledgeBase(tmp_path)
    role = kb.add_role("dave", "night porter")
    assert role == Role("dave", "night_porter", "night porter")
    assert "role(dave, night_porter). name(night_porter, \"night porter\")." in (tmp_path / "kb" / "domain.lp").read_text()
    assert KnowledgeBase(tmp_path) == kb and KnowledgeBase(tmp_path).roles("dave") == (role,)
    kb.rename_entity("dave", new_identifier="david")
    assert KnowledgeBase(tmp_path).roles("david") == (Role("david", "night_porter", "night porter"),)
    kb.remove_entity("david")
    assert KnowledgeBase(tmp_path).roles() == KnowledgeBase.in_memory().roles()


def test_a_shared_role_and_an_idempotent_add() -> None:
    """Two people may share a role (same identifier); adding a role twice changes nothing."""
    kb = KnowledgeBase.in_memory()
    shared = kb.add_role("alice", "Lab Supervisor")
    assert shared == Role("alice", "lab_supervisor", "lab supervisor")
    text = kb.sources()["<memory>/domain.lp"]
    assert kb.add_role("alice", "lab supervisor") == shared
    assert kb.sources()["<memory>/domain.lp"] == text
    assert [r.person for r in kb.roles() if r.identifier == "lab_supervisor"] == ["alice", "bob"]


def test_role_identifiers_never_collide() -> None:
    """A role gets an identifier no entity has, and an entity none a role has."""
    kb = KnowledgeBase.in_memory()
    assert kb.add_role("dave", "kitchen porter").identifier == "kitchen_porter"
    assert kb.add_entity("recipient", "Kitchen Porter").identifier == "kitchen_porter_2"
    kb.add_entity("item", "Tea Lady")
    assert kb.add_role("ellen", "tea lady").identifier == "tea_lady_2"


def test_remove_role() -> None:
    """remove_role takes the role by phrase (any case) or identifier; a missing role is named."""
    kb = KnowledgeBase.in_memory()
    assert kb.remove_role("bob", "Lab Supervisor") == Role("bob", "lab_supervisor", "lab supervisor")
    assert kb.remove_role("carol", "pr_director").phrase == "PR director"
    assert kb.roles() == ()
    with pytest.raises(UnknownEntityError, match="no role"):
        kb.remove_role("bob", "lab supervisor")


def test_a_role_from_a_user_file_is_not_editable() -> None:
    """Roles of user files are roles too, but removing them is for that file."""
    kb = KnowledgeBase.in_memory(_texts(mine='role(dave, porter). name(porter, "porter").\n'))
    assert Role("dave", "porter", "porter") in kb.roles()
    with pytest.raises(NotEditableError, match="another .lp file"):
        kb.remove_role("dave", "porter")


HOSTILE_PHRASES = [
    # (phrase, fragment): refused by the KB before anything is written
    ('boss). recipient(evil', "letters, spaces"),
    ('a") . item(evil). name(evil, "', "letters, spaces"),
    ("x :- y", "letters, spaces"),
    ("boss :: evil:pe", "letters, spaces"),
    ("% comment", "letters, spaces"),
    ("#include x", "letters, spaces"),
    ("boss\nrecipient(evil).", "a line break"),
    ("back\\slash", "letters, spaces"),
    ("007", "letters, spaces"),
    ("boss_man", "letters, spaces"),
    ("-boss", "letters, spaces"),
    ("co--pilot", "letters, spaces"),
    ("", "empty"),
    ("bob\u202e", "format"),
    ("one two three four five six", "at most 5 are allowed"),
    ("x" * 61, "at most 60"),
]


@pytest.mark.parametrize(("phrase", "fragment"), HOSTILE_PHRASES)
def test_hostile_role_phrases_are_refused(phrase: str, fragment: str) -> None:
    """A phrase that is ASP or lexicon syntax, or not letters, is refused and the answer set stays the same."""
    kb = KnowledgeBase.in_memory()
    before = kb.answer_set()
    with pytest.raises(UnsafeNameError, match=fragment):
        kb.add_role("dave", phrase)
    assert kb.answer_set() == before


@pytest.mark.parametrize(
    ("phrase", "stored"),
    [("lab supervisor", "lab supervisor"), ("\t PR  Director \n", "PR Director"), ("co-pilot", "co-pilot"), ("Ärztin", "Ärztin")],
)
def test_role_phrases_accepted(phrase: str, stored: str) -> None:
    """Letters (any script), single spaces and inner hyphens are a role phrase; white space at the ends
    goes and spaces inside are collapsed (a tab inside is refused, as in a name: test_kb_names)."""
    assert normalize_role_phrase(phrase) == stored


def test_roles_only_for_people() -> None:
    """An item or a room has no role; nor has an identifier the KB does not know."""
    kb = KnowledgeBase.in_memory()
    with pytest.raises(UnknownEntityError, match="`kitchen` is a room, not a person"):
        kb.add_role("kitchen", "porter")
    with pytest.raises(UnknownEntityError, match="no person `zed`"):
        kb.add_role("zed", "porter")


@pytest.mark.parametrize(
    ("line", "fragment"),
    [
        ('role(bob, boss). name(boss, "the boss!").', "not a role phrase"),
        ('role(bob, boss). name(chief, "boss").', "name/2 names `chief`"),
        ('role(bob, coffee). name(coffee, "coffee").', "also an entity"),
        ('role(bob, boss). name(boss, "boss").\nrole(bob, boss). name(boss, "boss").', "already given on line"),
        ('role(bob, boss). name(boss, "boss").\nrole(dave, boss). name(boss, "chief").', "is 'boss' on line"),
        ("role(bob, boss) :- x.", "expected one entity per line"),
    ],
)
def test_bad_role_lines_in_the_entity_file(line: str, fragment: str) -> None:
    """domain.lp's role lines are checked like its entity lines: path:line:col and what is wrong."""
    texts = _texts()
    texts["domain.lp"] = texts["domain.lp"] + line + "\n"
    with pytest.raises(KBSyntaxError, match=fragment):
        KnowledgeBase.in_memory(texts)


def test_a_role_line_without_name_reads_its_identifier() -> None:
    """`role(dave, night_porter).` alone is the role "night porter"."""
    texts = _texts()
    texts["domain.lp"] += "role(dave, night_porter).\n"
    assert Role("dave", "night_porter", "night porter") in KnowledgeBase.in_memory(texts).roles()


# --------------------------------------------------------------------------- command line


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="ccgdialog")
    cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return int(args.func(args))


def test_kb_tasks_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb tasks` says what each task takes, as text and JSON."""
    assert _run(["kb", "--workspace", str(tmp_path), "tasks"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "delivery: an item; to a recipient or room",
        "guidance: no item; to a recipient or room",
        "navigation: no item; to a recipient or room",
    ]
    assert _run(["kb", "--workspace", str(tmp_path), "tasks", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)[2] == {"task": "navigation", "carries_item": False, "destination_kinds": ["recipient", "room"]}


def test_kb_role_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb add role`, `kb list role`, `kb remove role`; without the lexicon hook the add says no word was written."""
    ws = str(tmp_path)
    assert _run(["kb", "--workspace", ws, "add", "role", "dave", "night porter"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("added role night_porter (night porter) of dave") and "no lexicon word written" in out
    assert _run(["kb", "--workspace", ws, "add", "role", "dave", "Night Porter"]) == 0
    assert "dave already has the role night_porter" in capsys.readouterr().out
    assert _run(["kb", "--workspace", ws, "list", "role", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert {"kind": "role", "person": "dave", "identifier": "night_porter", "phrase": "night porter"} in listed
    assert _run(["kb", "--workspace", ws, "remove", "role", "dave", "night porter"]) == 0
    assert "lexicon forget" in capsys.readouterr().out
    assert KnowledgeBase(ws).roles("dave") == ()


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["add", "role", "dave"], "needs the person and the phrase"),
        (["add", "role", "dave", "x). item(y"], "letters, spaces"),
        (["add", "role", "coffee", "porter"], "is an item, not a person"),
        (["add", "item", "tea", "cake"], "takes one name"),
        (["remove", "role", "dave", "porter"], "has no role"),
        (["remove", "bob", "extra"], "takes one identifier"),
    ],
)
def test_kb_role_command_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str) -> None:
    """A refused role command is one error line and exit status 1."""
    assert _run(["kb", *argv, "--workspace", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ccgdialog kb: error: ") and fragment in err[0]


def test_kb_check_warns_about_a_task_without_destinations(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb add task` alone gives a task with no request, and `kb check` says so."""
    assert _run(["kb", "--workspace", str(tmp_path), "add", "task", "errand"]) == 0
    capsys.readouterr()
    assert _run(["kb", "--workspace", str(tmp_path), "check"]) == 0
    out = capsys.readouterr().out
    assert "task `errand` has no destination_kind/2 fact" in out and out.rstrip().endswith("63 requests")
