"""The agent learns new ways to refer to known things from its own dialogs (issue 7 in the agent)."""

from __future__ import annotations

from pathlib import Path

import pytest

from dialog import Agent
from dialog.agent import Response
from kb import Request
from lexicon import workspace_lexicon
from lexicon.reading import read_meaning

PARAMS = {"policy": "report"}


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """A fresh workspace."""
    return tmp_path / "ws"


def _talk(agent: Agent, answers: dict[str, str], first: str, max_turns: int = 20) -> Response:
    """Answer each question by the kind of action asked, until the dialog ends."""
    agent.start()
    response = agent.respond(first)
    for _ in range(max_turns):
        if response.done:
            return response
        kind = response.action.split("-")[0]
        slot = response.action.split("-")[1] if "-" in response.action else ""
        if kind == "report":
            line = "yes"  # "I will bring the coffee to bob. Is that right?"
        elif kind == "ask":
            line = answers[slot]
        elif kind == "confirm":
            value = response.action.split("-", 2)[2]
            line = "yes" if value in answers.values() or value == answers.get("task") else "no"
        else:
            # asked to reword, the user says it again; asked for a name, the thing they meant
            line = answers.get(slot, first)
        response = agent.respond(line)
    raise AssertionError("the dialog did not end")


def test_a_reported_dialog_teaches_the_unknown_words_of_its_first_request(workspace: Path) -> None:
    """"ferry java for bob" (ferry and java unknown) ends as <delivery, coffee, bob>; afterwards both words parse."""
    before = workspace_lexicon(workspace).parse("ferry java for bob")
    assert set(before.unknown_words) == {"ferry", "java"}
    agent = Agent(workspace, params=PARAMS)
    response = _talk(agent, {"task": "bring it", "item": "coffee", "recipient": "bob"}, "ferry java for bob")
    assert response.request == Request("delivery", "coffee", "bob")
    learned_words = " ".join(response.words_learned)
    assert "java" in learned_words and "ferry" in learned_words
    after = workspace_lexicon(workspace).parse("ferry java for bob")
    assert after.unknown_words == ()
    meaning = read_meaning(after.best.semantics)
    assert (meaning.task, meaning.item, meaning.recipient) == ("delivery", "coffee", "bob")


def test_learning_can_be_switched_off(workspace: Path) -> None:
    """With learn_words false the lexicon and the pair store stay as they were."""
    agent = Agent(workspace, params={**PARAMS, "learn_words": False})
    response = _talk(agent, {"task": "bring it", "item": "coffee", "recipient": "bob"}, "ferry java for bob")
    assert response.done and response.words_learned == ()
    assert set(workspace_lexicon(workspace).parse("ferry java for bob").unknown_words) == {"ferry", "java"}
    assert not (workspace / "pairs").exists() or not any((workspace / "pairs").iterdir())


def test_an_entity_the_kb_knows_without_a_word_gets_its_word(workspace: Path) -> None:
    """A KB entity with no lexicon word (a crash between the two writes, or `kb add`) is named on start."""
    from kb import KnowledgeBase

    KnowledgeBase(workspace).add_entity("recipient", "Mary Ann")
    assert set(workspace_lexicon(workspace).parse("bring coffee to mary ann").unknown_words) == {"mary", "ann"}
    agent = Agent(workspace, params=PARAMS)
    assert agent.repaired == ("mary_ann",)
    result = workspace_lexicon(workspace).parse("bring coffee to mary ann")
    assert result.unknown_words == ()
    meaning = read_meaning(result.best.semantics)
    assert (meaning.task, meaning.item, meaning.recipient) == ("delivery", "coffee", "mary_ann")
    assert Agent(workspace, params=PARAMS).repaired == ()
