"""No belief traps: whatever was heard before, the dialog can still reach the person's request.

(a) Replayed dialogs: "bring a coke to the new intern", a name the person cannot give, then plain
answers; these looped (the robot asked "What kind of task is it?" for ever) when an answer the model
called impossible had driven every delivery to probability zero. (b) A property over random answer
sequences: three plain answers of the whole request make it the most likely one. (c) A fuzz at the
observation level: every dialog ends by the turn cap or earlier (1,000 of them:
benchmarks/bench_traps.py).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dialog.agent import Agent, ReportCheck, load_agent_params
from dialog.experiments.fuzz import fuzz_dialog
from dialog.manager import Ask, Augment, DialogManager, Observation, Reword, report_policy
from dialog.model import DialogModel, KnowledgeModel, build_dialog_model, build_knowledge_model
from kb import KnowledgeBase
from kb.request import Request

COKE_FOR_BOB = Request("delivery", "coke", "bob")


@dataclass
class InternUser:
    """Wants a coke for the new intern (Bob, though the person does not know his name): says the
    opening ``lines`` first, then answers plainly: "a delivery please", "a coke", "the new intern"
    until the robot gives up on his name, "bob" after, the truth to yes/no questions."""

    lines: list[str]
    said: list[str] = field(default_factory=list)

    def answer(self, agent: Agent) -> str:
        if self.lines:
            return self.lines.pop(0)
        asked = agent.pending
        if isinstance(asked, Augment):
            return "i don't know his name"
        if isinstance(asked, ReportCheck):
            return "yes" if asked.request == COKE_FOR_BOB else "no"
        if isinstance(asked, Reword):
            return "bring a coke to bob" if agent.manager.given_up else "bring a coke to the new intern"
        if isinstance(asked, Ask) and asked.kind == "ask":
            recipient = "bob" if agent.manager.given_up else "the new intern"
            return {"task": "a delivery please", "item": "a coke", "recipient": recipient}[asked.slot]
        if isinstance(asked, Ask):
            return "yes" if getattr(COKE_FOR_BOB, asked.slot) == asked.value else "no"
        return "yes"


def talk(workspace: Path, user: InternUser, limit: int = 14) -> tuple[Agent, int]:
    agent = Agent(workspace, seed=0)
    agent.start()
    turns = 0
    while not agent.done and turns < limit:
        line = user.answer(agent)
        user.said.append(line)
        agent.respond(line)
        turns += 1
    return agent, turns


VARIANTS = {
    # "take me to the new intern" is read as a guidance: "none" to the item question, which the exact
    # model calls impossible for every delivery; "a delivery please" then could never bring one back.
    "read as a guidance": ["bring a coke to the new intern", "take me to the new intern", "i don't know his name",
                           "i don't know his name", "a delivery please"],
    # "the new intern" alone, to "Who should I bring the item to?" ("new" once read as an item's
    # adjective, which made the robot ask for the item's name), then the name it cannot give.
    "the new intern alone": ["a coke for the new intern", "the new intern", "i don't know his name", "i don't know his name"],
    # "i don't know" to the questions too, then the name prompt, then plain answers.
    "does not know much": ["bring a coke to the new intern", "i don't know", "the intern", "i don't know his name",
                           "i don't know his name", "a delivery please"],
}


@pytest.mark.parametrize("lines", VARIANTS.values(), ids=list(VARIANTS))
def test_the_replayed_loops_end_right(tmp_path: Path, lines: list[str]) -> None:
    """After a name the person cannot give and plain answers, the robot reports <delivery, coke, bob>,
    confirmed, within 14 turns, and never asks for that name again."""
    user = InternUser(list(lines))
    agent, turns = talk(tmp_path / "ws", user)
    transcript = "\n".join(f"{t.get('user', '')!r} -> {t['robot']}" for t in agent.turns)
    assert agent.done, transcript
    assert agent.turns[-1]["request"] == str(COKE_FOR_BOB) and agent.confirmed, transcript
    assert turns <= 14
    assert not agent.learned
    prompts = [t for t in agent.turns if t["action"].startswith("augment-")]
    assert len(prompts) <= 2, transcript  # the prompt and the one "if you can" reminder, per kind at most


def test_after_the_name_the_robot_says_what_it_can_do(tmp_path: Path) -> None:
    """The second "i don't know his name" at the person prompt: "I can't take it to someone I don't
    know; who else should get it?" in place of "Who should I bring the item to?"; the same line when
    the person names the new intern again; "bob" then ends the dialog. (A description is weaker
    evidence of someone unknown than a name: the robot asks for the name after a few mentions.)"""
    agent = Agent(tmp_path / "ws", seed=0)
    agent.start()
    for line in ("bring a coke to the new intern", "i don't know", "the intern", "the new intern", "the new intern"):
        if isinstance(agent.pending, Augment):
            break
        agent.respond(line)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "recipient"
    agent.respond("i don't know his name")  # the first time the prompt is put another way
    assert isinstance(agent.pending, Augment)
    response = agent.respond("i don't know his name")
    # "...; who else should get it?" when the next question is the person's, else before that question
    assert response.text.startswith("I can't take it to someone I don't know"), response.text
    assert agent.manager.given_up == frozenset({"recipient"}) and "recipient" in response.action
    again = agent.respond("bring a coke to the new intern")
    assert again.text.startswith("I can't take it to someone I don't know"), again.text
    agent.respond("bob")
    assert isinstance(agent.pending, ReportCheck) and agent.pending.request == COKE_FOR_BOB


def test_the_line_comes_before_another_question(tmp_path: Path) -> None:
    """When the next question is not the person's ("Please reword your service request."), the line
    is said before it."""
    agent = Agent(tmp_path / "ws", seed=0)
    agent.start()
    for _ in range(4):  # the description until the robot asks for the name
        if isinstance(agent.pending, Augment):
            break
        agent.respond("i need something for the new intern")
    assert isinstance(agent.pending, Augment)
    response = agent.respond("i don't know his name")
    if isinstance(agent.pending, Augment):  # the first time the prompt is put another way
        response = agent.respond("i don't know his name")
    assert response.text == "I can't take it to someone I don't know. Please reword your service request."


# --------------------------------------------------------------------------- (b) the property


@functools.lru_cache(maxsize=1)
def default_models() -> tuple[DialogModel, KnowledgeModel]:
    requests = tuple(KnowledgeBase.in_memory().requests())
    return build_dialog_model(requests), build_knowledge_model(requests)


def agent_manager() -> DialogManager:
    """A manager with the chat agent's parameters (agent.yaml) on the default domain; beliefs only."""
    dialog, knowledge = default_models()
    return DialogManager(dialog, knowledge, report_policy(dialog), load_agent_params().manager)


