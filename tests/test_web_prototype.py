"""Opening a session clones the domain's prototype agent: it waits for no build, no solve and no
other session, and the new dialog knows exactly the names confirmed before it opened.

Defect: every open built an agent (the KB through clingo, the grammar, the templates, the policy
from the cache), one at a time per workspace, so 200 people arriving at once waited up to 20 s
for the queue of builds. The pool now keeps one never-started agent per domain and agent name
and gives each session a clone holding only its own beliefs and history; the prototype is built
again in the turn that confirms a dialog (so a session opened after that reply sees its names),
and in the background when the workspace's files change otherwise.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import pytest

from dialog.agent import Agent, AgentError
from dialog.web._script import ScriptedPerson
from dialog.web.sessions import SessionPool
from dialog.web.store import StudyStore
from kb import KnowledgeBase

FAST = {"policy": "report", "learn_words": False}
REQUEST = "bring a coffee to nate"


@pytest.fixture
def pool(tmp_path: Path) -> Any:
    workspace = tmp_path / "w"
    store = StudyStore(tmp_path / "study.sqlite3")
    pool = SessionPool(workspace, store, agent_params=FAST, solve_workers=0)
    pool.warm()
    yield pool
    pool.close()
    store.close()


def _agent(pool: SessionPool, session: str) -> Any:
    return pool._live[session].agent


def _knows(agent: Any, name: str) -> bool:
    """Whether the dialog's robot knows the person ``name``: models, parses and lists them."""
    modelled = name in agent.manager.dialog.slot_values["recipient"]
    parsed = name not in agent.grammar.parse(f"bring a coffee to {name}", n=1).unknown_words
    listed = name in {e.identifier for e in agent.kb.entities("recipient")} - agent.hidden
    assert modelled == parsed == listed, (modelled, parsed, listed)
    return modelled


def _learn(pool: SessionPool, person: ScriptedPerson) -> tuple[str, str]:
    """Open a session and answer as ``person`` until the robot learned a name; its next move is left
    unanswered (the report). Returns the session and that move."""
    opened = pool.open()
    session, action = opened.session, opened.action
    for _ in range(12):
        reply = pool.turn(session, person.answer(action))
        action = reply.action
        if reply.learned:
            return session, action
    raise AssertionError("no name learned")


def _to_the_end(pool: SessionPool, session: str, action: str, person: ScriptedPerson) -> Any:
    for _ in range(12):
        reply = pool.turn(session, person.answer(action))
        if reply.done:
            return reply
        action = reply.action
    raise AssertionError("the dialog did not end")


