"""A name heard at the name prompt is read back before it is learned, spelled or not.

Through the service, a spoken "yes" at "Please write their name" was heard as the letters "b s",
learned as a person "Bs" with no question, and from then on every spoken "yes" was heard as "bs".
The dialogs run on the report policy (no solving) and take the recognizer's n-best directly.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dialog.agent import Agent, SpellingCheck
from kb import KnowledgeBase

PARAMS = {"policy": "report", "background_solve": False, "transcript": False}


def _at_name_prompt(tmp_path: Path) -> Agent:
    agent = Agent(tmp_path / "ws", seed=0, params=PARAMS)
    agent.start()
    assert agent.respond("bring a coffee to nate").action == "augment-recipient"
    return agent


def _people(tmp_path: Path) -> set[str]:
    return {e.identifier for e in KnowledgeBase(tmp_path / "ws").entities("recipient")}


@pytest.mark.parametrize("heard", ["bs", "b s", "al"])
def test_a_heard_name_of_two_letters_is_refused(tmp_path, heard):
    agent = _at_name_prompt(tmp_path)
    before = _people(tmp_path)
    response = agent.respond_heard([(heard, 0.7), ("yes", 0.2)], spelled=" " in heard)
    assert not response.learned and response.action == "augment-recipient"
    assert "spell the name, or type it" in response.text or "no name" in response.text
    assert _people(tmp_path) == before


def test_a_said_name_is_read_back_and_learned_after_a_yes(tmp_path):
    agent = _at_name_prompt(tmp_path)
    response = agent.respond_heard([("nate", 0.8)])
    assert isinstance(agent.pending, SpellingCheck)
    assert response.text == "Nate, N-A-T-E — is that right?"
    assert not response.learned and "nate" not in _people(tmp_path)
    response = agent.respond_heard([("yes", 0.9)])
    assert [(e.identifier, e.surface) for e in response.learned] == [("nate", "Nate")]


def test_a_heard_name_in_a_frame_is_read_back_as_the_name(tmp_path):
    agent = _at_name_prompt(tmp_path)
    response = agent.respond_heard([("his name is nate", 0.8)])
    assert response.text == "Nate, N-A-T-E — is that right?"


@pytest.mark.parametrize("heard", ["yes", "i don't know"])
def test_what_is_no_name_is_answered_as_typed(tmp_path, heard):
    agent = _at_name_prompt(tmp_path)
    response = agent.respond_heard([(heard, 0.8)])
    assert not isinstance(agent.pending, SpellingCheck) and not response.learned
    assert response.action == "augment-recipient"


def test_a_no_to_the_read_back_learns_nothing(tmp_path):
    agent = _at_name_prompt(tmp_path)
    agent.respond_heard([("make", 0.6)])
    response = agent.respond_heard([("no", 0.9)])
    assert not response.learned and "spell it again" in response.text
    assert "make" not in _people(tmp_path)