def questions(dialog: DialogModel) -> list[int]:
    return [a for a, info in enumerate(dialog.action_info) if info.kind in ("ask", "confirm")]


#: (question, observation, weight, random, how many times in a row): a person who insists is the hard case.
ANSWER = st.tuples(st.integers(0, 10_000), st.integers(0, 10_000), st.sampled_from((0.5, 1.0, 2.0)), st.booleans(),
                   st.integers(1, 12))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(ANSWER, max_size=8), st.integers(0, 10_000))
def test_three_consistent_answers_win_after_any_history(history: list[tuple[int, int, float, bool, int]], pick: int) -> None:
    """After any answers (any question, any observation, even one the model calls impossible, at any
    weight, up to 96 of them), three plain typed answers of the whole request (agent.yaml's typed
    weight) make it the most likely request of b; b stays a distribution with no request at zero."""
    m = agent_manager()
    d = m.dialog
    asked = questions(d)
    for a, z, weight, random, times in history:
        for _ in range(times):
            m.observe([Observation(asked[a % len(asked)], z % d.pomdp.n_observations, random=random, weight=weight)])
    true = d.requests[pick % len(d.requests)]
    typed = load_agent_params().typed_weight
    for _ in range(3):
        m.observe([
            Observation(d.ask(slot), d.none if getattr(true, slot) is None else d.value_observation(slot, getattr(true, slot)),
                        weight=typed)
            for slot in d.slot_values
        ])
    live = np.arange(d.pomdp.n_states) != d.terminal
    assert m.belief.sum() == pytest.approx(1.0)
    assert np.all(m.belief[live] > 0.0)
    assert m.most_likely() == true, m.top_beliefs(3)


def test_the_paper_update_has_the_trap() -> None:
    """The same three answers with the paper's exact update (floor and mix 0): one "none" to the item
    question leaves every delivery at exactly 0, so three answers of <delivery, coke, bob> cannot win."""
    dialog, knowledge = default_models()
    m = DialogManager(dialog, knowledge, report_policy(dialog))
    m.observe([Observation(dialog.ask("item"), dialog.none)])
    for _ in range(3):
        m.observe([Observation(dialog.ask(slot), dialog.value_observation(slot, getattr(COKE_FOR_BOB, slot)), weight=2.0)
                   for slot in ("task", "item", "recipient")])
    assert m.belief[dialog.state_index(COKE_FOR_BOB)] == 0.0
    assert m.most_likely() != COKE_FOR_BOB


# --------------------------------------------------------------------------- (c) the fuzz


def test_a_hundred_random_dialogs_end_by_the_turn_cap() -> None:
    """100 dialogs of a manager with the chat agent's parameters (agent.yaml) on the default domain and a
    user who answers random observations (any value, yes or no, "i don't know", unknown-entity
    evidence, a name it cannot give): each ends with a report or the cap's stop, within the cap, and
    never makes more decisions than the cap's turns, two names given up and the last decision.
    The report policy keeps it fast (0.05 s a dialog); benchmarks/bench_traps.py runs 1,000 dialogs
    on the shipped solved policy."""
    dialog, knowledge = default_models()
    params = load_agent_params().manager
    assert params.max_turns is not None
    rng = np.random.default_rng(20260101)
    outcomes = [fuzz_dialog(dialog, knowledge, report_policy(dialog), params, rng) for _ in range(100)]
    assert all(o.ended for o in outcomes)
    assert max(o.turns for o in outcomes) <= params.max_turns
    assert max(o.decisions for o in outcomes) <= params.max_turns + 3
    assert any(o.reported for o in outcomes) and any(o.given_up for o in outcomes)
