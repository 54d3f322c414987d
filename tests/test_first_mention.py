"""First mention: a clear request with one unknown name makes the robot ask for that name in its first
reply (the shipped domain, its fitted noise model), and an unknown word that cannot be a name does not."""

from __future__ import annotations

from pathlib import Path

import pytest

from dialog.agent import Agent

# Eight phrasings, each with one name the shipped domain lacks (four people, four items); everything
# else the parser reads.
CLEAR = [
    ("please bring a coffee to nate", "recipient", "Nate"),
    ("give dennis a coke", "recipient", "Dennis"),
    ("could you take an apple to priya", "recipient", "Priya"),
    ("get a sandwich for marco please", "recipient", "Marco"),
    ("bring a kombucha to bob", "item", "kombucha"),
    ("could you bring a latte to alice", "item", "latte"),
    ("carol would like a matcha", "item", "matcha"),
    ("deliver a smoothie to dave please", "item", "smoothie"),
]


def _first_reply(workspace: Path, line: str, seed: int):
    agent = Agent(workspace, seed=seed)
    agent.start()
    return agent.respond(line)


def test_a_clear_request_with_one_unknown_name_asks_for_it_at_once(tmp_path: Path) -> None:
    """At least 15 of the 16 dialogs (eight phrasings, two seeds) ask for the name in the first reply,
    saying the word back — an unknown item as well as an unknown person."""
    asked = []
    for seed in (0, 1):
        for i, (line, kind, shown) in enumerate(CLEAR):
            reply = _first_reply(tmp_path / f"ws-{seed}-{i}", line, seed)
            if reply.action == f"augment-{kind}":
                assert shown in reply.text, reply.text
                asked.append((seed, line))
    assert len(asked) >= 15, asked


@pytest.mark.parametrize(
    "line",
    ["bring a coffee to my colleague",   # a description after a possessive
     "bring coffee to everyone",          # an English word, not a name
     "bring a coffee to bbo"],            # a slip in a known name (read as Bob, or weaker)
)
def test_an_unknown_word_that_cannot_be_a_name_is_not_asked_for_at_once(tmp_path: Path, line: str) -> None:
    reply = _first_reply(tmp_path / "ws", line, 0)
    assert not reply.action.startswith("augment"), (reply.action, reply.text)


@pytest.mark.parametrize("answer", ["yes", "yep, that's it", "yes please"])
def test_yes_to_the_name_said_back_is_no_name(tmp_path: Path, answer: str) -> None:
    """"I don't know Yusuf yet. Please write their name ..." — "yes": no name (the robot's guess may
    be any unknown words of the request); the robot asks again, and the name typed is learned."""
    agent = Agent(tmp_path / "ws", seed=0)
    agent.start()
    assert agent.respond("could you bring a coffee to Yusuf").action == "augment-recipient"
    reply = agent.respond(answer)
    assert reply.action == "augment-recipient" and "not a name" in reply.text, reply.text
    assert agent.learned == []
    reply = agent.respond("Yusuf")
    assert reply.text.startswith("Thank you, now I know Yusuf."), reply.text
    assert [x.identifier for x in agent.learned] == ["yusuf"]
    # the re-solve after the name runs in a thread: end it, or it slows the parser of the next test
    # past its time budget
    agent.abandon()
    agent.finish_background()


def test_a_questioning_yes_at_the_name_prompt_is_no_name(tmp_path: Path) -> None:
    agent = Agent(tmp_path / "ws", seed=0)
    agent.start()
    agent.respond("could you bring a coffee to Yusuf")
    reply = agent.respond("yes?")
    assert agent.learned == [] and "not a name" in reply.text
