"""Learning in the agent: after a successful dialog the robot knows the user's words (default domain)."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path
from typing import Any

import pytest

from ccgparse.logic import parse_term
from dialog.experiments.demo import ScriptedUser
from dialog.agent import Agent
from dialog.learning import entity_constant, learn_from_dialog, request_meaning
from kb.request import Request
from lexicon.grammar import workspace_lexicon, workspace_lexicon_dir
from lexicon.learn import read_learned
from lexicon.pairs import PairStore
from lexicon.reading import read_meaning
from lexicon.writer import add_lexeme

PARAMS = {"solve_iterations": 2}


def _triple(workspace: Path, text: str) -> tuple[str | None, str | None, str | None]:
    best = workspace_lexicon(workspace).parse(text).best
    assert best is not None
    return read_meaning(best.semantics).triple()


# (first utterance, confirmed request, a new sentence with the learned word, its request)
SYNONYMS = [
    ("bring java to bob", Request("delivery", "coffee", "bob"), "deliver a java to carol", ("delivery", "coffee", "carol")),
    ("bring a soda to dave", Request("delivery", "coke", "dave"), "take the soda to ellen", ("delivery", "coke", "ellen")),
    ("ferry bob a coffee", Request("delivery", "coffee", "bob"), "ferry dave an apple", ("delivery", "apple", "dave")),
    ("haul carol a sandwich", Request("delivery", "sandwich", "carol"), "haul alice a coke", ("delivery", "coke", "alice")),
    ("bring coffee to the big boss", Request("delivery", "coffee", "alice"), "take an apple to the big boss", ("delivery", "apple", "alice")),
    ("usher me to dave", Request("guidance", None, "dave"), "please usher me to bob", ("guidance", None, "bob")),
]


@pytest.mark.parametrize("first, request_, probe, expected", SYNONYMS, ids=[s[0] for s in SYNONYMS])
def test_each_kind_of_new_word_is_kept_after_two_dialogs(
    tmp_path: Path, first: str, request_: Request, probe: str, expected: tuple[str | None, ...]
) -> None:
    """Entity synonyms (java, soda), verbs (ferry, haul, usher) and a multi-word name (big boss)
    are tentative after one confirmed dialog (not parsed yet), kept after a second one, and then
    understood in a new sentence."""
    assert _triple(tmp_path, probe) != expected
    report = learn_from_dialog(tmp_path, first, request_, None)
    assert report.tentative and not report.added and not report.problems
    assert _triple(tmp_path, probe) != expected
    report = learn_from_dialog(tmp_path, first, request_, None)
    assert report.added and not report.tentative and not report.problems
    assert {s.key for s in report.added} == {s.key for s in report.learned}
    assert _triple(tmp_path, probe) == expected


def test_the_pair_is_stored_with_its_transcript(tmp_path: Path) -> None:
    """learn_from_dialog stores (first utterance, request form, transcript reference) in WORKSPACE/pairs/."""
    learn_from_dialog(tmp_path, "bring java to bob", Request("delivery", "coffee", "bob"), tmp_path / "transcripts" / "t.jsonl")
    (pair,) = PairStore(tmp_path).load().pairs
    assert (pair.utterance, str(pair.meaning), pair.transcript) == (
        "bring java to bob",
        "(delivery:<it,<de,ta>> coffee:it bob:pe)",
        "transcripts/t.jsonl",
    )


@pytest.mark.parametrize(
    "request_, expected",
    [
        (Request("delivery", "coffee", "bob"), "(delivery:<it,<de,ta>> coffee:it bob:pe)"),
        (Request("guidance", None, "dave"), "(guidance:<th,ta> dave:pe)"),
    ],
)
def test_request_meaning_uses_the_lexicon_constants(tmp_path: Path, request_: Request, expected: str) -> None:
    """A request becomes the action applied to item and recipient, in the order of the action's type."""
    assert request_meaning(request_, workspace_lexicon(tmp_path)) == parse_term(expected)


def test_request_meaning_of_a_newly_added_person(tmp_path: Path) -> None:
    """A person the agent added to the lexicon (nate :: nate:pe) is typed from the lexicon."""
    add_lexeme(workspace_lexicon_dir(tmp_path), "nate", "nate", "pe")
    got = request_meaning(Request("delivery", "coke", "nate"), workspace_lexicon(tmp_path))
    assert got == parse_term("(delivery:<it,<de,ta>> coke:it nate:pe)")


