"""The reply after the robot learns a name comes at once; the re-solve runs in the background.

With ``background_solve`` the agent answers with the previous policy mapped onto the grown model
(:mod:`dialog.ready`) and solves the grown model in a thread; its policy takes over at the start of a
later turn. The solver is slowed here by a gate the test opens, so "before the solve finishes" is
a fact of the test, not a race. Without ``background_solve`` the agent solves before it answers,
as it always did.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from dialog.agent import Agent
from dialog.experiments.demo import ScriptedUser
from dialog.manager import Augment
from dialog.model import build_dialog_model
from dialog.pomdp.cache import policy_path
from dialog.pomdp.solver import solve
from dialog.ready import BackgroundSolve, SolveCancelled, analog, mapped_policy
from kb import KnowledgeBase, Request
from lexicon.grammar import workspace_lexicon

# The shipped policy answers the first turns (no solve before the name); the knowledge track is not solved.
PARAMS = {"transcript": False, "knowledge_solve_seconds": 0}

# The dialog of docs/agent.md ("Chatting"), the robot's lines in order.
DOCUMENTED = [
    "How can I help you?",
    "I don't know Nate yet. Please write their name so I can learn it.",
    "Thank you, now I know Nate. I will bring the coffee to Nate. Is that right?",
    "Great, I will do that.",
]
ANSWERS = ["Please bring a coffee to Nate.", "Their name is Nate.", "yes"]


class Gate:
    """Wraps the solver: every solve waits until the test opens the gate, and counts itself."""

    def __init__(self) -> None:
        self.open = threading.Event()
        self.calls = 0
        self.threads: list[str] = []

    def __call__(self, *args, **kwargs):
        self.calls += 1
        self.threads.append(threading.current_thread().name)
        assert self.open.wait(120), "the test never opened the gate"
        return solve(*args, **kwargs)


@pytest.fixture
def gate(monkeypatch: pytest.MonkeyPatch) -> Gate:
    g = Gate()
    monkeypatch.setattr("dialog.pomdp.solver.solve", g)
    yield g
    g.open.set()


def _to_name_prompt(agent: Agent) -> None:
    assert agent.start() == DOCUMENTED[0]
    for answer, line in zip(ANSWERS[:1], DOCUMENTED[1:2]):
        assert agent.respond(answer).text == line
    assert isinstance(agent.pending, Augment)


def test_the_reply_after_learning_comes_before_the_solve_and_the_solved_policy_replaces_it_later(tmp_path: Path, gate: Gate) -> None:
    """The name's reply comes while the (gated) solve has not even begun; the next turn after the solve
    ended runs on the solved policy, which is the one a solve in the foreground gives (the same
    warm start and trials) and the one in the workspace's policy cache."""
    # one trial: the same in both modes, and quicker; the safety cap out of the way (a loaded machine hit it)
    quick = {**PARAMS, "augment_solve_iterations": 1, "augment_solve_seconds": 300}
    agent = Agent(tmp_path / "on", seed=0, params={**quick, "background_solve": True})
    _to_name_prompt(agent)
    reply = agent.respond(ANSWERS[1])
    assert reply.text == DOCUMENTED[2]
    job = agent.background
    assert job is not None and job.running and "mapped" in agent.policy_origin
    ready = agent.manager.policy
    grown = agent.manager.dialog.pomdp
    assert not policy_path(grown, tmp_path / "on").exists()

    gate.open.set()
    assert job.wait(120) and job.error is None
    assert agent.manager.policy is ready  # never swapped between turns by the thread itself
    final = agent.respond(ANSWERS[2])
    assert agent.turns[-1]["policy_replaced"] == agent.policy_origin and "in the background" in agent.policy_origin
    assert final.text == DOCUMENTED[3] and final.confirmed
    assert agent.manager.policy is not ready
    assert gate.threads == ["background-solve-nate"]
    assert policy_path(grown, tmp_path / "on").exists()

    # The same dialog solving in the foreground: the same policy.
    off = Agent(tmp_path / "off", seed=0, params={**quick, "background_solve": False})
    _to_name_prompt(off)
    assert off.respond(ANSWERS[1]).text == DOCUMENTED[2]
    assert off.background is None
    np.testing.assert_array_equal(off.manager.policy.vectors, agent.manager.policy.vectors)
    np.testing.assert_array_equal(off.manager.policy.actions, agent.manager.policy.actions)


