"""At the name prompt, a person who will not give the name, or who asks back, teaches nothing.

"not telling", "i'd rather not say", "none of your business" were learned as the people "Telling",
"Say" and "Business"; "why do you want to know" as "Why"; "how about sara" as "About Sara". The
dialogs run on the report policy (no solving).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ccgparse import tokenize
from dialog.agent import Agent
from dialog.names import DECLINED, read_name_answer
from dialog.observe import opens_with_decline, opens_with_question
from kb import KnowledgeBase

PARAMS = {"policy": "report", "background_solve": False, "transcript": False}

DECLINES = ["not telling", "Not telling!", "i'd rather not say", "I would rather not say.", "none of your business",
            "sorry, that's private", "no comment", "i don't want to tell you", "mind your own business"]
QUESTIONS = ["why do you want to know", "who's asking?", "Why?", "um, what do you need it for?",
             "how should i know"]


def _at_name_prompt(tmp_path: Path) -> Agent:
    agent = Agent(tmp_path / "ws", seed=0, params=PARAMS)
    agent.start()
    response = agent.respond("bring a coffee to sara")
    assert response.action == "augment-recipient" and "Sara" in response.text
    return agent


def _people(tmp_path: Path) -> set[str]:
    return {e.identifier for e in KnowledgeBase(tmp_path / "ws").entities("recipient")}


@pytest.mark.parametrize("line", DECLINES)
def test_a_decline_is_read_as_no_name_given(line):
    assert opens_with_decline(tokenize(line))
    answer = read_name_answer(line)
    assert (answer.kind, answer.reason) == ("dont_know", DECLINED)


@pytest.mark.parametrize("line", QUESTIONS)
def test_a_question_back_is_refused(line):
    assert opens_with_question(tokenize(line))
    answer = read_name_answer(line)
    assert answer.kind == "refused" and "question" in answer.reason


@pytest.mark.parametrize("line", ["nate", "Nate?", "Rather Nate", "Whitney", "Howard", "Priya, I think"])
def test_names_are_neither_declines_nor_questions(line):
    tokens = tokenize(line)
    assert not opens_with_decline(tokens) and not opens_with_question(tokens)
    assert read_name_answer(line, trailers=("i think",)).kind == "name"


@pytest.mark.parametrize("line", DECLINES[:4])
def test_a_decline_goes_on_without_the_name_at_once(tmp_path, line):
    """One "not telling" is enough: the robot does not ask for the name again, learns nothing, and asks
    who else should get the coffee."""
    agent = _at_name_prompt(tmp_path)
    before = _people(tmp_path)
    response = agent.respond(line)
    assert not response.learned
    assert not response.action.startswith("augment-")
    assert "someone I don't know" in response.text
    assert _people(tmp_path) == before
    # the dialog goes on with a known person, and nothing of the decline is kept
    response = agent.respond("carol")
    assert "Carol" in response.text and not response.learned


@pytest.mark.parametrize("line", QUESTIONS[:3])
def test_a_question_back_is_answered_and_the_name_asked_again(tmp_path, line):
    agent = _at_name_prompt(tmp_path)
    before = _people(tmp_path)
    response = agent.respond(line)
    assert not response.learned and response.action == "augment-recipient"
    assert "question" in response.text and "name" in response.text
    assert _people(tmp_path) == before
    response = agent.respond("sara")
    assert [e.identifier for e in response.learned] == ["sara"] or "Sara" in response.text


@pytest.mark.parametrize(("line", "name"), [("how about sara", "Sara"), ("what about Sara?", "Sara")])
def test_how_about_a_name_is_that_name(tmp_path, line, name):
    """"how about sara": "how" and "about" join the answer; they are never part of the name (it was
    learned as "About Sara")."""
    agent = _at_name_prompt(tmp_path)
    response = agent.respond(line)
    assert [(e.identifier, e.surface) for e in response.learned] == [("sara", name)]


def test_who_knows_is_not_knowing(tmp_path):
    agent = _at_name_prompt(tmp_path)
    response = agent.respond("who knows")
    assert not response.learned and "if not, say so" in response.text


@pytest.mark.parametrize("line", ["bring a coffee to dr okonkwo", "take professor okonkwo a sandwich",
                                  "bring a coke to Mr. Okonkwo"])
def test_a_title_is_no_part_of_a_new_name(tmp_path, line):
    """"dr okonkwo": the robot asks for Okonkwo (it asked for "Dr"), and the word learned is
    "okonkwo"; the title then reads before the known name too."""
    agent = Agent(tmp_path / "ws", seed=0, params=PARAMS)
    agent.start()
    response = agent.respond(line)
    assert response.action == "augment-recipient"
    assert "Okonkwo" in response.text and "Dr" not in response.text and "Mr" not in response.text
    response = agent.respond("Dr. Okonkwo" if "dr" in line else "okonkwo")
    assert [(e.identifier, e.surface) for e in response.learned] == [("okonkwo", "Okonkwo")]


@pytest.mark.parametrize("first", ["yusuf wants a matcha", "could you bring some matcha for yusuf"])
def test_the_items_word_is_no_persons_name_wherever_the_person_was_said(tmp_path, first):
    """Asked for Yusuf's name, "matcha" (said after "a" / "some", where an item goes) is refused and
    the name asked again; before, "yusuf wants a matcha" ... "matcha" ... "yusuf" kept a person
    Matcha and an item yusuf after a yes."""
    agent = Agent(tmp_path / "ws", seed=0, params=PARAMS)
    agent.start()
    response = agent.respond(first)
    assert response.action == "augment-recipient" and "Yusuf" in response.text
    before = _people(tmp_path)
    response = agent.respond("matcha")
    assert not response.learned and response.action == "augment-recipient"
    assert "I took 'matcha' for the item" in response.text
    assert _people(tmp_path) == before
    response = agent.respond("yusuf")
    assert [(e.kind, e.identifier) for e in response.learned] == [("recipient", "yusuf")]


def test_a_misspelt_known_item_is_no_part_of_a_persons_name(tmp_path):
    """"bring coffe alis": the robot asked for "Coffe Alis" and then whether 'coffe alis' is another
    word for Alice (a yes kept that word). "coffe" is the coffee misspelt: it asks for Alis, and
    "alice" is the known Alice with no word asked about."""
    agent = Agent(tmp_path / "ws", seed=0, params=PARAMS)
    agent.start()
    response = agent.respond("bring coffe alis")
    assert response.action == "augment-recipient"
    assert "Alis" in response.text and "Coffe" not in response.text
    response = agent.respond("alice")
    assert not response.learned and "another word" not in response.text
    assert "Alice" in response.text


def test_a_name_after_a_title_is_never_learned_as_an_item(tmp_path):
    """"take dr okonkwo to the lab" read as a delivery asked for an item's name, and "Dr Okonkwo"
    was learned as an item: a word said after a title is where a person goes, so it is refused there."""
    agent = Agent(tmp_path / "ws", seed=0, params=PARAMS)
    agent.start()
    response = agent.respond("take dr okonkwo to the lab")
    if response.action == "augment-item":
        for line in ("Dr Okonkwo", "okonkwo"):
            response = agent.respond(line)
            assert not response.learned and "for the person" in response.text
    items = {e.identifier for e in KnowledgeBase(tmp_path / "ws").entities("item")}
    assert "okonkwo" not in items