@pytest.mark.parametrize(
    ("name", "slot", "expected"),
    [("lab", "recipient", "lab:ro"), ("bob", "recipient", "bob:pe"), ("coffee", "item", "coffee:it"),
     ("zed", "recipient", "zed:pe"), ("kumquat", "item", "kumquat:it")],
)
def test_an_entity_keeps_its_own_type_whatever_slot_names_it(tmp_path: Path, name: str, slot: str, expected: str) -> None:
    """A word taught for a known thing gets that thing's type: the lab named as a recipient stays a
    room (ro), never a person; a name the lexicon lacks takes the slot's type."""
    assert entity_constant(name, slot, workspace_lexicon(tmp_path)) == parse_term(expected)


def test_a_request_the_lexicon_cannot_express_is_reported_not_raised(tmp_path: Path) -> None:
    """An unknown task gives a report with a problem; nothing is stored or learned."""
    report = learn_from_dialog(tmp_path, "launch the rocket", Request("launch", "rocket", "bob"), None)
    assert report.problems and "launch" in report.problems[0] and not report.learned
    assert PairStore(tmp_path).load().pairs == ()


def test_a_corrupt_pair_store_is_reported_and_learning_goes_on(tmp_path: Path) -> None:
    """A bad line in the store shows up in the report as path:line, and the new pair is still learned."""
    store = PairStore(tmp_path)
    store.directory.mkdir(parents=True)
    store.path.write_text("{broken\n", encoding="utf-8")
    report = learn_from_dialog(tmp_path, "bring java to bob", Request("delivery", "coffee", "bob"), None)
    (problem,) = report.problems
    assert problem.startswith(f"{store.path}:1: not JSON") and problem.endswith("line skipped")
    assert [" ".join(s.words) for s in report.tentative] == ["java"]


def _devset() -> list[tuple[str, str | None, str | None, str | None, str | None, tuple[str, ...]]]:
    path = Path(__file__).with_name("test_lexicon_devset.py")
    spec = importlib.util.spec_from_file_location("_learning_devset", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return list(module.DEVSET)


def test_the_development_set_still_parses_after_learning(tmp_path: Path) -> None:
    """After learning (keeping) every synonym above, each development sentence still reads exactly as listed (100%)."""
    for first, request_, _, _ in SYNONYMS + SYNONYMS:
        learn_from_dialog(tmp_path, first, request_, None)
    assert len(read_learned(workspace_lexicon_dir(tmp_path)).statements) >= len(SYNONYMS)
    grammar = workspace_lexicon(tmp_path)
    wrong = []
    for text, task, item, recipient, answer, unknown in _devset():
        result = grammar.parse(text)
        m = read_meaning(result.best.semantics) if result.best else None
        if m is None or (m.task, m.item, m.recipient, m.answer) != (task, item, recipient, answer) or result.unknown_words != unknown:
            wrong.append(text)
    assert wrong == []


@pytest.fixture(scope="module")
def policies(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The default domain's solved dialog policy, solved once for this module."""
    ws = tmp_path_factory.mktemp("learning-template")
    Agent(ws, params=PARAMS)
    return ws / "policies"


def _dialog(workspace: Path, first: str, user: ScriptedUser) -> tuple[int, Request | None, Path | None, Any]:
    agent = Agent(workspace, seed=0, params={**PARAMS, "ask_new_words": False})
    agent.start()
    response = agent.respond(first)
    turns = 1
    while not response.done and turns < 30:
        response = agent.respond(user.answer(agent.pending))
        turns += 1
    return turns, response.request, agent.transcript_path, agent.learning


def test_after_two_learning_dialogs_the_same_request_needs_fewer_turns(tmp_path: Path, policies: Path) -> None:
    """'ferry bob a coffee': the first dialog leaves 'ferry' tentative (the line still does not
    parse), the second keeps it; then the utterance is read whole as all three slots and the robot
    reports no later, with the same request."""
    shutil.copytree(policies, tmp_path / "policies")
    user = ScriptedUser("delivery", "coffee", "bob")
    before, request_, transcript, report = _dialog(tmp_path, "ferry bob a coffee", user)
    assert request_ == Request("delivery", "coffee", "bob")
    assert {" ".join(s.words) for s in report.tentative} == {"ferry"} and report.added == ()
    assert PairStore(tmp_path).load().pairs[0].transcript == transcript.relative_to(tmp_path).as_posix()  # type: ignore[union-attr]
    assert workspace_lexicon(tmp_path).parse("ferry bob a coffee").partial
    second, again, _, report = _dialog(tmp_path, "ferry bob a coffee", user)
    assert again == request_ and {" ".join(s.words) for s in report.added} == {"ferry"}
    result = workspace_lexicon(tmp_path).parse("ferry bob a coffee")
    assert result.best is not None and not result.partial
    assert read_meaning(result.best.semantics).triple() == ("delivery", "coffee", "bob")
    after, again, _, _ = _dialog(tmp_path, "ferry bob a coffee", user)
    assert again == request_ and after <= before