def _counting_builds(pool: SessionPool, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The agents the pool builds from now on in this thread (not in its background rebuilds)."""
    built: list[str] = []
    real = pool._build_agent
    here = threading.current_thread()

    def counted(workspace: Path, agent_name: str, session_id: str | None, seed: int, recovered: Any = None) -> Any:
        if threading.current_thread() is here:
            built.append(agent_name)
        return real(workspace, agent_name, session_id, seed, recovered)

    monkeypatch.setattr(pool, "_build_agent", counted)
    return built


def test_a_session_knows_exactly_the_names_confirmed_before_it_opened(pool: SessionPool, monkeypatch: pytest.MonkeyPatch) -> None:
    """A learns Nate and has not confirmed: B, opened then, does not know Nate. A confirms: C, opened
    after A's last reply, knows Nate. D learns Priya and has not confirmed: E, opened then, knows Nate
    and not Priya. None of the opens built an agent (each is a clone); the one rebuild was in A's
    confirming turn (background rebuilds aside)."""
    built = _counting_builds(pool, monkeypatch)
    nate, priya = ScriptedPerson("delivery", "coffee", "Nate"), ScriptedPerson("delivery", "coffee", "Priya")
    a, a_action = _learn(pool, nate)
    assert _knows(_agent(pool, a), "nate")  # the learner itself knows him
    b = pool.open().session
    assert built == []  # B is a clone
    assert not _knows(_agent(pool, b), "nate")
    assert "nate" in {e.identifier for e in KnowledgeBase(pool.workspace).entities("recipient")}  # though in the KB file
    opens_before = list(built)

    assert _to_the_end(pool, a, a_action, nate).confirmed
    rebuilt = list(built)
    c = pool.open().session
    assert _knows(_agent(pool, c), "nate")
    assert built == rebuilt  # C is a clone: the rebuild was A's confirming turn
    assert len(rebuilt) - len(opens_before) >= 1

    d, _ = _learn(pool, priya)
    e = pool.open().session
    assert built == rebuilt
    assert _knows(_agent(pool, e), "nate") and not _knows(_agent(pool, e), "priya")
    assert _knows(_agent(pool, d), "priya")


def test_an_open_returns_while_a_prototype_rebuild_is_blocked(pool: SessionPool, monkeypatch: pytest.MonkeyPatch) -> None:
    """An operator adds Quentin to the KB while the service runs: the next open starts a rebuild of the
    prototype in the background, and that build is held up (blocked here). Opens meanwhile return
    (clones of the prototype as it was), and their dialogs work; once the rebuild ends, a new
    session knows Quentin."""
    release, entered = threading.Event(), threading.Event()
    real = pool._build_agent

    def slow(workspace: Path, agent_name: str, session_id: str | None, seed: int, recovered: Any = None) -> Any:
        entered.set()
        assert release.wait(120), "the test never let the build go"
        return real(workspace, agent_name, session_id, seed, recovered)

    # the throttles of looking and of rebuilding, and a start-up recovery still running, would hold
    # this open's rebuild back
    monkeypatch.setattr("dialog.web.sessions._REBUILD_SECONDS", 0.0)
    monkeypatch.setattr("dialog.web.sessions._STAMP_SECONDS", 0.0)
    deadline = time.monotonic() + 60
    while pool._refreshing and time.monotonic() < deadline:
        time.sleep(0.05)
    monkeypatch.setattr(pool, "_build_agent", slow)
    KnowledgeBase(pool.workspace).add_entity("recipient", "Quentin")
    first = pool.open()  # sees the files changed: the rebuild starts in the background
    assert entered.wait(60), "no rebuild started"
    opened: list[Any] = []
    opener = threading.Thread(target=lambda: opened.append(pool.open()))
    opener.start()
    opener.join(60)
    assert opened, "the open waited for the blocked build"
    reply = pool.turn(opened[0].session, "bring a coffee to bob")
    assert not reply.done and reply.action is not None
    assert not pool.turn(first.session, "bring a coffee to bob").done
    release.set()
    for thread in threading.enumerate():
        if thread.name == "ccgdialog-prototype-rebuild":
            thread.join(60)
    assert _knows(_agent(pool, pool.open().session), "quentin")


def test_an_open_returns_while_another_sessions_turn_is_blocked(pool: SessionPool, monkeypatch: pytest.MonkeyPatch) -> None:
    """A session's turn is held up inside its agent (a long re-solve, say, blocked here): an open
    meanwhile returns and its dialog answers."""
    held = pool.open().session
    agent = _agent(pool, held)
    release, entered = threading.Event(), threading.Event()
    real = agent.respond

    def blocked(text: str) -> Any:
        entered.set()
        assert release.wait(120), "the test never let the turn go"
        return real(text)

    monkeypatch.setattr(agent, "respond", blocked)
    turn = threading.Thread(target=lambda: pool.turn(held, "bring a coffee to bob"))
    turn.start()
    assert entered.wait(60)
    opened: list[Any] = []
    opener = threading.Thread(target=lambda: opened.append(pool.open()))
    opener.start()
    opener.join(60)
    assert opened, "the open waited for another session's turn"
    assert not pool.turn(opened[0].session, "bring a coffee to bob").done
    release.set()
    turn.join(60)


def test_a_clone_has_a_dialog_of_its_own_and_writes_to_a_kb_of_its_own(tmp_path: Path) -> None:
    """Two clones share the prototype's models, policy, grammar and KB snapshot, and nothing of a
    dialog: a turn of one leaves the other's belief and history as they were (one turn: the opening line), and the one that
    learns Nate writes to a KB of its own (the prototype's and the other clone's do not list him)."""
    import numpy as np

    prototype = Agent(tmp_path / "w", params=FAST)
    a, b = prototype.clone(1), prototype.clone(2)
    assert a.manager.dialog is b.manager.dialog is prototype.manager.dialog
    assert a.manager.policy is b.manager.policy and a.grammar is b.grammar and a.kb is b.kb is prototype.kb
    assert a.manager is not b.manager and a.turns is not b.turns and a.learned is not b.learned
    a.start(), b.start()
    b.respond("bring a coffee to bob")
    assert np.allclose(a.manager.belief, a.manager.dialog.uniform_belief()) and len(a.turns) == 1 and len(b.turns) == 2
    a.learn("recipient", "Nate", ("nate",))
    assert a.kb is not prototype.kb and "nate" in {e.identifier for e in a.kb.entities("recipient")}
    assert "nate" not in {e.identifier for e in prototype.kb.entities("recipient")}
    assert "nate" not in {e.identifier for e in b.kb.entities("recipient")}
    with pytest.raises(AgentError, match="not started a dialog"):
        a.clone(3)