def test_without_background_solve_the_dialog_is_the_documented_one_solved_before_the_reply(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """background_solve off: the solve runs in the turn that learns the name, in the caller's thread,
    before the reply, and no thread is started; the dialog is docs/agent.md's, turn for turn."""
    calls: list[str] = []

    def counted(*args, **kwargs):
        calls.append(threading.current_thread().name)
        return solve(*args, **kwargs)

    monkeypatch.setattr("dialog.pomdp.solver.solve", counted)
    before = {t.name for t in threading.enumerate()}
    agent = Agent(tmp_path / "ws", seed=0, params={**PARAMS, "background_solve": False})
    lines = [agent.start()]
    user = ScriptedUser()
    for answer in ANSWERS:
        if isinstance(agent.pending, Augment):
            assert calls == []
            lines.append(agent.respond(answer).text)
            assert calls == [threading.current_thread().name] and agent.policy_origin.startswith("solved")
        else:
            assert user.answer(agent.pending) == answer
            lines.append(agent.respond(answer).text)
    assert lines == DOCUMENTED and agent.confirmed
    assert {t.name for t in threading.enumerate()} - before == set()
    assert all("policy_replaced" not in turn for turn in agent.turns)


def test_an_unconfirmed_end_during_the_background_solve_keeps_nothing(tmp_path: Path, gate: Gate) -> None:
    """"bye" while the grown model is being solved: the name leaves the KB and the lexicon, the solve is
    cancelled and installs nothing, and no policy of the grown model reaches the cache."""
    ws = tmp_path / "ws"
    agent = Agent(ws, seed=0, params={**PARAMS, "background_solve": True})
    _to_name_prompt(agent)
    agent.respond(ANSWERS[1])
    job = agent.background
    grown = agent.manager.dialog.pomdp
    assert job is not None and job.running
    end = agent.respond("bye")
    assert end.done and not end.confirmed and [x.identifier for x in end.undone] == ["nate"]
    assert job.cancelled and agent.background is None
    gate.open.set()
    assert job.wait(120) and job.error is None
    assert not job.install(lambda result: pytest.fail("a cancelled solve installed its policy"))
    assert "nate" not in {e.identifier for e in KnowledgeBase(ws).entities("recipient")}
    assert workspace_lexicon(ws).parse("bring a coke to nate").unknown_words == ("nate",)
    assert not policy_path(grown, ws).exists()


def test_a_cancelled_job_stops_at_its_checkpoint_and_keeps_no_result() -> None:
    """BackgroundSolve: the work's checkpoint raises once cancelled; the result is never installed."""
    started, release = threading.Event(), threading.Event()

    def work(checkpoint):
        started.set()
        release.wait(10)
        checkpoint()
        return "policy"

    job = BackgroundSolve(work).start()
    assert started.wait(10)
    job.cancel()
    release.set()
    assert job.wait(10) and job.error is None
    assert not job.install(lambda result: pytest.fail(result))
    done = BackgroundSolve(lambda checkpoint: "policy").start()
    assert done.wait(10)
    got: list[str] = []
    assert done.install(got.append) and got == ["policy"]
    assert not done.install(got.append) and got == ["policy"]  # once
    with pytest.raises(SolveCancelled):
        cancelled = BackgroundSolve(lambda checkpoint: None)
        cancelled.cancel()
        cancelled.checkpoint()


def test_the_mapped_policy_values_the_new_person_as_the_known_one_it_renames() -> None:
    """In a 2 x 2 domain grown by a person, the renamed vectors give a belief on Nate's requests the
    value the old policy gives the same belief on Ann's (the analog: the first person with the same
    requests), and the policy acts on Nate there, never on Ann."""
    people = ("ann", "bob")
    old = build_dialog_model([Request("delivery", i, r) for i in ("coffee", "tea") for r in people])
    new = build_dialog_model([Request("delivery", i, r) for i in ("coffee", "tea") for r in (*people, "nate")])
    assert analog(old, new, "recipient", "nate") == "ann"
    policy = solve(old.pomdp, max_iterations=4).policy
    mapped = mapped_policy(policy, old, new, "recipient", "nate")
    assert mapped.vectors.shape[0] == 2 * policy.vectors.shape[0]
    for item in ("coffee", "tea"):
        b_old = np.zeros(old.pomdp.n_states)
        b_old[old.state_index(Request("delivery", item, "ann"))] = 0.7
        b_old[old.state_index(Request("delivery", "tea" if item == "coffee" else "coffee", "ann"))] = 0.3
        b_new = np.zeros(new.pomdp.n_states)
        for s, mass in enumerate(b_old[:-1]):
            if mass:
                r = old.requests[s]
                b_new[new.state_index(Request(r.task, r.item, "nate"))] = mass
        assert mapped.value(b_new) >= policy.value(b_old) - 1e-9
        named = new.action_info[mapped.action(b_new)]
        assert "ann" not in (named.value, getattr(named.request, "recipient", None))
